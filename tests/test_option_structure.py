"""The option structure of greedy Four-Rooms episodes, and the callback that logs it during training."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sb3_options import DeliberationCostCallback, FourRoomsStructureCallback, OptionCritic
from sb3_options.common.statistics import option_agreement
from sb3_options.envs.option_structure import four_rooms_option_structure


class RoomOptions:
    """
    Scripted model: the option in force is the room of the cell (kept through a doorway), the action a fixed walk;
    the terminations are 0.8 at the doorways and 0.1 elsewhere.
    """

    num_options = 4

    def __init__(self, env: gym.Env):
        self.grid = env.unwrapped
        self.option = 0
        self.policy = self

    def termination_probabilities(self, obs_batch: np.ndarray) -> np.ndarray:
        cells = [self.grid.index_to_cell(int(i)) for i in obs_batch.argmax(axis=1)]
        at_doorway = np.array([cell in self.grid.doorways for cell in cells])
        return np.repeat(np.where(at_doorway, 0.8, 0.1)[:, None], self.num_options, axis=1)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        row, col = self.grid.agent_cell
        if self.grid.rooms[row, col] >= 0:
            self.option = int(self.grid.rooms[row, col])
        return np.array([3 if not self.grid.wall_mask[row, col + 1] else 1]), np.array([self.option])


def test_room_options_score_pure_rooms_and_doorway_terminations():
    env = gym.make("FourRooms-v0", goal_change_episodes=None)
    structure = four_rooms_option_structure(RoomOptions(env), env, n_episodes=10)
    assert structure["room_purity"] == 1.0
    assert structure["doorway_termination_ratio"] == pytest.approx(8.0)
    assert 1 <= structure["live_options"] <= 4
    assert 1.0 <= structure["options_per_episode"] <= 4.0


def test_one_option_everywhere_is_one_live_option_per_episode():
    env = gym.make("FourRooms-v0", goal_change_episodes=None)
    model = RoomOptions(env)
    model.predict = lambda *args, **kwargs: (np.array([int(np.random.default_rng(0).integers(4))]), np.array([2]))
    structure = four_rooms_option_structure(model, env, n_episodes=3)
    assert structure["live_options"] == 1 and structure["options_per_episode"] == 1.0
    # option 2 crosses rooms as it pleases: its purity is its most visited room's share, below 1 unless it stayed in one
    assert 0.25 <= structure["room_purity"] <= 1.0


def test_the_structure_needs_a_four_rooms_env_and_episodes():
    env = gym.make("FourRooms-v0", goal_change_episodes=None)
    with pytest.raises(ValueError, match="n_episodes"):
        four_rooms_option_structure(RoomOptions(env), env, n_episodes=0)
    with pytest.raises(TypeError, match="FourRoomsEnv"):
        four_rooms_option_structure(RoomOptions(env), gym.make("CartPole-v1"), n_episodes=1)


def _trained(callbacks: list) -> OptionCritic:
    th.manual_seed(0)
    model = OptionCritic(
        "MlpPolicy", "FourRooms-v0", n_steps=64, batch_size=32, n_epochs=1, seed=0, policy_kwargs=dict(net_arch=[])
    )
    model.learn(256, callback=[DeliberationCostCallback(), *callbacks])
    return model


def test_the_callback_logs_the_structure_and_leaves_training_as_it_was():
    callback = FourRoomsStructureCallback(eval_freq=128, n_episodes=2)
    recorded: dict[str, float] = {}
    with_callback = _trained([callback])
    original_record = with_callback.logger.record
    assert callback.last_structure is not None
    assert set(callback.last_structure) == {"live_options", "options_per_episode", "room_purity", "doorway_termination_ratio"}
    # the logger receives the same numbers under eval/
    with_callback.logger.record = lambda key, value, exclude=None: recorded.__setitem__(key, value)
    callback.n_calls = callback.eval_freq - 1
    callback.on_step()
    with_callback.logger.record = original_record
    assert recorded == {f"eval/{key}": value for key, value in callback.last_structure.items()}
    without = _trained([])
    plain = without.policy.state_dict()
    for name, after in with_callback.policy.state_dict().items():
        assert th.equal(after, plain[name]), name


def test_the_callback_rejects_bad_settings_and_other_envs():
    with pytest.raises(ValueError, match="eval_freq"):
        FourRoomsStructureCallback(eval_freq=0)
    with pytest.raises(ValueError, match="n_episodes"):
        FourRoomsStructureCallback(n_episodes=True)
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=32, batch_size=32, seed=0)
    with pytest.raises(TypeError, match="Four-Rooms training env"):
        model.learn(32, callback=FourRoomsStructureCallback(eval_freq=16))


def test_option_agreement_is_the_mean_weight_of_the_options_not_in_force():
    # two steps, three options: the other options' weights min(1, pi_w / pi_in_force) are (1, 0.5) and (0.25, 1)
    log_probs = np.log(np.array([[0.2, 0.4, 0.1], [0.8, 0.2, 0.8]]))
    options = np.array([0, 2])
    assert option_agreement(log_probs, options) == pytest.approx((1.5 / 2 + 1.25 / 2) / 2)
    assert np.isnan(option_agreement(log_probs[:, :1], np.zeros(2, dtype=int)))  # one option: no other to weigh


def test_option_agreement_is_logged_and_starts_near_one_with_gaussian_options():
    # the options' heads start alike, so each would take the actions of the one in force (own clip: the weights exist)
    model = OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=32, n_epochs=1, seed=0)
    assert model.intra_option_clip == "own"
    model.learn(64)
    agreement = model.logger.name_to_value["train/option_agreement"]
    assert 0.9 < agreement <= 1.0
