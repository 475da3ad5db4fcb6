"""Behaviour of the option-critic updates on tiny hand-made problems."""

import copy

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import IdentityEnv, SimpleMultiObsEnv
from stable_baselines3.common.logger import configure

from sb3_options import DeliberationCostCallback, OptionCritic
from sb3_options.common.buffers import OptionRolloutBuffer
from sb3_options.common.utils import random_options
from sb3_options.option_critic.policies import gather_options


def make_tabular_model(**kwargs) -> OptionCritic:
    """One-hot observations (Discrete(3)), linear heads, plain SGD: each head's parameters move only with its own loss."""
    params = dict(
        n_steps=4,
        batch_size=None,
        n_epochs=1,
        num_options=2,
        epsilon=0.0,
        vf_coef=0.0,
        normalize_advantage=False,
        max_grad_norm=1e6,
        learning_rate=0.5,
        policy_kwargs=dict(net_arch=[], ortho_init=False, optimizer_class=th.optim.SGD, optimizer_kwargs={}),
        # the option-critic of the papers, whose gradients the tests write out
        intra_option_policies=False,
        intra_option_values=False,
        normalize_termination_advantage=False,
    )
    params.update(kwargs)
    return OptionCritic("MlpPolicy", IdentityEnv(3), seed=0, **params)


def fill_buffer(model: OptionCritic, previous_option: int, eta: float, starts: float = 0.0) -> None:
    """All four stored steps are in state 0 with option ``1``; the option before was ``previous_option``."""
    buffer = model.rollout_buffer
    buffer.reset()
    for _ in range(model.n_steps):
        buffer.add(
            np.array([0]),
            np.array([[0]]),
            np.array([0.0]),
            np.array([starts]),
            th.zeros(1),
            th.zeros(1),
            option=np.array([1]),
            previous_option=np.array([previous_option]),
            termination=np.array([0.0]),
            eta=np.array([eta]),
            termination_eta=np.array([eta]),
        )
    buffer.compute_returns_and_advantage(last_values=th.zeros(1), dones=np.array([False]))
    buffer.advantages[:] = 0.0  # isolate the termination gradient


def set_option_values(model: OptionCritic, values: list[float]) -> None:
    with th.no_grad():
        model.policy.option_value_net.weight.zero_()
        model.policy.option_value_net.bias.copy_(th.tensor(values))


def beta(model: OptionCritic, state: int = 0) -> np.ndarray:
    return model.policy.termination_probabilities(np.array([state]))[0]


def train_once(model: OptionCritic) -> None:
    model._logger = None
    from stable_baselines3.common.logger import configure

    model.set_logger(configure(None, []))
    model.train()


def test_termination_rises_where_the_option_advantage_is_negative():
    model = make_tabular_model()
    set_option_values(model, [0.0, 1.0])  # option 0 is worse than V = max Q = 1 by 1
    fill_buffer(model, previous_option=0, eta=0.0)
    before = beta(model)
    train_once(model)
    after = beta(model)
    assert after[0] > before[0]  # the bad option terminates more
    assert after[1] == pytest.approx(before[1])  # the other option's termination is untouched


def test_large_deliberation_cost_lowers_termination():
    model = make_tabular_model()
    set_option_values(model, [0.0, 1.0])
    fill_buffer(model, previous_option=0, eta=10.0)  # Q - V + eta = 9 > 0: terminating is too costly
    before = beta(model)
    train_once(model)
    assert beta(model)[0] < before[0]


def test_best_option_with_no_cost_terminates_less_only_by_the_cost():
    # For the greedy option, Q - V = 0: without cost no termination gradient, with cost it is pushed down.
    model = make_tabular_model()
    set_option_values(model, [0.0, 1.0])
    fill_buffer(model, previous_option=1, eta=0.0)
    before = beta(model)
    train_once(model)
    assert beta(model)[1] == pytest.approx(before[1], abs=1e-7)


def test_termination_is_masked_at_episode_starts():
    model = make_tabular_model()
    set_option_values(model, [0.0, 1.0])
    fill_buffer(model, previous_option=0, eta=0.0, starts=1.0)
    before = beta(model)
    train_once(model)
    np.testing.assert_allclose(beta(model), before, atol=1e-7)


def test_gradient_clipping_follows_a_replaced_policy():
    """train() lists the parameters it clips once per call to learn: a policy object put in place afterwards is the
    one whose gradient norm is clipped (the update of SGD at learning rate 0.5 stays within 0.5 * max_grad_norm)."""
    import copy

    model = make_tabular_model(max_grad_norm=1e-3)
    set_option_values(model, [0.0, 1.0])
    fill_buffer(model, previous_option=0, eta=0.0)
    train_once(model)  # lists the first policy's parameters
    model.policy = copy.deepcopy(model.policy)
    before = th.cat([p.detach().flatten().clone() for p in model.policy.parameters()])
    train_once(model)
    after = th.cat([p.detach().flatten() for p in model.policy.parameters()])
    assert 0 < th.linalg.vector_norm(after - before).item() <= 0.5 * 1e-3 * (1 + 1e-4)


def test_termination_gradient_sign_with_respect_to_logits():
    # d loss / d termination bias = beta (1 - beta) (Q - V + eta): negative for a bad option.
    model = make_tabular_model(learning_rate=1.0)
    set_option_values(model, [0.0, 1.0])
    fill_buffer(model, previous_option=0, eta=0.25)
    bias_before = model.policy.termination_net.bias.detach().clone()
    weight_before = model.policy.termination_net.weight.detach().clone()
    b = beta(model)[0]
    train_once(model)
    step = (model.policy.termination_net.bias.detach() - bias_before)[0].item()
    weight_step = (model.policy.termination_net.weight.detach() - weight_before)[0, 0].item()
    expected = -b * (1 - b) * (0.0 - 1.0 + 0.25)
    assert step == pytest.approx(expected, rel=1e-4)
    assert weight_step == pytest.approx(expected, rel=1e-4)  # one-hot input of state 0


