"""
What registering ``option_critic`` with rl_zoo3 means, module by module. Imported only once rl_zoo3 is.

- ``rl_zoo3.utils``: ``ALGOS["option_critic"] = sb3_options.OptionCritic`` (importing sb3_options also registers
  ``FourRooms-v0`` with gymnasium, before the zoo checks ``--env`` against the registry);
- ``rl_zoo3.hyperparams_opt``: the Optuna sampler and converter of :mod:`zoo_plugin.sampler`;
- ``rl_zoo3.exp_manager``: ``ExperimentManager`` reads the hyperparameter file shipped with sb3-options when no
  ``-conf`` is given (and a shipped file when ``-conf`` is its bare name, e.g. ``-conf option_critic_paper.yml``),
  for an env that file has no entry for, reads the entry :mod:`zoo_plugin.fallback` builds from PPO's zoo entry,
  turns ``epsilon`` into a schedule like the zoo does for ``learning_rate`` (so ``lin_0.1`` works and ``-i`` can
  reload a model), and names the sb3-options extra to install when an environment's
  dependency (MuJoCo, Box2D) is missing; under ``-optimize``, when the entry's callback is the flexible deliberation
  cost, each trial's callback gets the ``kappa_rule`` and ``scale`` that the trial drew (:func:`tuned_callbacks`), and
  the keys given with ``-params`` are held at their values (the sampler does not draw them; ``-params callback:...``
  holds the cost's parameters too).

Every patch is idempotent and leaves the other algorithms alone, but for one: ``-optimize`` of every algorithm creates
its study on the storage of :mod:`zoo_plugin.study_storage` (schema created once, heartbeats, trials of dead workers
retried).
"""

import functools
import importlib
import inspect
import sys
from collections.abc import Callable
from types import ModuleType
from typing import Any

from zoo_plugin import ALGO, hyperparams_path

_PATCHED = "_sb3_options_patched"

#: Hyperparameters of OptionCritic that the zoo does not already turn into schedules
SCHEDULE_KEYS = ("epsilon",)


def missing_extra_hint(env_id: str) -> str | None:
    """:return: the install command of the sb3-options extra that provides ``env_id``'s dependency, if any."""
    from sb3_options.envs.extras import missing_extra_hint as hint

    return hint(env_id)


def preprocess_option_critic(hyperparams: dict[str, Any]) -> dict[str, Any]:
    """Turn ``epsilon`` (a float or ``"lin_<value>"``) into a schedule, as the zoo does for ``learning_rate``."""
    from rl_zoo3.utils import SimpleLinearSchedule
    from stable_baselines3.common.utils import ConstantSchedule

    for key in SCHEDULE_KEYS:
        value = hyperparams.get(key)
        if isinstance(value, str):
            schedule, _, initial_value = value.partition("_")
            if schedule != "lin" or not initial_value:
                raise ValueError(f"Invalid value for {key}: {value!r} (expected a float or 'lin_<initial value>')")
            hyperparams[key] = SimpleLinearSchedule(float(initial_value))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            hyperparams[key] = ConstantSchedule(float(value))
    return hyperparams


def tuned_callbacks(callbacks: Any, trial: Any) -> Any:
    """
    The zoo's ``callback:`` value for one ``-optimize`` trial: every ``DeliberationCostCallback`` in it gets the
    trial's ``kappa_rule`` and ``scale`` (:func:`zoo_plugin.sampler.sample_deliberation_params`); ``callbacks`` itself
    when there is none (the original option-critic, a fixed cost), and nothing is drawn then.

    :param callbacks: The entry's ``callback:`` value (a name, a ``{name: kwargs}`` dict, or a list of them)
    :param trial: The Optuna trial
    """
    from zoo_plugin.sampler import sample_deliberation_params

    return with_deliberation_kwargs(callbacks, lambda: sample_deliberation_params(trial))


def with_deliberation_kwargs(callbacks: Any, deliberation_kwargs: Callable[[], dict]) -> Any:
    """
    ``callbacks`` (an entry's ``callback:`` value) with ``deliberation_kwargs()`` set on every
    ``DeliberationCostCallback`` in it, over the arguments it had; ``callbacks`` itself when there is none (and
    ``deliberation_kwargs`` is not called).
    """
    items = callbacks if isinstance(callbacks, list) else [callbacks]
    tuned, kwargs = [], None
    for item in items:
        name = item if isinstance(item, str) else next(iter(item)) if isinstance(item, dict) and len(item) == 1 else None
        if name is not None and name.rsplit(".", 1)[-1] == "DeliberationCostCallback":
            kwargs = deliberation_kwargs() if kwargs is None else kwargs
            item = {name: {**dict((item[name] or {}) if isinstance(item, dict) else {}), **kwargs}}
        tuned.append(item)
    return tuned if kwargs is not None else callbacks


def shipped_name(config: str) -> bool:
    """Whether ``-conf`` names one of the files shipped with sb3-options (a bare name that is not a local file)."""
    import os

    return (
        isinstance(config, str)
        and os.path.basename(config) == config
        and not os.path.isfile(config)
        and os.path.isfile(hyperparams_path(config))
    )


def patch_utils(module: ModuleType) -> None:
    from sb3_options import OptionCritic

    module.ALGOS.setdefault(ALGO, OptionCritic)


