"""
OptionCritic against the on-policy cases of Stable-Baselines3 2.9's ``tests/test_callbacks.py``: CheckpointCallback,
EvalCallback with StopTrainingOnRewardThreshold / StopTrainingOnNoModelImprovement, CallbackList, EveryNTimesteps,
LogEveryNTimesteps, StopTrainingOnMaxEpisodes, ProgressBarCallback, ConvertCallback (a plain function), several
training envs, an eval env with another number of envs, and our DeliberationCostCallback among them.

Left out: the off-policy models (SAC / TD3 / DQN / DDPG) and HER (the success-rate case uses an on-policy model on
BitFlippingEnv instead); the tensorboard case reads the timesteps from a recording logger instead.
"""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    CheckpointCallback,
    EvalCallback,
    EveryNTimesteps,
    LogEveryNTimesteps,
    ProgressBarCallback,
    StopTrainingOnMaxEpisodes,
    StopTrainingOnNoModelImprovement,
    StopTrainingOnRewardThreshold,
)
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import BitFlippingEnv, IdentityEnv
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from sb3_options import DeliberationCostCallback, OptionCritic

SMALL = dict(n_steps=32, batch_size=32, n_epochs=1, num_options=2, policy_kwargs=dict(net_arch=[8]))


class CountingCallback(BaseCallback):
    """Counts its calls, and checks (as SB3's DummyCallback) that it runs under an EvalCallback."""

    def __init__(self, expect_eval_parent: bool = False):
        super().__init__()
        self.expect_eval_parent = expect_eval_parent
        self.calls = 0

    def _on_step(self) -> bool:
        if self.expect_eval_parent:
            assert isinstance(self.parent, EvalCallback)
            assert hasattr(self.parent, "best_mean_reward")
        self.calls += 1
        return True


class AlwaysFailCallback(BaseCallback):
    def __init__(self, callback_false_value, verbose: int = 0):
        super().__init__(verbose)
        self.callback_false_value = callback_false_value

    def _on_step(self) -> bool:
        return self.callback_false_value


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_callbacks(tmp_path, env_id):
    log_folder = tmp_path / "logs" / "callbacks"
    model = OptionCritic("MlpPolicy", env_id, seed=0, **SMALL)

    checkpoint_callback = CheckpointCallback(save_freq=64, save_path=str(log_folder))
    # Thresholds that never stop this run: the stopping itself is checked by the tests below
    callback_on_best = StopTrainingOnRewardThreshold(reward_threshold=1e6, verbose=1)
    callback_no_model_improvement = StopTrainingOnNoModelImprovement(max_no_improvement_evals=100, min_evals=1, verbose=1)
    eval_callback = EvalCallback(
        gym.make(env_id, max_episode_steps=20),
        callback_on_new_best=callback_on_best,
        callback_after_eval=callback_no_model_improvement,
        best_model_save_path=str(log_folder),
        log_path=str(log_folder),
        eval_freq=32,
        n_eval_episodes=2,
        warn=False,
    )
    # Equivalent to checkpoint_callback, but event-driven
    checkpoint_on_event = CheckpointCallback(save_freq=1, save_path=str(log_folder), name_prefix="event")
    event_callback = EveryNTimesteps(n_steps=64, callback=checkpoint_on_event)
    log_callback = LogEveryNTimesteps(n_steps=64)
    callback_max_episodes = StopTrainingOnMaxEpisodes(max_episodes=1000, verbose=1)

    callback = CallbackList([checkpoint_callback, eval_callback, event_callback, log_callback, callback_max_episodes])
    model.learn(128, callback=callback)
    assert model.num_timesteps == 128

    # Access to the local variables of collect_rollouts, shared by every child callback
    assert model.env.observation_space.contains(callback.locals["new_obs"][0])
    assert checkpoint_callback.locals["new_obs"] is callback.locals["new_obs"]
    assert event_callback.locals["new_obs"] is callback.locals["new_obs"]
    assert checkpoint_on_event.locals["new_obs"] is callback.locals["new_obs"]
    assert "options" in callback.locals  # the option in force at each step is there too
    # The callbacks' counters follow the model's
    assert event_callback.num_timesteps == model.num_timesteps
    assert event_callback.n_calls == model.num_timesteps
    # What they wrote
    for steps in (64, 128):
        assert (log_folder / f"rl_model_{steps}_steps.zip").is_file()
        assert (log_folder / f"event_{steps}_steps.zip").is_file()
    assert (log_folder / "best_model.zip").is_file()
    evaluations = np.load(log_folder / "evaluations.npz")
    assert evaluations["timesteps"].tolist() == [32, 64, 96, 128]
    assert evaluations["results"].shape == (4, 2)
    assert callback_no_model_improvement.n_calls == 4
    # A checkpoint is an OptionCritic that loads and acts
    loaded = OptionCritic.load(log_folder / "rl_model_128_steps.zip")
    assert loaded.num_timesteps == 128 and loaded.num_options == 2
    obs = model.env.reset()
    assert model.action_space.contains(loaded.predict(obs[0], deterministic=True)[0])

    model.learn(128, callback=None)
    assert model.num_timesteps == 128
    # A list becomes a CallbackList, with the progress bar
    model.learn(128, callback=[checkpoint_callback, eval_callback], progress_bar=True)
    assert eval_callback.n_calls == 256
    # A plain function becomes a ConvertCallback (the old way of doing callbacks)
    calls = []
    model.learn(128, callback=lambda _locals, _globals: calls.append(_locals["n_steps"]) or True)
    assert len(calls) == 128
    # ... and returning False stops the run
    model.learn(128, callback=lambda _locals, _globals: False)
    assert model.num_timesteps == 1