def test_critic_target_bootstraps_through_termination():
    gamma = 0.9
    model = OptionCritic(
        "MlpPolicy",
        "CartPole-v1",
        seed=0,
        n_steps=1,
        batch_size=None,
        n_epochs=1,
        gamma=gamma,
        gae_lambda=1.0,
        epsilon=0.3,
        normalize_advantage=False,
    )
    from stable_baselines3.common.callbacks import CallbackList

    model._setup_learn(1, None)
    callback = CallbackList([])
    callback.init_callback(model)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=1)
    buffer = model.rollout_buffer
    option = int(buffer.options[0, 0])
    with th.no_grad():
        heads = model.policy.forward_heads(th.as_tensor(model._last_obs))
    q = heads.option_values[0].numpy()
    b = heads.termination_probs[0, option].item()
    v = 0.7 * q.max() + 0.3 * q.mean()  # epsilon-greedy value of the policy over options
    continuation = (1 - b) * q[option] + b * v
    assert buffer.returns[0, 0] == pytest.approx(buffer.rewards[0, 0] + gamma * continuation, rel=1e-5)


def test_each_env_uses_its_own_option():
    env = make_vec_env("CartPole-v1", n_envs=3, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, n_steps=2, batch_size=None, n_epochs=1, num_options=3)
    with th.no_grad():
        model.policy.termination_net.bias.fill_(-50.0)  # options never terminate
    model._setup_learn(6, None)
    from stable_baselines3.common.callbacks import CallbackList

    callback = CallbackList([])
    callback.init_callback(model)
    model._last_options = np.array([2, 0, 1])
    model._last_episode_starts = np.zeros(3, dtype=bool)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=2)
    buffer = model.rollout_buffer
    np.testing.assert_array_equal(buffer.options[0], [2, 0, 1])
    obs = th.as_tensor(buffer.observations[0])
    with th.no_grad():
        heads = model.policy.forward_heads(obs)
    for env_idx, option in enumerate([2, 0, 1]):
        log_probs = th.log_softmax(heads.action_params[env_idx, option], dim=-1)
        action = int(buffer.actions[0, env_idx, 0])
        assert buffer.log_probs[0, env_idx] == pytest.approx(log_probs[action].item(), rel=1e-5)
        assert buffer.values[0, env_idx] == pytest.approx(heads.option_values[env_idx, option].item(), rel=1e-5)


def test_set_training_mode_sets_every_modules_flag_as_train_does():
    class Dropper(th.nn.Module):
        """A module with its own train(): it must still be called."""

        def __init__(self):
            super().__init__()
            self.calls: list[bool] = []
            self.inner = th.nn.Dropout(0.5)

        def train(self, mode: bool = True):
            self.calls.append(mode)
            return super().train(mode)

    policy = OptionCritic("MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(share_features_extractor=False)).policy
    policy.extra = Dropper()
    for mode in (False, True, False):
        policy.set_training_mode(mode)
        assert {module.training for module in policy.modules()} == {mode}
    assert policy.extra.calls == [False, True, False]
    with pytest.raises(ValueError, match="boolean"):
        policy.set_training_mode(1)  # type: ignore[arg-type]


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_continuation_values_are_the_heads_value_of_arriving_with_the_option(env_id):
    model = OptionCritic("MlpPolicy", env_id, seed=0, num_options=3, policy_kwargs=dict(share_features_extractor=False))
    model.observation_space.seed(0)  # the space's own generator, which the model's seed leaves alone
    obs = th.as_tensor(np.stack([model.observation_space.sample() for _ in range(5)]))
    options = np.array([2, 0, 1, 1, 0])
    with th.no_grad():
        heads = model.policy.forward_heads(obs)
        values = model.policy.continuation_values(obs, options, 0.2)
    rows = np.arange(5)
    q, beta = heads.option_values.numpy(), heads.termination_probs.numpy()[rows, options]
    v = 0.8 * q.max(axis=1) + 0.2 * q.mean(axis=1)
    np.testing.assert_allclose(values.numpy(), (1 - beta) * q[rows, options] + beta * v, rtol=1e-6)


def test_gather_options_picks_each_rows_option():
    values = th.arange(24.0).view(4, 3, 2)
    options = th.tensor([2, 0, 1, 2])
    np.testing.assert_array_equal(gather_options(values, options).numpy(), [[4, 5], [6, 7], [14, 15], [22, 23]])
    np.testing.assert_array_equal(gather_options(values[..., 0], options).numpy(), [4, 6, 14, 22])
    # with gradients (gather) the same entries as without (indexing), and the gradient lands on them alone
    tracked = values.clone().requires_grad_(True)
    picked = gather_options(tracked, options.float())
    th.testing.assert_close(picked, gather_options(values, options.float()), rtol=0, atol=0)
    picked.sum().backward()
    assert tracked.grad.sum().item() == 8.0 and tracked.grad[0, 2].tolist() == [1.0, 1.0] and tracked.grad[0, 0].sum() == 0


def test_predict_carries_options():
    env = make_vec_env("CartPole-v1", n_envs=2, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, num_options=4)
    obs = env.reset()
    with th.no_grad():
        model.policy.termination_net.bias.fill_(-50.0)
    _, state = model.predict(obs, deterministic=True)
    greedy = model.policy.option_values(obs).argmax(axis=1)
    np.testing.assert_array_equal(state, greedy)
    # Without terminations the options are kept, whatever the option values say now
    kept = np.array([3, 1])
    _, state = model.predict(obs, state=kept, episode_start=np.array([False, False]), deterministic=False)
    np.testing.assert_array_equal(state, kept)
    # A new episode chooses again
    _, state = model.predict(obs, state=kept, episode_start=np.array([True, False]), deterministic=True)
    np.testing.assert_array_equal(state, [greedy[0], 1])
    with th.no_grad():
        model.policy.termination_net.bias.fill_(50.0)  # always terminate: greedy re-choice
    _, state = model.predict(obs, state=kept, episode_start=np.array([False, False]), deterministic=True)
    np.testing.assert_array_equal(state, greedy)
    with pytest.raises(ValueError, match="state"):
        model.predict(obs, state=np.array([7, 0]))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(num_options=0), "num_options"),
        (dict(num_options=2.5), "num_options"),
        (dict(epsilon=1.5), "epsilon"),
        (dict(epsilon=-0.1), "epsilon"),
        (dict(epsilon=lambda p: 2.0), "epsilon"),
        (dict(deliberation_cost=float("nan")), "deliberation_cost"),
        (dict(deliberation_cost=float("inf")), "deliberation_cost"),
        (dict(gamma=1.5), "gamma"),
        (dict(n_steps=0), "n_steps"),
        (dict(batch_size=0), "batch_size"),
        (dict(learning_rate="fast"), "learning_rate"),
        (dict(clip_range=-0.1), "clip_range"),
        (dict(termination_coef=float("nan")), "termination_coef"),
        (dict(num_options=3, policy_kwargs=dict(num_options=2)), "num_options"),
        (dict(policy_kwargs=dict(epsilon=0.5)), r"OptionCritic\(epsilon=\.\.\.\)"),
        (dict(rollout_buffer_class=RolloutBuffer), "rollout_buffer_class must be OptionRolloutBuffer"),
        (dict(rollout_buffer_class="OptionRolloutBuffer"), "rollout_buffer_class"),
        (dict(policy_kwargs=dict(shared_net_arch=[64, 0])), "shared_net_arch"),
        (dict(policy_kwargs=dict(shared_net_arch=64)), "shared_net_arch"),
        (dict(intra_option_values="yes"), "intra_option_values"),
        (dict(intra_option_policies=1), "intra_option_policies"),
        (dict(normalize_termination_advantage="yes"), "normalize_termination_advantage"),
        (dict(policy_kwargs=dict(termination_init=1.0)), "termination_init"),
        (dict(policy_kwargs=dict(termination_init="low")), "termination_init"),
        (dict(policy_kwargs=dict(detach_terminations="yes")), "detach_terminations"),
        (dict(policy_kwargs=dict(option_temperature=0.0)), "option_temperature"),
        (dict(policy_kwargs=dict(option_temperature=-0.1)), "option_temperature"),
        (dict(policy_kwargs=dict(option_temperature=float("nan"))), "option_temperature"),
    ],
)
def test_bad_hyperparameters(kwargs, message):
    with pytest.raises((ValueError, TypeError), match=message):
        OptionCritic("MlpPolicy", "CartPole-v1", **kwargs)


