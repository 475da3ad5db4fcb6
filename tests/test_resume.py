"""A run cut off midway continues from its last checkpoint: model, timestep counter, VecNormalize, kappa."""

import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

from sb3_options import DeliberationCostCallback, OptionCritic
from sb3_options.common.resume import resumable_learn


class Crash(BaseCallback):
    def __init__(self, at: int):
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.at:
            raise KeyboardInterrupt("simulated interruption")
        return True


class ProgressRecorder(BaseCallback):
    def __init__(self):
        super().__init__()
        self.progress: list[float] = []

    def _on_rollout_start(self) -> None:
        self.progress.append(self.model._current_progress_remaining)

    def _on_step(self) -> bool:
        return True


def make_env():
    return make_vec_env("CartPole-v1", n_envs=2, seed=0)


def build(env):
    return OptionCritic(
        "MlpPolicy", VecNormalize(env), seed=0, n_steps=32, batch_size=32, n_epochs=1, learning_rate=lambda p: 1e-3 * p
    )


def test_interrupted_run_resumes_from_its_checkpoint(tmp_path):
    run_dir = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        resumable_learn(
            OptionCritic,
            build,
            make_env,
            640,
            run_dir,
            save_freq=128,
            callbacks=lambda: [DeliberationCostCallback(kappa_rule="literal"), Crash(at=400)],
        )
    assert (run_dir / "checkpoint.zip").exists() and not (run_dir / "final.zip").exists()
    checkpoint = OptionCritic.load(run_dir / "checkpoint.zip")
    saved_steps, saved_kappa = checkpoint.num_timesteps, checkpoint.deliberation.kappa.copy()
    assert 256 <= saved_steps < 400 and saved_kappa.sum() > 0
    saved_count = VecNormalize.load(str(run_dir / "vecnormalize.pkl"), make_env()).obs_rms.count

    callback, recorder = DeliberationCostCallback(kappa_rule="literal"), ProgressRecorder()
    model, trained = resumable_learn(
        OptionCritic, build, make_env, 640, run_dir, save_freq=128, callbacks=lambda: [callback, recorder]
    )
    assert trained and model.num_timesteps == 640
    assert callback.cost is model.deliberation and np.all(model.deliberation.kappa >= saved_kappa)
    # The statistics continued: the saved count, plus the reset of the 2 envs, plus every step since the checkpoint
    assert model.get_vec_normalize_env().obs_rms.count == pytest.approx(saved_count + 2 + 640 - saved_steps)
    # The schedules see the progress of the whole run, not of the resumed part: after the first resumed rollout
    assert recorder.progress[1] == pytest.approx(1 - (saved_steps + 64) / 640)

    again, trained_again = resumable_learn(OptionCritic, build, make_env, 640, run_dir, save_freq=128)
    assert not trained_again and again.num_timesteps == 640