def test_stop_training_on_max_episodes_several_envs():
    n_envs, max_episodes, max_episode_length = 2, 1, 100
    envs = make_vec_env("Pendulum-v1", n_envs=n_envs, seed=0, env_kwargs=dict(max_episode_steps=max_episode_length))
    model = OptionCritic("MlpPolicy", envs, seed=0, **{**SMALL, "policy_kwargs": dict(net_arch=[])})
    callback_max_episodes = StopTrainingOnMaxEpisodes(max_episodes=max_episodes, verbose=1)
    model.learn(512, callback=CallbackList([callback_max_episodes]))
    # Each env played max_episodes episodes, then training stopped
    assert callback_max_episodes.n_episodes // n_envs == max_episodes
    assert model.num_timesteps // n_envs == max_episode_length


def test_checkpoint_and_event_callbacks_several_envs(tmp_path):
    # Both count calls to env.step(), which are n_envs timesteps each: the file names carry the timesteps
    model = OptionCritic("MlpPolicy", make_vec_env("CartPole-v1", n_envs=2, seed=0), seed=0, **SMALL)
    checkpoint = CheckpointCallback(save_freq=16, save_path=str(tmp_path))
    on_event = CountingCallback()
    event = EveryNTimesteps(n_steps=48, callback=on_event)
    model.learn(128, callback=[checkpoint, event])
    assert model.num_timesteps == 128 and checkpoint.n_calls == 64
    assert {path.name for path in tmp_path.glob("*.zip")} == {f"rl_model_{steps}_steps.zip" for steps in (32, 64, 96, 128)}
    assert on_event.calls == 2 and event.last_time_trigger == 96  # at 48 timesteps or more since the last trigger


def test_stop_training_on_reward_threshold():
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **SMALL)
    stop = StopTrainingOnRewardThreshold(reward_threshold=0.0, verbose=1)  # any CartPole episode scores above 0
    eval_callback = EvalCallback(
        gym.make("CartPole-v1"), callback_on_new_best=stop, eval_freq=48, n_eval_episodes=2, warn=False
    )
    model.learn(480, callback=eval_callback)
    assert model.num_timesteps == 48  # stopped at the first evaluation
    assert eval_callback.best_mean_reward > 0.0 and stop.n_calls == 1


def test_stop_training_on_no_model_improvement():
    # Discrete(1): every episode scores its length, so the first evaluation stays the best one
    model = OptionCritic("MlpPolicy", IdentityEnv(ep_length=10), seed=0, **SMALL)
    stop = StopTrainingOnNoModelImprovement(max_no_improvement_evals=2, min_evals=1, verbose=1)
    eval_callback = EvalCallback(
        IdentityEnv(ep_length=10), callback_after_eval=stop, eval_freq=20, n_eval_episodes=2, warn=False
    )
    model.learn(1000, callback=eval_callback)
    # evaluation 1 sets the best, 2 and 3 do not improve (allowed), 4 is one too many
    assert model.num_timesteps == 4 * 20
    assert eval_callback.best_mean_reward == 10.0 and stop.no_improvement_evals == 3


