"""
Long runs that survive being cut off: periodic checkpoints of everything a run needs to continue (the model with its
timestep counter, schedules and deliberation-cost state, and the ``VecNormalize`` statistics), and a ``learn`` that
picks up from the last checkpoint instead of starting from zero.
"""

import os
from collections.abc import Callable
from pathlib import Path

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

CHECKPOINT = "checkpoint.zip"
NORMALIZE = "vecnormalize.pkl"
FINAL = "final.zip"


def _atomic_save(save: Callable[[Path], None], path: Path) -> None:
    # Write next to the target, then rename: a run killed while saving leaves the previous checkpoint intact.
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    save(tmp)
    os.replace(tmp, path)


def save_checkpoint(model: BaseAlgorithm, run_dir: Path, name: str = CHECKPOINT) -> None:
    """
    Save the model (and the ``VecNormalize`` statistics of its env, if any) into ``run_dir``.

    :param model: The model to save
    :param run_dir: Folder of the run
    :param name: File name of the model
    """
    run_dir.mkdir(parents=True, exist_ok=True)
    _atomic_save(lambda p: model.save(p), run_dir / name)
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        _atomic_save(lambda p: vec_normalize.save(str(p)), run_dir / NORMALIZE)


class CheckpointEveryCallback(BaseCallback):
    """
    Save a resumable checkpoint every ``save_freq`` environment steps (counted over all envs), at the start of a
    rollout: the model is then consistent (its last update done, no rollout half collected), so at most the steps
    of one rollout are redone after an interruption.

    :param run_dir: Folder of the run
    :param save_freq: Steps between checkpoints
    """

    def __init__(self, run_dir: str | Path, save_freq: int):
        super().__init__()
        if save_freq < 1:
            raise ValueError(f"save_freq must be >= 1, got {save_freq}")
        self.run_dir = Path(run_dir)
        self.save_freq = save_freq
        self._last_saved = 0

    def _on_training_start(self) -> None:
        self._last_saved = self.num_timesteps

    def _on_rollout_start(self) -> None:
        if self.num_timesteps - self._last_saved >= self.save_freq:
            save_checkpoint(self.model, self.run_dir)
            self._last_saved = self.num_timesteps

    def _on_step(self) -> bool:
        return True


def resumable_learn(
    algo: type[BaseAlgorithm],
    build_model: Callable[[VecEnv], BaseAlgorithm],
    make_env: Callable[[], VecEnv],
    total_timesteps: int,
    run_dir: str | Path,
    save_freq: int,
    callbacks: Callable[[], list[BaseCallback]] | None = None,
) -> tuple[BaseAlgorithm, bool]:
    """
    Train until ``total_timesteps``, resuming from ``run_dir`` when an earlier attempt was cut off.

    - ``run_dir/final.zip`` exists: the run is finished, the model is loaded and returned as is.
    - ``run_dir/checkpoint.zip`` exists: the model (timestep counter, schedules, deliberation cost) and the
      ``VecNormalize`` statistics are loaded and training continues with ``reset_num_timesteps=False``, so that
      the schedules see the same progress as in an uninterrupted run.
    - otherwise the model is built by ``build_model``.

    :param algo: The algorithm class (to load checkpoints)
    :param build_model: Builds a fresh model on the given env
    :param make_env: Builds the (unnormalised) training env; wrapped in the saved ``VecNormalize`` on resume
    :param total_timesteps: Budget of the whole run
    :param run_dir: Folder of the run
    :param save_freq: Steps between checkpoints
    :param callbacks: Builds the callbacks of the run (called once per attempt)
    :return: The trained model, and whether this call trained it (False: it was already finished)
    """
    run_dir = Path(run_dir)
    env = make_env()
    if (run_dir / FINAL).exists():
        if (run_dir / NORMALIZE).exists():
            env = VecNormalize.load(str(run_dir / NORMALIZE), env)
        return algo.load(run_dir / FINAL, env=env), False
    if (run_dir / CHECKPOINT).exists():
        if (run_dir / NORMALIZE).exists():
            env = VecNormalize.load(str(run_dir / NORMALIZE), env)
        model = algo.load(run_dir / CHECKPOINT, env=env)
    else:
        model = build_model(env)
    remaining = total_timesteps - model.num_timesteps
    if remaining > 0:
        callback = CallbackList([*(callbacks() if callbacks else []), CheckpointEveryCallback(run_dir, save_freq)])
        model.learn(remaining, callback=callback, reset_num_timesteps=model.num_timesteps == 0)
    save_checkpoint(model, run_dir, FINAL)
    return model, True