def _head_gradients(policy, obs: th.Tensor, head: str) -> dict[str, bool]:
    """Which parameter groups a head's output reaches with its gradient."""
    policy.zero_grad(set_to_none=True)
    getattr(policy.forward_heads(obs), head).sum().backward()
    reached = {}
    for group, module in [("shared", policy.shared_net), ("pi", policy.mlp_extractor.policy_net),
                          ("vf", policy.mlp_extractor.value_net)]:  # fmt: skip
        grads = [p.grad for p in module.parameters()]
        reached[group] = any(g is not None and bool(g.abs().sum() > 0) for g in grads)
    return reached


def test_shared_trunk_feeds_every_head(tmp_path):
    obs = th.randn(5, 3)
    separate = OptionCritic("MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(net_arch=[16]))
    assert _head_gradients(separate.policy, obs, "option_values") == {"shared": False, "pi": False, "vf": True}
    assert _head_gradients(separate.policy, obs, "action_params") == {"shared": False, "pi": True, "vf": False}

    kwargs = dict(shared_net_arch=[16, 8], net_arch=dict(pi=[], vf=[]))
    shared = OptionCritic("MlpPolicy", "Pendulum-v1", seed=0, n_steps=32, batch_size=32, policy_kwargs=kwargs)
    assert [layer.out_features for layer in shared.policy.shared_net if isinstance(layer, th.nn.Linear)] == [16, 8]
    for head in ("option_values", "termination_probs", "action_params"):
        assert _head_gradients(shared.policy, obs, head)["shared"], head
    shared.learn(64)
    shared.save(tmp_path / "shared.zip")
    loaded = OptionCritic.load(tmp_path / "shared.zip")
    assert loaded.policy.shared_net_arch == [16, 8]
    for name, value in shared.policy.state_dict().items():
        th.testing.assert_close(value, loaded.policy.state_dict()[name])


def test_detach_terminations_keeps_the_termination_gradient_in_its_head(tmp_path):
    obs = th.randn(5, 3)
    kwargs = dict(shared_net_arch=[16], net_arch=dict(pi=[8], vf=[8]))
    attached = OptionCritic("MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=kwargs)
    assert _head_gradients(attached.policy, obs, "termination_probs") == {"shared": True, "pi": True, "vf": False}
    detached = OptionCritic("MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(**kwargs, detach_terminations=True))
    assert _head_gradients(detached.policy, obs, "termination_probs") == {"shared": False, "pi": False, "vf": False}
    assert detached.policy.termination_net.weight.grad.abs().sum() > 0  # the head itself still learns
    # the same terminations, only their gradient stops
    th.testing.assert_close(
        detached.policy.forward_heads(obs).termination_probs, attached.policy.forward_heads(obs).termination_probs
    )
    detached.save(tmp_path / "detached.zip")
    assert OptionCritic.load(tmp_path / "detached.zip").policy.detach_terminations is True


def test_unsupported_spaces():
    class TupleActions(IdentityEnv):
        def __init__(self):
            super().__init__(3)
            self.action_space = spaces.Tuple((spaces.Discrete(2), spaces.Discrete(2)))

    with pytest.raises(TypeError, match="action space.*Discrete, Box, MultiDiscrete and MultiBinary"):
        OptionCritic("MlpPolicy", TupleActions())


def test_callback_needs_option_critic():
    with pytest.raises(TypeError, match="OptionCritic"):
        PPO("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16).learn(16, callback=DeliberationCostCallback())


class _NonFiniteEnv(IdentityEnv):
    """Discrete identity env whose reward (or observation) turns NaN at step 5."""

    def __init__(self, what: str):
        self.what = what
        self.steps = 0
        super().__init__(3)
        if what == "observation":
            self.observation_space = spaces.Box(-1, 1, (2,))

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        return (np.zeros(2, dtype=np.float32) if self.what == "observation" else obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        self.steps += 1
        if self.what == "observation":
            obs = np.full(2, np.nan if self.steps == 5 else 0.0, dtype=np.float32)
        elif self.steps == 5:
            reward = float("nan")
        return obs, reward, terminated, truncated, info


@pytest.mark.parametrize("what", ["reward", "observation"])
def test_non_finite_inputs_are_stopped_with_their_origin(what):
    model = OptionCritic("MlpPolicy", _NonFiniteEnv(what), seed=0, n_steps=8, batch_size=8, n_epochs=1)
    weights = {k: v.clone() for k, v in model.policy.state_dict().items()}
    with pytest.raises(ValueError, match=rf"Non-finite {what}.*env\(s\) \[0\] at timestep 5"):
        model.learn(16)
    for key, value in model.policy.state_dict().items():
        th.testing.assert_close(value, weights[key])  # nothing reached the weights


def test_termination_learning_rate_scale_has_its_own_group():
    model = OptionCritic(
        "MlpPolicy",
        "CartPole-v1",
        learning_rate=1e-3,
        n_steps=32,
        batch_size=32,
        policy_kwargs=dict(termination_lr_scale=0.25),
    )
    groups = model.policy.optimizer.param_groups
    assert [g["lr"] for g in groups] == pytest.approx([1e-3, 2.5e-4])
    termination_ids = {id(p) for p in model.policy.termination_net.parameters()}
    assert {id(p) for p in groups[1]["params"]} == termination_ids
    model.learn(64)  # the schedule is applied each update, and the scale survives it
    assert [g["lr"] for g in model.policy.optimizer.param_groups] == pytest.approx([1e-3, 2.5e-4])
    with pytest.raises(ValueError, match="termination_lr_scale"):
        OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(termination_lr_scale=-1.0))


def _three_options_after_one_rollout(**kwargs):
    """A 3-option CartPole model after one 64-step rollout and update: the model, that rollout, its options, heads."""
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=64, batch_size=None, num_options=3, seed=0,
                         policy_kwargs=dict(net_arch=[8]), **kwargs)  # fmt: skip
    model.learn(64)
    batch = next(model.rollout_buffer.get(None))
    return model, batch, batch.options.long(), model.policy.forward_heads(batch.observations)


def test_intra_option_values_correct_the_options_that_did_not_run():
    model, batch, options, heads = _three_options_after_one_rollout(intra_option_values=True)
    heads.option_values.retain_grad()
    log_prob = model.policy.action_distribution(heads, options).log_prob(batch.actions)
    loss = model._other_options_value_loss(heads, batch, options, log_prob)
    # the policy loss's log probabilities of every option, when it computed them, give the same loss
    every_log_prob = model._every_option_log_prob(heads, batch.actions)
    assert model._other_options_value_loss(heads, batch, options, log_prob, every_log_prob).item() == loss.item()
    loss.backward()
    grad = heads.option_values.grad
    own = th.zeros_like(grad, dtype=th.bool).scatter_(1, options.view(-1, 1), True)
    # The option in force is left to the usual (clipped) value loss; every other option moves towards the return
    assert th.all(grad[own] == 0)
    errors = batch.returns.unsqueeze(1) - heads.option_values.detach()
    assert th.all(th.sign(grad[~own]) == -th.sign(errors[~own]))
    # Weighted by min(1, pi_w(a|s) / pi_{w_t}(a|s)): never more than the plain squared error
    assert 0 < loss.item() <= (errors[~own] ** 2).mean().item() + 1e-6
    # With one option there is nothing else to correct
    single = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, num_options=1, intra_option_values=True)
    single.learn(16)
    batch = next(single.rollout_buffer.get(None))
    heads = single.policy.forward_heads(batch.observations)
    zeros = th.zeros(16, dtype=th.long)
    log_prob = single.policy.action_distribution(heads, zeros).log_prob(batch.actions)
    assert single._other_options_value_loss(heads, batch, zeros, log_prob).item() == 0.0


def test_intra_option_policies_move_every_option_towards_the_advantaged_action():
    model, batch, options, heads = _three_options_after_one_rollout(intra_option_policies=True)
    log_probs = model._every_option_log_prob(heads, batch.actions)
    log_probs.retain_grad()
    advantages = batch.advantages
    # at the rollout's parameters the ratios are pi_w / pi_{w_t}: the other options' terms are not clipped away where
    # they agree with the option in force; with no clipping, d loss / d log pi_w = -A r_w / sum rho: lower loss where A > 0
    model._intra_option_policy_loss(log_probs, batch.old_log_prob, options, advantages, clip_range=None).backward()
    grad = log_probs.grad
    assert th.all(th.sign(grad[advantages > 0]) <= 0) and th.all(th.sign(grad[advantages < 0]) >= 0)
    assert (grad[advantages != 0] != 0).all()  # every option, not only the one in force
    own = grad.gather(1, options.view(-1, 1)).squeeze(1)
    ratios = th.exp(log_probs.detach() - batch.old_log_prob.unsqueeze(1))
    agreement = th.exp(log_probs.detach() - log_probs.detach().gather(1, options.view(-1, 1))).clamp(max=1.0)
    expected = -advantages * ratios.gather(1, options.view(-1, 1)).squeeze(1) / agreement.sum(1) / len(advantages)
    assert th.allclose(own, expected, atol=1e-6)


def test_intra_option_policies_with_one_option_is_the_option_critic_loss():
    kwargs = dict(n_steps=32, batch_size=16, n_epochs=2, num_options=1, seed=3)
    plain = OptionCritic("MlpPolicy", "CartPole-v1", **kwargs).learn(64)
    intra = OptionCritic("MlpPolicy", "CartPole-v1", intra_option_policies=True, **kwargs).learn(64)
    for a, b in zip(plain.policy.parameters(), intra.policy.parameters(), strict=True):
        assert th.allclose(a, b, atol=1e-6)


def test_intra_option_clip_own_bounds_each_options_step_by_its_own_ratio():
    """intra_option_clip="own": every option's term is PPO's clip on its own ratio, weighted by its old agreement."""
    log_probs = th.log(th.tensor([[0.5, 0.9], [0.5, 0.9], [0.5, 0.01]])).requires_grad_(True)
    old_log_prob = th.log(th.tensor([0.5, 0.5, 0.5]))  # option 0 took the action, with probability 0.5
    options = th.zeros(3, dtype=th.long)
    advantages = th.tensor([1.0, -1.0, -1.0])
    # option 1 before the update: 0.9, 0.6 and 0.02 for that action (its own ratios 1, 1.5 and 0.5)
    old_option = th.log(th.tensor([[0.3, 0.9], [0.3, 0.6], [0.3, 0.02]]))  # column 0 is replaced by old_log_prob
    loss = OptionCritic._intra_option_policy_loss(log_probs, old_log_prob, options, advantages, 0.2, old_option)
    loss.backward()
    grad = log_probs.grad
    rho = th.tensor([[1.0, 1.0], [1.0, 1.0], [1.0, 0.04]])  # min(1, pi_{w,old} / pi_{w_t,old})
    # the option in force: PPO's term (ratio 1, inside the clip)
    assert th.allclose(grad[:, 0], -advantages / rho.sum(1) / 3)
    # option 1: at its own ratio 1 it learns from the positive advantage; at 1.5 with A < 0 it is pushed down by its
    # ratio (as PPO would); at 0.5 with A < 0 the clip stops it (PPO's trust region, around its own policy)
    assert th.isclose(grad[0, 1], th.tensor(-1.0 / 2 / 3)) and th.isclose(grad[1, 1], th.tensor(1.5 / 2 / 3))
    assert grad[2, 1] == 0
    # the behaviour clip on the same rows: option 1's ratio to the option in force is 1.8, outside the clip range
    # before any update, so that option 1 cannot learn from the positive advantage at all
    log_probs.grad = None
    OptionCritic._intra_option_policy_loss(log_probs, old_log_prob, options, advantages, 0.2).backward()
    assert log_probs.grad[0, 1] == 0 and th.isclose(log_probs.grad[1, 1], th.tensor(1.8 / 2 / 3))
    # one option: every weight is 1 and the ratio is PPO's, with or without the other options' old probabilities
    one = th.log(th.tensor([[0.6], [0.4]]))
    old = th.log(th.tensor([0.5, 0.5]))
    both = [
        OptionCritic._intra_option_policy_loss(one, old, th.zeros(2, dtype=th.long), th.tensor([1.0, -2.0]), 0.2, other)
        for other in (None, th.log(th.tensor([[0.1], [0.9]])))
    ]
    assert th.allclose(both[0], both[1])


class _PolicyBeforeUpdate(BaseCallback):
    """The policy's weights at the end of each rollout, i.e. before ``train`` changes them."""

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        self.state = copy.deepcopy(self.model.policy.state_dict())


@pytest.mark.parametrize(
    "policy, env, batch_size",
    [
        ("MlpPolicy", "Pendulum-v1", 16),
        ("MlpPolicy", "CartPole-v1", 16),
        ("MlpPolicy", "CartPole-v1", None),  # A2OC: the whole rollout at once
        ("MultiInputPolicy", SimpleMultiObsEnv, 16),
    ],
    ids=["box", "discrete", "a2oc", "dict"],
)
def test_intra_option_clip_own_stores_every_options_probability_before_the_update(policy, env, batch_size):
    venv = make_vec_env(env, n_envs=3, seed=0, env_kwargs=dict(random_start=False) if env is SimpleMultiObsEnv else None)
    model = OptionCritic(policy, venv, n_steps=16, batch_size=batch_size, n_epochs=2, num_options=3, seed=0,
                         intra_option_policies=True, intra_option_clip="own")  # fmt: skip
    before = _PolicyBeforeUpdate()
    model.learn(48, callback=before)
    batch = next(model.rollout_buffer.get(None))
    assert batch.old_option_log_probs.shape == (48, 3)
    heads = model.policy.forward_heads(batch.observations)
    after = model._every_option_log_prob(heads, batch.actions)
    assert not th.allclose(after, batch.old_option_log_probs)  # the update moved every option away from them
    # every row and every option, 3 envs: what the policy before the update gives on the flattened rollout
    model.policy.load_state_dict(before.state)
    heads = model.policy.forward_heads(batch.observations)
    assert th.allclose(model._every_option_log_prob(heads, batch.actions), batch.old_option_log_probs, atol=1e-5)
    in_force = batch.old_option_log_probs.gather(1, batch.options.long().view(-1, 1)).squeeze(1)
    assert th.allclose(in_force, batch.old_log_prob, atol=1e-4)
    # train() again on the same (now flattened) rollout recomputes them in the flat layout
    model.train()
    assert model.rollout_buffer.old_option_log_probs.shape == (48, 3)


def test_intra_option_clip_own_stays_finite_where_an_option_had_no_chance():
    """An option whose old probability of the action underflows: its term is 0, not NaN, whatever its new ratio."""
    log_probs = th.tensor([[-1.0, -5.0], [-1.0, -5.0]], requires_grad=True)
    old_option = th.tensor([[-1.0, -120.0], [-1.0, -60.0]])  # weights exp(-119) = 0 in float32, and exp(-59)
    for advantages in (th.tensor([-1.0, -1.0]), th.tensor([1.0, 1.0])):
        log_probs.grad = None
        loss = OptionCritic._intra_option_policy_loss(
            log_probs, th.tensor([-1.0, -1.0]), th.zeros(2, dtype=th.long), advantages, 0.2, old_option
        )
        loss.backward()
        assert th.isfinite(loss) and th.isfinite(log_probs.grad).all()


def test_intra_option_clip_is_checked(tmp_path):
    with pytest.raises(ValueError, match=r"intra_option_clip must be one of \('behaviour', 'own'\), got 'mine'"):
        OptionCritic("MlpPolicy", "CartPole-v1", intra_option_policies=True, intra_option_clip="mine")
    with pytest.raises(ValueError, match="intra_option_clip='own' needs intra_option_policies=True"):
        OptionCritic("MlpPolicy", "CartPole-v1", intra_option_policies=False, intra_option_clip="own")
    # the defaults: the keys on, with the own-ratio clip; off with the option-weighted multi-update, or when asked
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16)
    assert (model.intra_option_policies, model.intra_option_values, model.intra_option_clip) == (True, True, "own")
    assert model.normalize_termination_advantage
    weighted = OptionCritic("MlpPolicy", "CartPole-v1", option_weighted_updates=0.5)
    assert not weighted.intra_option_policies and not weighted.intra_option_values
    assert weighted.intra_option_clip == "behaviour"
    assert OptionCritic("MlpPolicy", "CartPole-v1", intra_option_policies=False).intra_option_clip == "behaviour"
    OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, intra_option_policies=False).save(tmp_path / "model")
    with pytest.raises(ValueError, match="intra_option_clip='own' needs intra_option_policies=True"):
        OptionCritic.load(tmp_path / "model", intra_option_clip="own")
    loaded = OptionCritic.load(tmp_path / "model", intra_option_policies=True, intra_option_clip="own")
    assert loaded.intra_option_clip == "own"