@pytest.mark.parametrize("n_envs", [1, 2])
def test_eval_callback_vec_env(n_envs):
    # The eval env has another number of envs than the training env: the options are carried per eval env
    n_eval_envs = 3
    train_env = make_vec_env(IdentityEnv, n_envs=n_envs, seed=0) if n_envs > 1 else IdentityEnv()
    eval_env = DummyVecEnv([lambda: IdentityEnv()] * n_eval_envs)
    model = OptionCritic("MlpPolicy", train_env, seed=0, **SMALL)
    eval_callback = EvalCallback(eval_env, eval_freq=100 // n_envs, warn=False)
    model.learn(300, callback=eval_callback)
    assert eval_callback.last_mean_reward == 100.0
    assert eval_callback.n_calls == 320 // n_envs  # learn() finishes the rollout: 10 rollouts of 32 steps
    assert eval_callback.best_mean_reward == 100.0


@pytest.mark.parametrize("callback_false_value", [False, np.bool_(0), th.tensor(0, dtype=th.bool)])
def test_callbacks_can_cancel_runs(callback_false_value):
    assert not callback_false_value  # sanity check of the parameters
    # As SB3's A2C(n_steps=1): the A2OC form (one update on the whole rollout, no advantage normalisation)
    a2oc = dict(batch_size=None, n_epochs=1, normalize_advantage=False)
    model = OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=1, stats_window_size=1, policy_kwargs=dict(net_arch=[2]), **a2oc)
    always_fail = AlwaysFailCallback(callback_false_value=callback_false_value)
    model.learn(10, callback=always_fail)
    assert always_fail.n_calls == 1
    assert model.num_timesteps == 1 and model._n_updates == 0


def test_eval_success_logging(tmp_path, recording_logger):
    logger, writer = recording_logger
    n_bits, n_eval_episodes = 2, 5
    eval_env = DummyVecEnv([lambda: BitFlippingEnv(n_bits=n_bits)] * 2)
    eval_callback = EvalCallback(eval_env, eval_freq=64, n_eval_episodes=n_eval_episodes, log_path=str(tmp_path), warn=False)
    model = OptionCritic("MultiInputPolicy", BitFlippingEnv(n_bits=n_bits), seed=0, **SMALL)
    model.set_logger(logger)
    model.learn(128, callback=eval_callback)
    # One entry per evaluation episode (BitFlippingEnv reports is_success at the end of each)
    assert len(eval_callback._is_success_buffer) == n_eval_episodes
    rates = writer.values("eval/success_rate")
    assert len(rates) == 2 and rates[-1] == pytest.approx(np.mean(eval_callback._is_success_buffer))
    assert np.load(tmp_path / "evaluations.npz")["successes"].shape == (2, n_eval_episodes)


def test_eval_callback_logs_are_written_with_the_correct_timestep(recording_logger):
    logger, writer = recording_logger
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=1, verbose=1, **SMALL)
    model.set_logger(logger)
    eval_freq = 101
    model.learn(500, callback=EvalCallback(gym.make("CartPole-v1"), eval_freq=eval_freq, n_eval_episodes=2, warn=False))
    steps = [dump["_step"] for dump in writer.dumps if "eval/mean_reward" in dump]
    assert steps == [101, 202, 303, 404, 505]
    # The model's own dumps come at the end of each rollout (16 rollouts of 32 steps)
    assert [dump["_step"] for dump in writer.dumps if "time/iterations" in dump] == list(range(32, 513, 32))


def test_eval_friendly_error():
    train_env = VecNormalize(DummyVecEnv([lambda: gym.make("CartPole-v1")]))
    eval_env = VecNormalize(DummyVecEnv([lambda: gym.make("CartPole-v1")]), training=False, norm_reward=False)
    _ = train_env.reset()
    original_obs = train_env.get_original_obs()
    model = OptionCritic("MlpPolicy", train_env, seed=0, **SMALL)
    model.learn(128, callback=EvalCallback(eval_env, eval_freq=64, n_eval_episodes=2, warn=False))
    # The eval env got the training statistics (synchronised at the last step)
    assert np.allclose(train_env.normalize_obs(original_obs), eval_env.normalize_obs(original_obs))

    wrong_eval_env = gym.make("CartPole-v1")
    eval_callback = EvalCallback(wrong_eval_env, eval_freq=50, n_eval_episodes=2, warn=False)
    with pytest.warns(Warning):
        with pytest.raises(AssertionError):
            model.learn(100, callback=eval_callback)


def test_checkpoint_additional_info(tmp_path):
    # The VecNormalize statistics are saved with every checkpoint; an on-policy model has no replay buffer to save
    dummy_vec_env = DummyVecEnv([lambda: gym.make("CartPole-v1")])
    env = VecNormalize(dummy_vec_env)
    checkpoint_dir = tmp_path / "checkpoints"
    checkpoint_callback = CheckpointCallback(
        save_freq=64, save_path=str(checkpoint_dir), save_replay_buffer=True, save_vecnormalize=True, verbose=2
    )
    model = OptionCritic("MlpPolicy", env, seed=0, **SMALL)
    model.learn(128, callback=checkpoint_callback)

    assert (checkpoint_dir / "rl_model_128_steps.zip").is_file()
    assert (checkpoint_dir / "rl_model_vecnormalize_128_steps.pkl").is_file()
    assert not (checkpoint_dir / "rl_model_replay_buffer_128_steps.pkl").exists()
    loaded = OptionCritic.load(checkpoint_dir / "rl_model_128_steps.zip")
    stats = VecNormalize.load(str(checkpoint_dir / "rl_model_vecnormalize_128_steps.pkl"), dummy_vec_env)
    # The statistics are those of the end of training (the checkpoint was taken at the last step)
    assert np.allclose(stats.obs_rms.mean, env.obs_rms.mean) and stats.obs_rms.count == env.obs_rms.count
    # The checkpoint was taken before the last update: it is the model of the start of the last rollout
    assert loaded.num_timesteps == 128 and loaded._n_updates == model._n_updates - model.n_epochs
    stats.training = False
    assert model.action_space.contains(loaded.predict(stats.normalize_obs(env.get_original_obs()), deterministic=True)[0][0])


