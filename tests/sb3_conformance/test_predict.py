"""
OptionCritic against the cases of Stable-Baselines3 2.9's ``tests/test_predict.py``.

OptionCritic's ``predict`` is stateful: the ``state`` it returns is the option in force in each env, to be passed back
with ``episode_start`` (as RecurrentPPO carries its LSTM state). The cases after SB3's check that contract.
"""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.envs import FakeImageEnv, IdentityEnv
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.utils import get_device
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_options import OptionCritic

KWARGS = dict(n_steps=32, batch_size=32, n_epochs=1, num_options=2, policy_kwargs=dict(net_arch=[16]))


class SubClassedBox(spaces.Box):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)


class CustomSubClassedSpaceEnv(gym.Env):
    def __init__(self):
        super().__init__()
        self.observation_space = SubClassedBox(-1, 1, shape=(2,), dtype=np.float32)
        self.action_space = SubClassedBox(-1, 1, shape=(2,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, bool(self.np_random.random() > 0.5), False, {}


class ObservationSpaceEnv(gym.Env):
    """Any observation space, Discrete actions."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space | None = None):
        super().__init__()
        self.observation_space = observation_space
        self.action_space = action_space or spaces.Discrete(3)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


def test_env():
    check_env(CustomSubClassedSpaceEnv(), skip_render_check=True)


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_auto_wrap(env_id):
    """A gym.Env is wrapped into a VecEnv."""
    model = OptionCritic("MlpPolicy", gym.make(env_id), seed=0, **KWARGS)
    assert model.get_env().num_envs == 1
    model.learn(64)
    assert model.num_timesteps == 64


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])
@pytest.mark.parametrize("device", ["cpu", "cuda", "auto"])
def test_predict(env_id, device):
    if device == "cuda" and not th.cuda.is_available():
        pytest.skip("CUDA not available")

    model = OptionCritic("MlpPolicy", env_id, device=device, seed=0, **KWARGS)
    assert get_device(device).type == model.policy.device.type

    env = gym.make(env_id)
    vec_env = DummyVecEnv([lambda: gym.make(env_id), lambda: gym.make(env_id)])

    obs, _ = env.reset(seed=0)
    action, state = model.predict(obs)
    assert isinstance(action, np.ndarray)
    assert action.shape == env.action_space.shape
    assert env.action_space.contains(action)
    assert state.shape == (1,)

    vec_env_obs = vec_env.reset()
    action, state = model.predict(vec_env_obs)
    assert isinstance(action, np.ndarray)
    assert action.shape == (vec_env_obs.shape[0], *env.action_space.shape)
    assert state.shape == (vec_env_obs.shape[0],)
    assert all(env.action_space.contains(a) for a in action)

    # The counterpart of DQN's epsilon-greedy case: random options over options
    model.policy.epsilon.fill_(1.0)
    action, state = model.predict(obs, deterministic=False)
    assert action.shape == env.action_space.shape
    assert env.action_space.contains(action)
    assert 0 <= state[0] < model.num_options
    action, _ = model.predict(vec_env_obs, deterministic=False)
    assert action.shape[0] == vec_env_obs.shape[0]


def test_epsilon_greedy_discrete_observation():
    """A non-vectorized Discrete observation is not mistaken for a batch."""
    env = IdentityEnv(2)
    model = OptionCritic("MlpPolicy", env, epsilon=1.0, **KWARGS)
    obs, _ = env.reset(seed=0)
    action, state = model.predict(obs, deterministic=False)
    assert env.action_space.contains(action)
    assert np.ndim(action) == 0 and state.shape == (1,)


def test_subclassed_space_env():
    env = CustomSubClassedSpaceEnv()
    model = OptionCritic("MlpPolicy", env, seed=0, **{**KWARGS, "policy_kwargs": dict(net_arch=[32])})
    model.learn(64)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs)
    assert action.shape == (2,) and env.action_space.contains(action)
    env.step(action)


def test_mixing_gym_vecenv_api():
    env = gym.make("CartPole-v1")
    model = OptionCritic("MlpPolicy", env, **KWARGS)
    # reset() of a gym.Env returns (obs, info)
    wrong_obs = env.reset()
    with pytest.raises(ValueError, match=r"mixing Gym API"):
        model.predict(wrong_obs)


@pytest.mark.parametrize(
    "policy, observation_space",
    [
        ("MlpPolicy", spaces.Discrete(4)),
        ("MlpPolicy", spaces.MultiDiscrete([3, 2])),
        ("MlpPolicy", spaces.MultiBinary(3)),
        ("MlpPolicy", spaces.Box(-1, 1, shape=(3,), dtype=np.float32)),
        ("MlpPolicy", spaces.Box(-1, 1, shape=(2, 3), dtype=np.float32)),
        ("CnnPolicy", spaces.Box(0, 255, shape=(40, 40, 1), dtype=np.uint8)),
        (
            "MultiInputPolicy",
            spaces.Dict({"a": spaces.Box(-1, 1, shape=(2,), dtype=np.float32), "b": spaces.Discrete(3)}),
        ),
    ],
)
@pytest.mark.parametrize("action_space", [spaces.Discrete(3), spaces.Box(-1, 1, shape=(2,), dtype=np.float32)])
def test_predict_observation_spaces(policy, observation_space, action_space):
    """Single and batched observations of each observation space give actions of the right shape."""
    observation_space.seed(0)
    env = ObservationSpaceEnv(observation_space, action_space)
    policy_kwargs = dict(net_arch=[16])
    if policy == "CnnPolicy":
        policy_kwargs["features_extractor_kwargs"] = dict(features_dim=16)
    model = OptionCritic(policy, env, seed=0, **{**KWARGS, "policy_kwargs": policy_kwargs})

    single = observation_space.sample()
    action, state = model.predict(single, deterministic=True)
    assert action.shape == action_space.shape and action_space.contains(action)
    assert state.shape == (1,)

    samples = [observation_space.sample() for _ in range(3)]
    if isinstance(observation_space, spaces.Dict):
        batch = {key: np.stack([sample[key] for sample in samples]) for key in observation_space.spaces}
    else:
        batch = np.stack(samples)
    actions, states = model.predict(batch, deterministic=True)
    assert actions.shape == (3, *action_space.shape)
    assert states.shape == (3,)
    assert all(action_space.contains(a) for a in actions)


def test_predict_image_env_channel_first():
    env = FakeImageEnv(screen_height=40, screen_width=40, n_channels=1, channel_first=True)
    model = OptionCritic("CnnPolicy", env, **{**KWARGS, "policy_kwargs": dict(features_extractor_kwargs=dict(features_dim=8))})
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action)


# --- the state of predict: the option in force in each env ---

NUM_OPTIONS = 4
GREEDY_OPTION = 2


def _controlled_model(termination_bias: float, epsilon: float = 0.0) -> OptionCritic:
    """
    Heads set by hand on IdentityEnv(4): option 2 is the greedy one, option ``k`` takes action ``k`` deterministically,
    and every option terminates with probability ``sigmoid(termination_bias)``.
    """
    # Linear heads on the one-hot observation
    policy_kwargs = dict(net_arch=dict(pi=[], vf=[]))
    model = OptionCritic(
        "MlpPolicy",
        IdentityEnv(4),
        num_options=NUM_OPTIONS,
        epsilon=epsilon,
        n_steps=32,
        batch_size=32,
        policy_kwargs=policy_kwargs,
    )
    policy = model.policy
    with th.no_grad():
        policy.termination_net.weight.zero_()
        policy.termination_net.bias.fill_(termination_bias)
        policy.option_value_net.weight.zero_()
        policy.option_value_net.bias.copy_(th.tensor([0.0, 0.0, 5.0, 0.0]))
        policy.action_net.weight.zero_()
        bias = th.zeros(NUM_OPTIONS, policy.action_dim)
        bias[th.arange(NUM_OPTIONS), th.arange(NUM_OPTIONS)] = 10.0
        policy.action_net.bias.copy_(bias.flatten())
    return model


OBS = np.array([0, 1, 2])  # a batch of three Discrete(4) observations


@pytest.mark.parametrize("deterministic", [True, False])
def test_predict_without_state_chooses_new_options(deterministic):
    model = _controlled_model(termination_bias=-20.0)
    actions, options = model.predict(OBS, deterministic=deterministic)
    np.testing.assert_array_equal(options, [GREEDY_OPTION] * 3)
    np.testing.assert_array_equal(actions, options)


@pytest.mark.parametrize("deterministic", [True, False])
def test_predict_state_keeps_options_that_do_not_terminate(deterministic):
    model = _controlled_model(termination_bias=-20.0)
    state = np.array([0, 1, 3])
    # episode_start=None: no episode starts
    actions, options = model.predict(OBS, state=state, deterministic=deterministic)
    np.testing.assert_array_equal(options, state)
    np.testing.assert_array_equal(actions, state)
    # Feeding the state back keeps it
    for _ in range(3):
        actions, options = model.predict(
            OBS, state=options, episode_start=np.zeros(3, dtype=bool), deterministic=deterministic
        )
        np.testing.assert_array_equal(options, state)


@pytest.mark.parametrize("deterministic", [True, False])
def test_predict_episode_start_resets_the_option(deterministic):
    model = _controlled_model(termination_bias=-20.0)
    _, options = model.predict(
        OBS, state=np.array([0, 1, 3]), episode_start=np.array([True, False, True]), deterministic=deterministic
    )
    np.testing.assert_array_equal(options, [GREEDY_OPTION, 1, GREEDY_OPTION])


@pytest.mark.parametrize("deterministic", [True, False])
def test_predict_terminated_options_are_replaced(deterministic):
    model = _controlled_model(termination_bias=20.0)
    _, options = model.predict(
        OBS, state=np.array([0, 1, 3]), episode_start=np.zeros(3, dtype=bool), deterministic=deterministic
    )
    np.testing.assert_array_equal(options, [GREEDY_OPTION] * 3)


def test_predict_epsilon_explores_only_when_not_deterministic():
    model = _controlled_model(termination_bias=-20.0, epsilon=1.0)
    obs = np.zeros(400, dtype=np.int64)
    _, options = model.predict(obs, deterministic=True)
    assert set(options.tolist()) == {GREEDY_OPTION}
    _, options = model.predict(obs, deterministic=False)
    assert set(options.tolist()) == set(range(NUM_OPTIONS))


def test_predict_rejects_invalid_state():
    model = _controlled_model(termination_bias=0.0)
    with pytest.raises(ValueError, match="state"):
        model.predict(OBS, state=np.array([0, 1, NUM_OPTIONS]))
    with pytest.raises(ValueError, match="state"):
        model.predict(OBS, state=np.array([-1, 0, 0]))


def test_evaluate_policy_runs_the_options():
    """evaluate_policy threads the state and episode_start through predict."""
    model = _controlled_model(termination_bias=-20.0)
    with th.no_grad():
        # The greedy option is the observation; option k takes action k: IdentityEnv rewards action == observation
        model.policy.option_value_net.weight.copy_(5.0 * th.eye(NUM_OPTIONS))
        model.policy.option_value_net.bias.zero_()
    env = IdentityEnv(4, ep_length=8)
    env.action_space.seed(0)
    # The option chosen at the first observation is kept for the whole episode: rewarded only where the
    # observation comes back to the first one. Chosen afresh at each step (state dropped), it would score 8.
    mean_reward, _ = evaluate_policy(model, env, n_eval_episodes=3, deterministic=True, warn=False)
    assert 1.0 <= mean_reward < 8.0
    # Made to terminate at every step, the options follow the observation
    with th.no_grad():
        model.policy.termination_net.bias.fill_(20.0)
    mean_reward, _ = evaluate_policy(model, env, n_eval_episodes=3, deterministic=True, warn=False)
    assert mean_reward == 8.0


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_forward_as_actor_critic_policy(env_id):
    # policy(obs) returns (actions, values, log_prob) with gradients on, as ActorCriticPolicy's forward does
    model = OptionCritic("MlpPolicy", env_id, seed=0, **KWARGS)
    obs = th.as_tensor(np.stack([model.observation_space.sample() for _ in range(3)]))
    for deterministic in (True, False):
        actions, values, log_prob = model.policy(obs, deterministic=deterministic)
        assert actions.shape == (3, *model.action_space.shape) and values.shape == (3, 1) and log_prob.shape == (3,)
        assert values.requires_grad and log_prob.requires_grad
    # deterministic: what predict gives at an episode start
    expected, _ = model.predict(obs.numpy(), deterministic=True)
    actions = model.policy(obs, deterministic=True)[0].detach().numpy()
    if isinstance(model.action_space, spaces.Box):
        actions = np.clip(actions, model.action_space.low, model.action_space.high)
    np.testing.assert_array_equal(actions, expected)


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
@pytest.mark.parametrize("grad", [True, False])
def test_deterministic_forward_exports(env_id, grad):
    # SB3's export recipe (a module whose forward is policy(obs, deterministic=True)) through torch.export with a
    # dynamic batch: the exported graph gives predict's actions at an episode start, on a batch it was not made with
    model = OptionCritic("MlpPolicy", env_id, seed=0, **KWARGS)

    class Exported(th.nn.Module):
        def __init__(self, policy):
            super().__init__()
            self.policy = policy

        def forward(self, observation):
            return self.policy(observation, deterministic=True)

    example = th.zeros(2, *model.observation_space.shape)
    with th.set_grad_enabled(grad):
        exported = th.export.export(
            Exported(model.policy.eval()), (example,), dynamic_shapes={"observation": {0: th.export.Dim("batch")}}
        )
    obs = np.random.default_rng(0).normal(size=(64, *model.observation_space.shape)).astype(np.float32)
    with th.no_grad():
        actions = exported.module()(th.as_tensor(obs))[0].numpy()
    if isinstance(model.action_space, spaces.Box):
        actions = np.clip(actions, model.action_space.low, model.action_space.high)
    np.testing.assert_array_equal(actions, model.predict(obs, deterministic=True)[0])


def test_predict_values_is_the_value_under_the_policy_over_options():
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, epsilon=0.2, **KWARGS)
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(5, 4)).astype(np.float32))
    with th.no_grad():
        q = model.policy.forward_heads(obs).option_values
        expected = 0.8 * q.max(dim=1).values + 0.2 * q.mean(dim=1)
        # lerp and the explicit sum round differently in float32: values near 0 differ by ~1e-7 absolute
        np.testing.assert_allclose(model.policy.predict_values(obs).squeeze(1).numpy(), expected.numpy(), rtol=1e-6, atol=1e-6)