@pytest.mark.parametrize(
    "option_keys",
    [
        {},
        dict(intra_option_policies=True, intra_option_values=True, normalize_termination_advantage=True),
        dict(intra_option_policies=True, intra_option_clip="own"),
    ],
    ids=["option-critic", "lunarlander-keys", "own-clip"],
)
def test_one_option_update_is_ppos_update(option_keys: dict):
    """num_options=1 with a deliberation cost: the same weights and samples give PPO's update (issue #15)."""
    common = dict(n_steps=32, batch_size=16, n_epochs=2, ent_coef=0.01, seed=0)
    ppo = PPO("MlpPolicy", "CartPole-v1", **common)
    model = OptionCritic("MlpPolicy", "CartPole-v1", num_options=1, deliberation_cost=0.5, **option_keys, **common)
    # the one option's heads are PPO's action and value nets; the termination head and epsilon are the option parts
    shared = {name: name.replace("option_value_net", "value_net") for name in model.policy.state_dict()}
    shared = {name: ppo_name for name, ppo_name in shared.items() if ppo_name in ppo.policy.state_dict()}
    assert len(shared) == len(ppo.policy.state_dict())
    state = model.policy.state_dict()
    state.update({name: ppo.policy.state_dict()[ppo_name].clone() for name, ppo_name in shared.items()})
    model.policy.load_state_dict(state)

    rng = np.random.default_rng(0)
    for algo in (ppo, model):
        algo.set_logger(configure(None, []))
        algo.rollout_buffer.reset()
    for _ in range(common["n_steps"]):
        step = dict(
            obs=rng.normal(size=(1, 4)).astype(np.float32),
            action=rng.integers(2, size=(1, 1)),
            reward=rng.normal(size=1).astype(np.float32),
            episode_start=rng.random(1) < 0.1,
            value=th.as_tensor(rng.normal(size=1), dtype=th.float32),
            log_prob=th.as_tensor(np.log(rng.uniform(0.3, 0.7, size=1)), dtype=th.float32),
        )
        ppo.rollout_buffer.add(**step)
        zero = np.zeros(1, dtype=np.int64)
        model.rollout_buffer.add(
            **step,
            option=zero,
            previous_option=zero,
            termination=np.zeros(1),
            eta=np.full(1, 0.5),
            termination_eta=np.full(1, 0.5),
        )
    for algo in (ppo, model):
        algo.rollout_buffer.compute_returns_and_advantage(last_values=th.zeros(1), dones=np.zeros(1))
        np.random.seed(1)  # the same minibatches
        algo.train()

    updated = ppo.policy.state_dict()
    assert not th.allclose(updated["action_net.weight"], state["action_net.weight"])  # it did learn
    for name, ppo_name in shared.items():
        assert th.allclose(model.policy.state_dict()[name], updated[ppo_name], atol=1e-6), name


