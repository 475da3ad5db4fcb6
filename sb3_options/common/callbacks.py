"""DeliberationCostCallback: attaches the flexible deliberation cost to an OptionCritic and logs it."""

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_options.common.deliberation import FlexibleDeliberationCost


class DeliberationCostCallback(BaseCallback):
    """
    Replace the fixed ``deliberation_cost`` of an :class:`~sb3_options.OptionCritic` with the flexible deliberation
    cost of the paper: per env, ``eta = scale / (1 + kappa)`` where ``kappa`` tracks how long the agent stays with
    an option (see :class:`~sb3_options.common.deliberation.FlexibleDeliberationCost` for the counting rules and why
    ``"duration"`` is the default).

    It owns the ``kappa`` / ``eta`` state for the duration of ``learn``: the algorithm asks it for the ``eta`` of each
    transition (:meth:`deliberation_costs`, through ``model.use_deliberation_cost_source``). The state is kept on the
    model (``model.deliberation``), so it is saved with it; when a run is resumed with a callback of the same
    configuration and the same number of envs, ``kappa`` continues from the saved values, otherwise it starts from 0.
    Logs ``deliberation/kappa`` (mean over envs); the algorithm logs ``deliberation/eta`` (mean over the rollout),
    whichever cost is in force. Name it under ``callback:`` in an RL Zoo hyperparameter file.

    :param kappa_rule: ``"duration"`` (default), ``"reselect"`` or ``"literal"``
    :param schedule: ``"inverse"`` (default, ``1 / (1 + kappa)``), ``"inverse_sqrt"`` or ``"exponential"``
    :param scale: Multiplier of ``eta``, in reward units
    :param decay: Rate of the ``"exponential"`` schedule
    :param smoothing: Moving-average coefficient of ``kappa`` in [0, 1); 0 disables smoothing
    :param verbose: Verbosity level: 0 for no output, 1 for info messages
    """

    def __init__(
        self,
        kappa_rule: str = "duration",
        schedule: str = "inverse",
        scale: float = 1.0,
        decay: float = 1.0,
        smoothing: float = 0.0,
        verbose: int = 0,
    ):
        super().__init__(verbose)
        # Build once here so that bad parameters fail at construction, not when training starts.
        self.cost_kwargs = FlexibleDeliberationCost(
            1,
            kappa_rule=kappa_rule,
            schedule=schedule,
            scale=scale,
            decay=decay,
            smoothing=smoothing,
        ).config()
        del self.cost_kwargs["n_envs"]
        self.cost: FlexibleDeliberationCost | None = None

    def _init_callback(self) -> None:
        if not callable(getattr(self.model, "use_deliberation_cost_source", None)):
            raise TypeError(f"DeliberationCostCallback needs an OptionCritic model, got {type(self.model).__name__}")
        wanted = {"n_envs": self.model.n_envs, **self.cost_kwargs}
        saved = self.model.deliberation
        if saved is not None and saved.config() == wanted:
            self.cost = saved
            if self.verbose >= 1:
                print(f"Resuming the flexible deliberation cost (mean kappa {saved.kappa.mean():.2f})")
        else:
            self.cost = FlexibleDeliberationCost(**wanted)
            self.model.deliberation = self.cost
        self.model.use_deliberation_cost_source(self)

    def deliberation_costs(
        self, options: np.ndarray, previous_options: np.ndarray, terminations: np.ndarray, episode_starts: np.ndarray
    ) -> np.ndarray:
        """The flexible ``eta`` of each env for the current transition (asked by the algorithm at every step)."""
        assert self.cost is not None, "The callback is not attached to a model yet"
        return self.cost.step(options, previous_options, terminations, episode_starts)

    @property
    def eta(self) -> np.ndarray:
        """Current deliberation cost of each env."""
        assert self.cost is not None, "The callback is not attached to a model yet"
        return self.cost.eta

    @property
    def kappa(self) -> np.ndarray:
        """Current counter of each env (before smoothing)."""
        assert self.cost is not None, "The callback is not attached to a model yet"
        return self.cost.kappa

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        assert self.cost is not None
        self.logger.record("deliberation/kappa", float(np.mean(self.cost.kappa)))

    def _on_training_end(self) -> None:
        # the zoo calls this in a finally block, also when learn failed before the callbacks were initialised
        if getattr(self, "model", None) is not None:
            self.model.use_deliberation_cost_source(None)


class OptionEpisodeRecorder(BaseCallback):
    """
    Record one row per finished training episode: timestep, env index, return, length, number of option switches
    (the quantity of the paper's Figure 5) and the steps spent in each option (``option_0``, ``option_1``, ...). Needs
    the envs to be wrapped in SB3's ``Monitor`` (``make_vec_env`` and the zoo do it). A CSV that exists keeps its
    columns (a resumed run appends to it).

    :param csv_path: Where to append the rows as CSV as they come (optional); the rows are also kept in ``episodes``
    :param info_keys: Keys of the env's ``info`` at the episode's last step to record as extra columns (for example
        ``("goal",)`` on Four-Rooms, whose goal moves during training); a missing key records ``None``
    :param verbose: Verbosity level
    """

    FIELDS = ("timestep", "env", "return", "length", "switches")

    def __init__(self, csv_path: str | Path | None = None, info_keys: Sequence[str] = (), verbose: int = 0):
        super().__init__(verbose)
        self.csv_path = None if csv_path is None else Path(csv_path)
        self.info_keys = tuple(info_keys)
        clashes = set(self.info_keys) & set(self.FIELDS)
        if clashes or not all(isinstance(key, str) for key in self.info_keys):
            raise ValueError(f"info_keys must be strings other than {self.FIELDS}, got {info_keys!r}")
        self.episodes: list[dict[str, float]] = []

    def _init_callback(self) -> None:
        # Duck-typed: an algorithm with options keeps their statistics in option_stats (common knows no algorithm)
        if not hasattr(self.model, "option_stats") or not hasattr(self.model, "num_options"):
            raise TypeError(f"OptionEpisodeRecorder needs an OptionCritic model, got {type(self.model).__name__}")
        self.fields = [*self.FIELDS, *(f"option_{k}" for k in range(self.model.num_options)), *self.info_keys]
        if self.csv_path is not None and self.csv_path.exists():
            with self.csv_path.open() as file:
                self.fields = next(csv.reader(file), self.fields)
        elif self.csv_path is not None:
            self.csv_path.parent.mkdir(parents=True, exist_ok=True)
            with self.csv_path.open("w", newline="") as file:
                csv.writer(file).writerow(self.fields)

    def _on_step(self) -> bool:
        # Called after env.step and before the statistics close the episode: the switch counters are still complete.
        stats = self.model.option_stats
        rows = []
        for idx, info in enumerate(self.locals["infos"]):
            episode = info.get("episode")
            if episode is not None and self.locals["dones"][idx]:
                rows.append(
                    {
                        "timestep": self.num_timesteps,
                        "env": idx,
                        "return": float(episode["r"]),
                        "length": int(episode["l"]),
                        "switches": int(stats.current_switches[idx]),
                        **{f"option_{k}": int(n) for k, n in enumerate(stats.current_option_steps[idx])},
                        **{key: info.get(key) for key in self.info_keys},
                    }
                )
        if rows:
            self.episodes.extend(rows)
            if self.csv_path is not None:
                with self.csv_path.open("a", newline="") as file:
                    writer = csv.DictWriter(file, fieldnames=self.fields, extrasaction="ignore")
                    writer.writerows(rows)
        return True
