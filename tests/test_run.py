"""Every supported space and mode runs a short ``learn`` (in the style of SB3's tests/test_run.py)."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import FakeImageEnv, IdentityEnv, SimpleMultiObsEnv
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_options import DeliberationCostCallback, OptionCritic

SMALL = dict(n_steps=32, batch_size=32, n_epochs=2, num_options=3, policy_kwargs=dict(net_arch=[16]))


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1", "FourRooms-v0"])
@pytest.mark.parametrize("n_envs", [1, 3])
def test_discrete_and_continuous(env_id, n_envs):
    env = make_vec_env(env_id, n_envs=n_envs, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, **SMALL)
    model.learn(200, callback=DeliberationCostCallback())
    assert model.num_timesteps >= 200
    assert model.option_stats is not None and model.option_stats.usage.sum() == 0  # counters are reset at each dump
    assert model.deliberation is not None and model.deliberation.kappa.shape == (n_envs,)


@pytest.mark.parametrize(
    "mode",
    [
        dict(),  # original option-critic
        dict(deliberation_cost=0.02),  # Harb et al.
        dict(n_epochs=1, batch_size=None, gae_lambda=1.0, clip_range=None),  # A2OC
        dict(clip_range_vf=0.2, target_kl=0.01, normalize_advantage=False, ent_coef=0.01),
        dict(epsilon=lambda progress: 0.5 * progress),
    ],
)
def test_modes(mode, recording_logger):
    kwargs = {**SMALL, **mode}
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **kwargs)
    logger, writer = recording_logger
    model.set_logger(logger)
    model.learn(128)
    assert np.isfinite(model.logger.name_to_value["train/loss"])
    assert writer.values("deliberation/eta") == [kwargs.get("deliberation_cost", 0.0)] * 4


@pytest.mark.parametrize("rule", ["duration", "reselect", "literal"])
def test_flexible_cost_rules(rule, recording_logger):
    callback = DeliberationCostCallback(kappa_rule=rule, smoothing=0.3)
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **SMALL)
    logger, writer = recording_logger
    model.set_logger(logger)
    model.learn(128, callback=callback)
    assert callback.eta.shape == (1,) and 0.0 < callback.eta[0] <= 1.0
    etas = model.rollout_buffer.etas
    assert np.all((etas > 0) & (etas <= 1))
    logged_etas = writer.values("deliberation/eta")
    assert len(logged_etas) == 4 and logged_etas[-1] == pytest.approx(float(np.mean(etas)))
    assert len(writer.values("deliberation/kappa")) == 4


def test_discrete_observations():
    model = OptionCritic("MlpPolicy", IdentityEnv(4), seed=0, **SMALL)
    model.learn(64)


@pytest.mark.parametrize("keys", [{}, dict(intra_option_policies=True, intra_option_clip="own")], ids=["plain", "own-clip"])
def test_dict_observations(keys: dict):
    model = OptionCritic("MultiInputPolicy", SimpleMultiObsEnv(random_start=False), seed=0, **SMALL, **keys)
    model.learn(64)
    obs = model.get_env().reset()
    actions, options = model.predict(obs, deterministic=True)
    assert actions.shape == (1,) and options.shape == (1,)


def test_image_observations():
    env = FakeImageEnv(screen_height=40, screen_width=40, n_channels=1, discrete=True)
    model = OptionCritic("CnnPolicy", env, seed=0, n_steps=16, batch_size=16, n_epochs=1, num_options=2)
    model.learn(32)


def test_progress_bar_and_evaluation_callbacks(tmp_path):
    eval_env = make_vec_env("CartPole-v1", n_envs=1, seed=1)
    eval_callback = EvalCallback(eval_env, n_eval_episodes=2, eval_freq=64, log_path=str(tmp_path), verbose=0)
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **SMALL)
    model.learn(128, callback=[DeliberationCostCallback(), eval_callback], progress_bar=True)
    assert eval_callback.evaluations_results, "EvalCallback evaluated nothing"
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=2, deterministic=True)
    assert np.isfinite(mean) and std >= 0


def test_option_statistics_are_logged(recording_logger):
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **SMALL)
    logger, writer = recording_logger
    model.set_logger(logger)
    model.learn(320)
    last = writer.dumps[-1]
    for key in ["options/mean_duration", "options/switches_per_episode", "options/termination_prob", "train/termination_loss"]:
        assert key in last, key
    usage = [last[f"options/usage_{k}"] for k in range(3)]
    assert np.isclose(sum(usage), 1.0)
    assert last["options/live_options"] == sum(share >= 0.1 for share in usage)
    assert 0.0 <= last["options/usage_entropy"] <= 1.0
    assert 0.0 <= last["options/termination_prob"] <= 1.0
    assert last["options/mean_duration"] >= 1.0


def test_continuous_actions_are_clipped_in_predict():
    model = OptionCritic("MlpPolicy", "Pendulum-v1", seed=0, **{**SMALL, "policy_kwargs": dict(log_std_init=3.0)})
    env = gym.make("Pendulum-v1")
    obs, _ = env.reset(seed=0)
    actions, _ = model.predict(np.repeat(obs[None], 64, axis=0))
    assert actions.shape == (64, 1)
    assert np.all(actions <= 2.0) and np.all(actions >= -2.0)


def test_episode_recorder_counts_switches(tmp_path):
    from sb3_options import OptionEpisodeRecorder

    recorder = OptionEpisodeRecorder(tmp_path / "episodes.csv")
    model = OptionCritic("MlpPolicy", make_vec_env("CartPole-v1", n_envs=2, seed=0), seed=0, epsilon=0.5, **SMALL)
    model.learn(256, callback=recorder)
    assert len(recorder.episodes) >= 4
    assert sum(row["length"] for row in recorder.episodes) <= model.num_timesteps
    # With epsilon = 0.5 over three options, options do change within episodes.
    assert any(row["switches"] > 0 for row in recorder.episodes)
    assert all(0 <= row["switches"] < row["length"] for row in recorder.episodes)
    assert list(model.option_stats.episode_switches)[-1] == recorder.episodes[-1]["switches"]
    # Every step of an episode is in exactly one option
    assert all(sum(row[f"option_{k}"] for k in range(3)) == row["length"] for row in recorder.episodes)
    lines = (tmp_path / "episodes.csv").read_text().splitlines()
    assert lines[0] == "timestep,env,return,length,switches,option_0,option_1,option_2"
    assert len(lines) == len(recorder.episodes) + 1
    # A resumed run appends to the file with the columns it has (older files have no option columns)
    old = tmp_path / "old.csv"
    old.write_text("timestep,env,return,length,switches\n")
    model.learn(128, callback=OptionEpisodeRecorder(old), reset_num_timesteps=False)
    assert all(line.count(",") == 4 for line in old.read_text().splitlines())


def test_episode_recorder_info_keys(tmp_path):
    from sb3_options import OptionEpisodeRecorder

    env = make_vec_env("FourRooms-v0", n_envs=1, seed=0, env_kwargs=dict(goal_change_episodes=2))
    recorder = OptionEpisodeRecorder(tmp_path / "episodes.csv", info_keys=["goal", "absent"])
    model = OptionCritic("MlpPolicy", env, seed=0, **SMALL)
    model.learn(3000, callback=recorder)
    goals = [row["goal"] for row in recorder.episodes]
    assert len(goals) >= 3 and goals[:2] == [(7, 9), (7, 9)] and goals[2] != (7, 9)  # the goal moved after 2 episodes
    assert all(row["absent"] is None for row in recorder.episodes)
    assert (tmp_path / "episodes.csv").read_text().splitlines()[0].endswith(",option_2,goal,absent")
    with pytest.raises(ValueError, match="info_keys must be strings other than"):
        OptionEpisodeRecorder(info_keys=["return"])


def test_option_structure():
    from sb3_options.common.statistics import option_structure

    assert option_structure(np.array([5, 5, 5, 5])) == {"shares": [0.25] * 4, "entropy": 1.0, "live_options": 4}
    one = option_structure(np.array([0, 10, 0, 0]))
    assert one["entropy"] == 0.0 and one["live_options"] == 1
    skewed = option_structure(np.array([91, 9]))  # 9% is not live
    assert skewed["live_options"] == 1 and 0.0 < skewed["entropy"] < 1.0
    assert option_structure(np.array([7]))["entropy"] == 0.0
    assert option_structure(np.zeros(3))["live_options"] == 0


def test_option_statistics_match_a_step_by_step_count():
    """Segments, switches and per-option steps of each episode against a plain per-env count, on random sequences."""
    from sb3_options.common.statistics import OptionStatistics

    rng = np.random.default_rng(0)
    n_envs, num_options = 3, 3
    stats = OptionStatistics(n_envs, num_options)
    starts = np.ones(n_envs, dtype=bool)
    episodes = [[] for _ in range(n_envs)]  # options of each env's current episode
    finished = []
    for _ in range(400):
        options = rng.integers(num_options, size=n_envs) if rng.random() < 0.3 else stats._previous_options.copy()
        options = np.where(starts, rng.integers(num_options, size=n_envs), options)
        stats.on_options(options, starts)
        for env in range(n_envs):
            episodes[env] = [options[env]] if starts[env] else [*episodes[env], options[env]]
            expected = np.bincount(episodes[env], minlength=num_options)
            np.testing.assert_array_equal(stats.current_option_steps[env], expected)
            assert stats.current_switches[env] == np.count_nonzero(np.diff(episodes[env]))
        dones = rng.random(n_envs) < 0.05
        stats.on_dones(dones)
        finished += [np.count_nonzero(np.diff(episodes[env])) for env in np.flatnonzero(dones)]
        starts = dones
    assert finished and list(stats.episode_switches) == finished[-len(stats.episode_switches) :]