def test_termination_init_sets_the_initial_termination_probability(tmp_path):
    model = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(termination_init=0.1), seed=0)
    observations = np.random.default_rng(0).normal(size=(32, 4)).astype(np.float32)
    beta = model.policy.termination_probabilities(observations)
    assert beta.shape == (32, 4) and np.allclose(beta, 0.1, atol=0.01)  # ortho_init: weights with gain 0.01
    default = OptionCritic("MlpPolicy", "CartPole-v1", seed=0).policy.termination_probabilities(observations)
    assert np.allclose(default, 0.5, atol=0.01)
    model.save(tmp_path / "model")
    loaded = OptionCritic.load(tmp_path / "model")
    assert loaded.policy.termination_init == 0.1
    np.testing.assert_array_equal(loaded.policy.termination_probabilities(observations), beta)


def test_termination_init_changes_nothing_but_its_own_bias_with_one_option():
    # One option re-chooses itself where it terminates and has no termination loss: the termination head's start
    # cannot reach the run (so a num_options=1 row stays valid when an entry changes termination_init)
    def trained(termination_init: float | None) -> OptionCritic:
        model = OptionCritic(
            "MlpPolicy", "CartPole-v1", num_options=1, n_steps=64, batch_size=32, n_epochs=2, seed=3,
            policy_kwargs=dict(termination_init=termination_init, net_arch=[16]),
        )  # fmt: skip
        return model.learn(512, callback=DeliberationCostCallback())

    default, low = trained(None), trained(0.1)
    assert [info["r"] for info in low.ep_info_buffer] == [info["r"] for info in default.ep_info_buffer]
    default_state, low_state = default.policy.state_dict(), low.policy.state_dict()
    assert not th.equal(low_state["termination_net.bias"], default_state["termination_net.bias"])
    for name, value in default_state.items():
        if name != "termination_net.bias":
            assert th.equal(low_state[name], value), name