def test_eval_callback_chaining(tmp_path):
    on_new_best = CountingCallback(expect_eval_parent=True)
    after_eval = CountingCallback(expect_eval_parent=True)
    stop_on_threshold_callback = StopTrainingOnRewardThreshold(reward_threshold=1e6, verbose=1)
    eval_callback = EvalCallback(
        gym.make("Pendulum-v1", max_episode_steps=20),
        best_model_save_path=str(tmp_path),
        log_path=str(tmp_path),
        eval_freq=32,
        n_eval_episodes=2,
        deterministic=True,
        render=False,
        callback_on_new_best=CallbackList([on_new_best, stop_on_threshold_callback]),
        callback_after_eval=CallbackList([after_eval]),
        warn=False,
    )
    model = OptionCritic("MlpPolicy", "Pendulum-v1", seed=0, **{**SMALL, "n_steps": 64, "batch_size": 64})
    model.learn(64, callback=eval_callback)
    assert after_eval.calls == 2  # after every evaluation
    assert 1 <= on_new_best.calls <= 2 and stop_on_threshold_callback.n_calls == on_new_best.calls
    assert (tmp_path / "best_model.zip").is_file()


def test_progress_bar_callback():
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **SMALL)
    progress = ProgressBarCallback()
    model.learn(64, callback=CallbackList([progress, CountingCallback()]))
    assert progress.pbar.n == 64 and progress.pbar.total == 64
    # A continued run counts only its own timesteps
    progress = ProgressBarCallback()
    model.learn(64, callback=progress, reset_num_timesteps=False)
    assert progress.pbar.total == 64 and progress.pbar.n == 64 and model.num_timesteps == 128


@pytest.mark.parametrize("n_envs", [1, 2])
def test_deliberation_cost_callback_in_a_callback_list(tmp_path, recording_logger, n_envs):
    logger, writer = recording_logger
    env = make_vec_env("CartPole-v1", n_envs=n_envs, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, deliberation_cost=0.5, **{**SMALL, "num_options": 4})
    model.set_logger(logger)
    deliberation = DeliberationCostCallback()
    after_eval = CountingCallback(expect_eval_parent=True)
    eval_callback = EvalCallback(
        gym.make("CartPole-v1"), callback_after_eval=after_eval, eval_freq=32, n_eval_episodes=2, warn=False
    )
    checkpoint = CheckpointCallback(save_freq=64, save_path=str(tmp_path))
    event = EveryNTimesteps(n_steps=64, callback=CheckpointCallback(save_freq=1, save_path=str(tmp_path), name_prefix="event"))
    max_episodes = StopTrainingOnMaxEpisodes(max_episodes=1000)
    callback = CallbackList([eval_callback, CallbackList([checkpoint, deliberation]), event, max_episodes])
    model.learn(128, callback=callback, progress_bar=True)

    n_rollouts = 128 // (32 * n_envs)
    assert model.num_timesteps == 128 and after_eval.calls == n_rollouts  # eval_freq = n_steps
    # The flexible cost was in force, per env, and handed back at the end of training
    assert model.deliberation is deliberation.cost and model.deliberation_cost_source is None
    assert deliberation.kappa.shape == deliberation.eta.shape == (n_envs,)
    etas = writer.values("deliberation/eta")
    assert len(etas) == n_rollouts
    assert etas[-1] == pytest.approx(float(np.mean(model.rollout_buffer.etas)))
    assert not np.allclose(model.rollout_buffer.etas, 0.5)  # not the fixed cost
    assert writer.values("deliberation/kappa")[-1] == pytest.approx(float(np.mean(deliberation.kappa)))
    # Both checkpoints of the last step carry the flexible cost's state
    for name in ("rl_model_128_steps.zip", "event_128_steps.zip"):
        loaded = OptionCritic.load(tmp_path / name)
        assert loaded.deliberation is not None
        assert np.array_equal(loaded.deliberation.kappa, deliberation.kappa)
        assert np.array_equal(loaded.deliberation.eta, deliberation.eta)
    # A later run without the callback goes back to the fixed cost
    model.learn(32, reset_num_timesteps=False)
    assert np.allclose(model.rollout_buffer.etas, 0.5)
