"""SB3 habits that carry over from PPO: the keywords, load checks, errors and warnings SB3 users know."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_options import OptionCritic


class LinearExtractor(BaseFeaturesExtractor):
    """A features extractor with parameters, to see which heads train it."""

    def __init__(self, observation_space: spaces.Box, features_dim: int = 8):
        super().__init__(observation_space, features_dim)
        self.linear = th.nn.Linear(int(np.prod(observation_space.shape)), features_dim)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return th.tanh(self.linear(observations))


def test_separate_features_extractors_as_actor_critic_policy():
    kwargs = dict(features_extractor_class=LinearExtractor, share_features_extractor=False, net_arch=dict(pi=[8], vf=[8]))
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs=kwargs, seed=0)
    policy = model.policy
    assert policy.vf_features_extractor is not policy.features_extractor
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(5, 4)), dtype=th.float32)
    policy.forward_heads(obs).option_values.sum().backward()
    # The option values train their own extractor only; the terminations and policies share the other one
    assert policy.features_extractor.linear.weight.grad is None
    assert policy.vf_features_extractor.linear.weight.grad.abs().sum() > 0
    policy.zero_grad()
    policy.forward_heads(obs).action_params.sum().backward()
    assert policy.features_extractor.linear.weight.grad.abs().sum() > 0
    assert policy.vf_features_extractor.linear.weight.grad is None
    # Shared (the default): one extractor, no second one registered
    shared = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(features_extractor_class=LinearExtractor))
    assert shared.policy.share_features_extractor and not hasattr(shared.policy, "vf_features_extractor")
    with pytest.raises(ValueError, match="share_features_extractor=False and shared_net_arch"):
        OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(share_features_extractor=False, shared_net_arch=[8]))


def test_load_with_the_policy_kwargs_it_was_built_with(tmp_path):
    kwargs = dict(net_arch=dict(pi=[16], vf=[16]), share_features_extractor=True)
    model = OptionCritic("MlpPolicy", "CartPole-v1", num_options=3, n_steps=16, batch_size=16, policy_kwargs=kwargs)
    assert model.policy_kwargs == kwargs  # num_options is the algorithm's, not injected into the policy's kwargs
    model.save(tmp_path / "model")
    loaded = OptionCritic.load(tmp_path / "model", policy_kwargs=kwargs)
    assert loaded.policy.num_options == 3
    with pytest.raises(ValueError, match="do not equal the stored policy kwargs"):
        OptionCritic.load(tmp_path / "model", policy_kwargs=dict(net_arch=dict(pi=[32], vf=[32])))


def test_predict_rejects_a_gymnasium_reset_tuple():
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16)
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match="mixing Gym API with SB3 VecEnv API"):
        model.predict(env.reset(seed=0))
    action, options = model.predict(env.reset(seed=0)[0])
    assert env.action_space.contains(int(action)) and options.shape == (1,)


def test_pre_1_8_net_arch_is_converted_with_a_warning():
    with pytest.warns(UserWarning, match="net_arch=dict"):
        old = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(net_arch=[dict(pi=[16], vf=[8])]))
    assert old.policy.net_arch == dict(pi=[16], vf=[8])
    assert old.policy.mlp_extractor.latent_dim_pi == 16 and old.policy.mlp_extractor.latent_dim_vf == 8


def test_minibatch_larger_than_the_rollout_warns_and_trains():
    env = make_vec_env("CartPole-v1", n_envs=2, seed=0)
    with pytest.warns(UserWarning, match="truncated mini-batch of size 10"):
        model = OptionCritic("MlpPolicy", env, n_steps=5, seed=0)  # batch_size 64 > 2 * 5, as PPO(n_steps=5)
    model.learn(20)
    assert model._n_updates == 2 * model.n_epochs  # one (whole-rollout) mini-batch per epoch, two rollouts


def test_intra_option_distribution_matches_torch_distributions():
    from torch.distributions import Categorical, Normal

    from sb3_options.option_critic.policies import IntraOptionDistribution

    generator = th.Generator().manual_seed(0)
    logits = th.randn(6, 5, generator=generator)
    ours, reference = IntraOptionDistribution(logits), Categorical(logits=logits)
    actions = th.randint(0, 5, (6,), generator=generator)
    assert th.allclose(ours.log_prob(actions), reference.log_prob(actions), atol=1e-6)
    assert th.allclose(ours.entropy(), reference.entropy(), atol=1e-6)
    assert th.equal(ours.mode(), logits.argmax(dim=-1))
    th.manual_seed(0)
    draws = IntraOptionDistribution(logits[:1].expand(20_000, 5)).sample()
    frequencies = th.bincount(draws, minlength=5).float() / draws.numel()
    assert th.allclose(frequencies, reference.probs[0], atol=0.015)  # ~4 standard errors at 20k draws

    means, log_std = th.randn(6, 3, generator=generator), th.randn(6, 3, generator=generator) * 0.5
    ours, reference = IntraOptionDistribution(means, log_std), Normal(means, log_std.exp())
    actions = th.randn(6, 3, generator=generator)
    assert th.allclose(ours.log_prob(actions), reference.log_prob(actions).sum(dim=-1), atol=1e-5)
    assert th.allclose(ours.entropy(), reference.entropy().sum(dim=-1), atol=1e-5)
    assert th.equal(ours.mode(), means)
    th.manual_seed(0)
    samples = IntraOptionDistribution(means[:1].expand(20_000, 3), log_std[:1].expand(20_000, 3)).sample()
    assert th.allclose(samples.mean(dim=0), means[0], atol=4 * log_std[0].exp().max().item() / 141)
    assert th.allclose(samples.std(dim=0), log_std[0].exp(), rtol=0.03)


def test_multicategorical_and_bernoulli_match_torch_distributions():
    from torch.distributions import Bernoulli, Categorical

    from sb3_options.common.distributions import BernoulliIntraOption, MultiCategoricalIntraOption

    generator = th.Generator().manual_seed(0)
    nvec = (3, 2, 4)
    logits = th.randn(6, sum(nvec), generator=generator)
    references = [Categorical(logits=part) for part in th.split(logits, list(nvec), dim=-1)]
    actions = th.stack([th.randint(0, n, (6,), generator=generator) for n in nvec], dim=1)
    ours = MultiCategoricalIntraOption(logits, nvec)
    expected = sum(reference.log_prob(actions[:, i]) for i, reference in enumerate(references))
    assert th.allclose(ours.log_prob(actions.float()), expected, atol=1e-6)  # the buffer stores actions as floats
    assert th.allclose(ours.entropy(), sum(reference.entropy() for reference in references), atol=1e-6)
    assert th.equal(ours.mode(), th.stack([reference.probs.argmax(dim=-1) for reference in references], dim=1))
    th.manual_seed(0)
    draws = MultiCategoricalIntraOption(logits[:1].expand(20_000, -1), nvec).sample()
    assert draws.shape == (20_000, 3)
    for i, (n, reference) in enumerate(zip(nvec, references, strict=True)):
        frequencies = th.bincount(draws[:, i], minlength=n).float() / draws.shape[0]
        assert th.allclose(frequencies, reference.probs[0], atol=0.015)

    logits = th.randn(6, 5, generator=generator) * 2
    ours, reference = BernoulliIntraOption(logits), Bernoulli(logits=logits)
    actions = (th.rand(6, 5, generator=generator) < 0.5).float()
    assert th.allclose(ours.log_prob(actions), reference.log_prob(actions).sum(dim=-1), atol=1e-5)
    assert th.allclose(ours.entropy(), reference.entropy().sum(dim=-1), atol=1e-5)
    assert th.equal(ours.mode(), (logits > 0).float())
    th.manual_seed(0)
    draws = BernoulliIntraOption(logits[:1].expand(20_000, -1)).sample()
    assert th.allclose(draws.mean(dim=0), reference.probs[0], atol=0.015)
    th.manual_seed(3)
    actions, log_prob = ours.sample_with_log_prob()
    assert th.allclose(log_prob, ours.log_prob(actions))


@pytest.mark.parametrize("discrete", [True, False])
def test_sample_with_log_prob_draws_as_sample_and_scores_as_log_prob(discrete: bool):
    from sb3_options.option_critic.policies import IntraOptionDistribution

    generator = th.Generator().manual_seed(1)
    params = th.randn(7, 3, generator=generator)
    log_std = None if discrete else th.randn(7, 3, generator=generator) * 0.5
    distribution = IntraOptionDistribution(params, log_std)
    th.manual_seed(3)
    expected = distribution.sample()
    th.manual_seed(3)
    actions, log_prob = distribution.sample_with_log_prob()
    assert th.allclose(actions.float(), expected.float())
    assert th.allclose(log_prob, distribution.log_prob(actions), atol=1e-5)


def test_optimizer_runs_fused_by_default_and_foreach_gives_the_loops_numbers():
    def trained(policy_kwargs: dict) -> OptionCritic:
        model = OptionCritic(
            "MlpPolicy", "CartPole-v1", n_steps=32, batch_size=16, n_epochs=2, seed=0, policy_kwargs=policy_kwargs
        )
        return model.learn(64)

    default = trained({})
    assert default.policy.optimizer.defaults["fused"] is True
    assert "fused" not in default.policy.optimizer_kwargs  # saved as given
    foreach = trained(dict(optimizer_kwargs=dict(eps=1e-5, foreach=True)))
    loop = trained(dict(optimizer_kwargs=dict(eps=1e-5, foreach=False)))
    assert foreach.policy.optimizer.defaults["foreach"] is True and not foreach.policy.optimizer.defaults["fused"]
    assert loop.policy.optimizer.defaults["foreach"] is False
    for name, tensor in foreach.policy.state_dict().items():
        assert th.equal(tensor, loop.policy.state_dict()[name]), name
        # the fused kernel: the same update, rounded differently
        assert th.allclose(tensor, default.policy.state_dict()[name], atol=1e-4), name


def test_fast_optimizer_default_leaves_a_chosen_implementation_alone(tmp_path):
    from sb3_options.option_critic.policies import with_fast_optimizer_default

    assert with_fast_optimizer_default(th.optim.Adam, {"eps": 1e-5}) == {"eps": 1e-5, "fused": True}
    assert with_fast_optimizer_default(th.optim.RMSprop, {}) == {"foreach": True}  # no fused kernel
    assert with_fast_optimizer_default(th.optim.Adam, {}, device="meta") == {"foreach": True}  # none on this device
    assert with_fast_optimizer_default(th.optim.Adam, {"foreach": None}) == {"foreach": None}
    assert with_fast_optimizer_default(th.optim.Adam, {"fused": True}) == {"fused": True}
    assert with_fast_optimizer_default(th.optim.Adam, {"fused": False}) == {"fused": False, "foreach": True}
    assert with_fast_optimizer_default(th.optim.Adam, {"differentiable": True}) == {"differentiable": True}
    assert with_fast_optimizer_default(th.optim.LBFGS, {}) == {}  # neither argument
    model = OptionCritic(
        "MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs=dict(optimizer_class=th.optim.RMSprop)
    )
    assert model.policy.optimizer.defaults["foreach"] is True
    model.learn(16)

    # A model saved with another implementation (foreach, or before either default: None) loads with the one it is
    # built with, and trains on
    for saved in ("foreach", None):
        model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, seed=0)
        for group in model.policy.optimizer.param_groups:
            group["foreach"], group["fused"] = (True, None) if saved else (None, None)
        model.learn(16)
        model.save(tmp_path / "model.zip")
        loaded = OptionCritic.load(tmp_path / "model.zip", env=model.get_env())
        assert all(group["fused"] is True and group["foreach"] is None for group in loaded.policy.optimizer.param_groups)
        loaded.learn(16, reset_num_timesteps=False)


def test_clip_grad_norm_gives_torchs_numbers_without_its_grouping():
    from sb3_options.common.utils import clip_grad_norm, forms_one_group

    def gradients(scale: float) -> list[th.nn.Parameter]:
        generator = th.Generator().manual_seed(0)
        parameters = [th.nn.Parameter(th.zeros(shape)) for shape in [(64, 3), (64,), (4, 64), (4,), (2,)]]
        for parameter in parameters[:-1]:  # the last one has no gradient
            parameter.grad = th.randn(parameter.shape, generator=generator) * scale
        return parameters

    for scale in (0.01, 10.0):  # below and above the max norm
        expected, ours = gradients(scale), gradients(scale)
        assert forms_one_group(ours)
        total = th.nn.utils.clip_grad_norm_(expected, 0.5)
        assert th.equal(clip_grad_norm(ours, 0.5, one_group=True), total)
        for a, b in zip(expected[:-1], ours[:-1], strict=True):
            assert th.equal(a.grad, b.grad)
        assert ours[-1].grad is None
    # parameters of two dtypes: torch's function, its grouping
    mixed, expected = gradients(1.0), gradients(1.0)
    for parameters in (mixed, expected):
        parameters[0] = th.nn.Parameter(th.zeros(3, dtype=th.float64))
        parameters[0].grad = th.full((3,), 2.0, dtype=th.float64)
    assert not forms_one_group(mixed)
    assert th.equal(clip_grad_norm(mixed, 0.5, one_group=False), th.nn.utils.clip_grad_norm_(expected, 0.5))
    assert all(th.equal(a.grad, b.grad) for a, b in zip(mixed[:-1], expected[:-1], strict=True))
    assert float(clip_grad_norm([th.nn.Parameter(th.zeros(2))], 0.5, one_group=True)) == 0.0  # no gradient at all