def test_boltzmann_policy_over_options_draws_from_the_softmax_and_values_it(tmp_path):
    model = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(option_temperature=0.5), seed=0)
    policy = model.policy
    q = np.array([[0.0, 0.5, 1.0, 1.0]], dtype=np.float32)
    softmax = np.exp(q / 0.5) / np.exp(q / 0.5).sum()
    batch = 40_000
    np.random.seed(0)
    options, terminations, _ = policy.select_options(
        np.repeat(q, batch, 0), np.zeros((batch, 4)), np.zeros(batch, dtype=np.int64), np.ones(batch, bool), epsilon=0.0
    )
    assert not terminations.any()
    np.testing.assert_allclose(np.bincount(options, minlength=4) / batch, softmax[0], atol=0.01)
    # with epsilon, a uniform draw in place of the softmax's
    np.random.seed(0)
    options, _, _ = policy.select_options(
        np.repeat(q, batch, 0), np.zeros((batch, 4)), np.zeros(batch, dtype=np.int64), np.ones(batch, bool), epsilon=0.4
    )
    np.testing.assert_allclose(np.bincount(options, minlength=4) / batch, 0.6 * softmax[0] + 0.1, atol=0.01)
    deterministic, _, _ = policy.select_options(q, np.zeros((1, 4)), np.zeros(1, np.int64), np.ones(1, bool), 0.0, True)
    assert deterministic[0] == 2  # greedy (the first of the tied maxima)
    values = th.as_tensor(q)
    expected = 0.6 * float((softmax * q).sum()) + 0.4 * float(q.mean())
    assert policy.option_state_value(values, 0.4).item() == pytest.approx(expected, rel=1e-6)
    # epsilon-greedy (the default): the max in place of the softmax's mean
    greedy = OptionCritic("MlpPolicy", "CartPole-v1", seed=0).policy
    assert greedy.option_temperature is None
    assert greedy.option_state_value(values, 0.4).item() == pytest.approx(0.6 * 1.0 + 0.4 * float(q.mean()), rel=1e-6)
    model.learn(256)
    model.save(tmp_path / "model")
    assert OptionCritic.load(tmp_path / "model").policy.option_temperature == 0.5
    policy.save(tmp_path / "policy")
    assert type(policy).load(tmp_path / "policy").option_temperature == 0.5
    # no overflow where Q / T would: V is the best option's value
    cold = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(option_temperature=1e-30), seed=0).policy
    assert cold.option_state_value(th.tensor([[-1.0, -3.0]]), 0.0).item() == pytest.approx(-1.0)