def patch_hyperparams_opt(module: ModuleType) -> None:
    from zoo_plugin.sampler import convert_option_critic_params, sample_option_critic_params

    module.HYPERPARAMS_SAMPLER.setdefault(ALGO, sample_option_critic_params)
    converters = getattr(module, "HYPERPARAMS_CONVERTER", None)
    if converters is not None:
        converters.setdefault(ALGO, convert_option_critic_params)


def patch_exp_manager(module: ModuleType) -> None:
    from zoo_plugin.study_storage import patch_study_creation

    patch_study_creation(module)  # every algorithm: a study storage that workers started together or killed leave right
    cls = module.ExperimentManager
    if cls.__dict__.get(_PATCHED, False):
        return
    from gymnasium.error import DependencyNotInstalled

    original_init = cls.__init__
    original_preprocess = cls._preprocess_hyperparams
    original_create_envs = cls.create_envs
    original_objective = cls.objective
    original_read = cls.read_hyperparameters
    init_signature = inspect.signature(original_init)

    @functools.wraps(original_init)
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        bound = init_signature.bind(self, *args, **kwargs)
        config = bound.arguments.get("config")
        if bound.arguments.get("algo") == ALGO:
            if not config:
                # The zoo's default is <rl_zoo3 package>/hyperparams/<algo>.yml, which sb3-options does not write into.
                bound.arguments["config"] = hyperparams_path()
            elif shipped_name(config):
                bound.arguments["config"] = hyperparams_path(config)
        original_init(*bound.args, **bound.kwargs)

    @functools.wraps(original_read)
    def read_hyperparameters(self) -> Any:
        if self.algo != ALGO:
            return original_read(self)
        from zoo_plugin.fallback import with_fallback_entry

        with with_fallback_entry(self, module):
            return original_read(self)

    @functools.wraps(original_preprocess)
    def _preprocess_hyperparams(self, hyperparams: dict[str, Any]) -> Any:
        if self.algo == ALGO:
            hyperparams = preprocess_option_critic(hyperparams)
        return original_preprocess(self, hyperparams)

    @functools.wraps(original_create_envs)
    def create_envs(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return original_create_envs(self, *args, **kwargs)
        except DependencyNotInstalled as exc:
            hint = missing_extra_hint(self.env_name.gym_id) if self.algo == ALGO else None
            if hint is None:
                raise
            raise DependencyNotInstalled(f"{exc}\n{hint}") from exc

    @functools.wraps(original_objective)
    def objective(self, trial: Any) -> float:
        if self.algo != ALGO:
            return original_objective(self, trial)
        # The keys given with -params stay at their values: the sampler leaves them out
        from zoo_plugin.objective import TrainingReturnTrial, intermediate_values, objective_name
        from zoo_plugin.sampler import SAMPLED_FOR

        held = set(self.custom_hyperparams or {})
        samplers = sys.modules["rl_zoo3.hyperparams_opt"].HYPERPARAMS_SAMPLER
        sampler = samplers[ALGO]
        callbacks = self.specified_callbacks
        tuned = callbacks if "callback" in held else tuned_callbacks(callbacks, trial)
        if self.n_jobs > 1:
            # Trials of one process run in threads that share the manager's callbacks, which hold each trial's own
            raise ValueError(
                f"--n-jobs {self.n_jobs}: option_critic trials need --n-jobs 1; run several worker processes on one "
                "--storage instead (docs/zoo.md, 'Tuning across machines')"
            )
        objective = objective_name()
        if "objective" not in trial.study.user_attrs:
            trial.study.set_user_attr("objective", objective)
        # the trial as the zoo sees it: with the training return as objective, its intermediate reports (what the
        # pruner compares) are the training return so far too, unless the study's earlier trials reported evaluations
        reported = intermediate_values(trial.study, objective)
        zoo_trial = TrainingReturnTrial(trial) if reported == "train_average_return" else trial
        tuned = [] if tuned is None else tuned if isinstance(tuned, list) else [tuned]
        self.specified_callbacks = [*tuned, {"zoo_plugin.objective.TrainingReturnRecorder": {"trial": zoo_trial}}]
        samplers[ALGO] = functools.partial(sampler, held=sorted(held & set(SAMPLED_FOR)))
        try:
            value = original_objective(self, zoo_trial)
        finally:
            self.specified_callbacks = callbacks
            samplers[ALGO] = sampler
        return trial.user_attrs["train_average_return"] if objective == "train_average_return" else value

    cls.__init__ = __init__
    cls.objective = objective
    cls._preprocess_hyperparams = _preprocess_hyperparams
    cls.read_hyperparameters = read_hyperparameters
    cls.create_envs = create_envs
    setattr(cls, _PATCHED, True)


PATCHES = {
    "rl_zoo3.utils": patch_utils,
    "rl_zoo3.hyperparams_opt": patch_hyperparams_opt,
    "rl_zoo3.exp_manager": patch_exp_manager,
}


def patch_module(fullname: str, module: ModuleType) -> None:
    """Register ``option_critic`` with one freshly imported rl_zoo3 module (a no-op for any other module)."""
    patch = PATCHES.get(fullname)
    if patch is not None:
        patch(module)


def register_all() -> None:
    """Import the rl_zoo3 modules concerned and register with each (what the hook does, without the hook)."""
    for fullname, patch in PATCHES.items():
        patch(importlib.import_module(fullname))