def _constant_termination_model(beta: float, **policy_kwargs) -> OptionCritic:
    """CartPole, 4 options whose termination probability is ``beta`` in every state (termination weights zeroed)."""
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, policy_kwargs=policy_kwargs)
    with th.no_grad():
        model.policy.termination_net.weight.zero_()
        model.policy.termination_net.bias.fill_(float(np.log(beta / (1.0 - beta))))
    return model


def test_deterministic_terminations_median_ends_options_at_their_median_duration(tmp_path):
    model = _constant_termination_model(0.3, deterministic_terminations="median")
    obs = np.zeros((1, 4), dtype=np.float32)
    greedy = int(model.policy.option_values(obs).argmax())
    kept = np.array([(greedy + 1) % 4])  # not the greedy option: its termination shows as a switch to the greedy one
    # beta = 0.3: survival 0.7 after one step, 0.49 < 0.5 after two; the threshold rule never ends it (0.3 < 0.5)
    state = (kept, np.ones(1))
    survivals, options = [], []
    for _ in range(2):
        _, state = model.predict(obs, state=state, episode_start=np.array([False]), deterministic=True)
        options.append(int(state[0][0]))
        survivals.append(float(state[1][0]))
    assert options == [kept[0], greedy]
    np.testing.assert_allclose(survivals, [0.7, 1.0])  # the new option starts whole
    # an options array alone is an option just chosen; a new episode chooses and starts whole
    _, (chosen, survival) = model.predict(obs, state=kept, episode_start=np.array([False]), deterministic=True)
    assert chosen[0] == kept[0] and survival[0] == pytest.approx(0.7)
    _, (chosen, survival) = model.predict(obs, state=(kept, np.array([0.2])), episode_start=np.array([True]))
    assert chosen[0] == greedy and survival[0] == 1.0
    # the threshold rule (the default) never ends it, and its state stays the options array
    model.policy.deterministic_terminations = "threshold"
    state = kept
    for _ in range(5):
        _, state = model.predict(obs, state=state, episode_start=np.array([False]), deterministic=True)
    assert isinstance(state, np.ndarray) and state[0] == kept[0]
    with pytest.raises(ValueError, match="survival"):
        model.predict(obs, state=(kept, np.array([1.5])), deterministic=True)
    with pytest.raises(ValueError, match="pair"):
        model.predict(obs, state=(kept, np.ones(1), np.ones(1)), deterministic=True)
    with pytest.raises(ValueError, match="deterministic_terminations must be one of"):
        model.policy.deterministic_terminations = "mode"
    with pytest.raises(ValueError, match="deterministic_terminations must be one of"):
        OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(deterministic_terminations="always"))
    model.policy.deterministic_terminations = "median"
    model.save(tmp_path / "model")
    assert OptionCritic.load(tmp_path / "model").policy.deterministic_terminations == "median"


def test_deterministic_terminations_sample_draws_them_with_greedy_options_and_modes():
    model = _constant_termination_model(0.3, deterministic_terminations="sample")
    policy = model.policy
    batch = 40_000
    q = np.repeat(np.array([[0.0, 2.0, 1.0, 0.5]]), batch, 0)
    previous = np.zeros(batch, dtype=np.int64)
    np.random.seed(0)
    options, terminations, _ = policy.select_options(q, np.full((batch, 4), 0.3), previous, np.zeros(batch, bool), 0.5, True)
    assert terminations.mean() == pytest.approx(0.3, abs=0.01)
    np.testing.assert_array_equal(options, np.where(terminations, 1, 0))  # greedy where ended, whatever epsilon
    np.random.seed(0)
    again, _, _ = policy.select_options(q, np.full((batch, 4), 0.3), previous, np.zeros(batch, bool), 0.5, True)
    np.testing.assert_array_equal(again, options)  # seeded by numpy's generator
    # the actions stay the mode of the (greedy) option's policy
    obs = np.random.default_rng(0).normal(size=(3, 4)).astype(np.float32)
    with th.no_grad():
        modes = policy.forward_heads(th.as_tensor(obs)).action_params.argmax(dim=-1).numpy()  # (3, num_options)
    actions, state = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, modes[np.arange(3), policy.option_values(obs).argmax(axis=1)])
    assert isinstance(state, np.ndarray)


@pytest.mark.parametrize("normalize", [False, True])
def test_normalize_termination_advantage_divides_the_termination_loss_by_the_advantage_scale(normalize):
    from stable_baselines3.common.logger import Logger

    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=64, batch_size=64, n_epochs=1, seed=0,
                         normalize_termination_advantage=normalize)  # fmt: skip
    raw, logged = [], {}
    termination_loss = model._termination_loss

    def recorded(heads, rollout_data, epsilon):
        loss, margin = termination_loss(heads, rollout_data, epsilon)
        raw.append((loss.item(), rollout_data.advantages.std().item()))
        return loss, margin

    class Recording(Logger):
        def record(self, key, value, exclude=None):
            logged[key] = value
            super().record(key, value, exclude)

    model._termination_loss = recorded
    model.set_logger(Recording(folder=None, output_formats=[]))
    model.learn(64)
    ((loss, scale),) = raw  # one rollout, one mini-batch, one epoch
    expected = loss / (scale + 1e-8) if normalize else loss
    assert scale > 0 and logged["train/termination_loss"] == pytest.approx(expected, rel=1e-5)


@pytest.mark.parametrize("num_options", [1, 2, 3, 4, 5, 8, 16])
def test_random_options_draws_what_randint_draws_and_leaves_the_same_state(num_options):
    for seed in range(20):
        for size in (1, 3, 8):
            np.random.seed(seed)
            np.random.random(3)
            expected, after = np.random.randint(num_options, size=size), np.random.random(4)
            np.random.seed(seed)
            np.random.random(3)
            drawn = random_options(num_options, size)
            assert drawn.dtype == expected.dtype and drawn.shape == (size,)
            np.testing.assert_array_equal(drawn, expected)
            np.testing.assert_array_equal(np.random.random(4), after)


def test_rollout_buffer_class_must_match_the_observation_space():
    # a Dict observation needs the Dict buffer; a subclass of the option buffer is accepted
    with pytest.raises(TypeError, match="DictOptionRolloutBuffer .* for Dict observations"):
        OptionCritic("MultiInputPolicy", SimpleMultiObsEnv(), rollout_buffer_class=OptionRolloutBuffer)

    class CountingBuffer(OptionRolloutBuffer):
        pass

    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, rollout_buffer_class=CountingBuffer)
    assert isinstance(model.rollout_buffer, CountingBuffer)
    model.learn(16)


def test_epsilon_schedule_leaving_the_unit_interval_stops_at_the_rollout():
    # the end points are in [0, 1], the middle is not: caught at the rollout that reads it
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, epsilon=lambda p: 8 * p * (1 - p))
    with pytest.raises(ValueError, match=r"epsilon\(0\.5\) must be in \[0, 1\], got 2"):
        model.learn(32)
