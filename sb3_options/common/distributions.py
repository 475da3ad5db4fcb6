"""The intra-option policy of each row's option as one distribution object: Categorical or diagonal Gaussian, and
MultiCategorical or Bernoulli for ``MultiDiscrete`` and ``MultiBinary`` actions."""

import numpy as np
import torch as th

#: ``log sqrt(2 pi)`` as a Python float: a numpy scalar in a tensor operation costs a conversion on every call
_LOG_SQRT_2PI = float(0.5 * np.log(2 * np.pi))


class IntraOptionDistribution:
    """
    The intra-option policy of each row's own option: Categorical (``Discrete``) or diagonal Gaussian (``Box``).

    Written with plain tensor operations rather than ``torch.distributions``, whose argument checks cost more than
    the small networks of classic control on every step (and ``log_softmax`` rather than ``logits - logsumexp``,
    a single kernel where ``logsumexp`` is several: ten times faster on a rollout step's few rows).

    :param params: Logits (Discrete) or means (Box), shape (batch, action_dim)
    :param log_std: Log standard deviations (Box only), shape (batch, action_dim)
    :param noise: With gSDE (Box only): each row's exploration noise, ``latent_sde @ exploration matrix``, shape
        (batch, action_dim), which :meth:`sample` adds to the means in place of a fresh draw
    """

    def __init__(self, params: th.Tensor, log_std: th.Tensor | None = None, noise: th.Tensor | None = None):
        self.log_std = log_std
        if log_std is None:
            self.log_probs = th.log_softmax(params, dim=-1)
        self.params = params
        self.noise = noise

    @property
    def discrete(self) -> bool:
        return self.log_std is None

    def sample(self) -> th.Tensor:
        if self.discrete:
            # Gumbel-max trick: one uniform draw per logit
            uniform = th.rand_like(self.params).clamp_(min=1e-20)
            return (self.log_probs - (-uniform.log()).log()).argmax(dim=-1)
        assert self.log_std is not None
        if self.noise is not None:
            return self.params + self.noise
        return self.params + self.log_std.exp() * th.randn_like(self.params)

    def sample_with_log_prob(self) -> tuple[th.Tensor, th.Tensor]:
        """
        :return: Actions drawn as :meth:`sample` draws them, and their log probability (for the Gaussian, from the
            standard normal draw itself, which :meth:`log_prob` would recompute from the actions)
        """
        if self.discrete or self.noise is not None:
            actions = self.sample()
            return actions, self.log_prob(actions)
        assert self.log_std is not None
        noise = th.randn_like(self.params)
        return self.params + self.log_std.exp() * noise, self._standardised_log_prob(noise)

    def mode(self) -> th.Tensor:
        return self.params.argmax(dim=-1) if self.discrete else self.params

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        if self.discrete:
            return self.log_probs.gather(1, actions.long().view(-1, 1)).squeeze(1)
        assert self.log_std is not None
        actions = actions.view_as(self.params)
        return self._standardised_log_prob((actions - self.params) * th.exp(-self.log_std))

    def _standardised_log_prob(self, z: th.Tensor) -> th.Tensor:
        """:return: the Gaussian log density of the actions whose standardised values are ``z``, summed over dims"""
        assert self.log_std is not None
        return _gaussian_log_density(z, self.log_std)

    def entropy(self) -> th.Tensor:
        if self.discrete:
            return -(self.log_probs.exp() * self.log_probs).sum(dim=-1)
        assert self.log_std is not None
        return gaussian_entropy(self.log_std, self.params.shape[0])


class MultiCategoricalIntraOption:
    """
    The intra-option policy of each row's own option over ``MultiDiscrete`` actions: one Categorical per action
    dimension, independent given the state (SB3's ``MultiCategoricalDistribution``).

    :param params: Logits of every dimension one after the other, shape (batch, sum(nvec))
    :param nvec: Number of choices of each action dimension
    """

    def __init__(self, params: th.Tensor, nvec: tuple[int, ...]):
        self.params = params
        self.log_probs = [th.log_softmax(logits, dim=-1) for logits in th.split(params, list(nvec), dim=-1)]

    def sample(self) -> th.Tensor:
        # Gumbel-max in each dimension
        return th.stack(
            [(log_p - (-th.rand_like(log_p).clamp_(min=1e-20).log()).log()).argmax(dim=-1) for log_p in self.log_probs], dim=1
        )

    def sample_with_log_prob(self) -> tuple[th.Tensor, th.Tensor]:
        actions = self.sample()
        return actions, self.log_prob(actions)

    def mode(self) -> th.Tensor:
        return th.stack([log_p.argmax(dim=-1) for log_p in self.log_probs], dim=1)

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        actions = actions.long().view(-1, len(self.log_probs))
        return sum(log_p.gather(1, actions[:, i : i + 1]).squeeze(1) for i, log_p in enumerate(self.log_probs))  # type: ignore[return-value]

    def entropy(self) -> th.Tensor:
        return sum(-(log_p.exp() * log_p).sum(dim=-1) for log_p in self.log_probs)  # type: ignore[return-value]


class BernoulliIntraOption:
    """
    The intra-option policy of each row's own option over ``MultiBinary`` actions: one Bernoulli per action
    dimension (SB3's ``BernoulliDistribution``), actions as floats 0.0 / 1.0 as SB3 gives them.

    :param params: Logits, shape (batch, n)
    """

    def __init__(self, params: th.Tensor):
        self.params = params

    def sample(self) -> th.Tensor:
        return (th.rand_like(self.params) < th.sigmoid(self.params)).to(self.params.dtype)

    def sample_with_log_prob(self) -> tuple[th.Tensor, th.Tensor]:
        actions = self.sample()
        return actions, self.log_prob(actions)

    def mode(self) -> th.Tensor:
        return (self.params > 0).to(self.params.dtype)

    def log_prob(self, actions: th.Tensor) -> th.Tensor:
        # log sigmoid(l) where a = 1, log sigmoid(-l) where a = 0, stable for large |l|
        actions = actions.view_as(self.params).to(self.params.dtype)
        return -th.nn.functional.binary_cross_entropy_with_logits(self.params, actions, reduction="none").sum(dim=-1)

    def entropy(self) -> th.Tensor:
        probs = th.sigmoid(self.params)
        return th.nn.functional.binary_cross_entropy_with_logits(self.params, probs, reduction="none").sum(dim=-1)


#: What ``OptionCriticPolicy.action_distribution`` returns, by action space
AnyIntraOptionDistribution = IntraOptionDistribution | MultiCategoricalIntraOption | BernoulliIntraOption


def every_option_log_prob(
    params: th.Tensor,
    actions: th.Tensor,
    log_std: th.Tensor | None = None,
    latent_sde: th.Tensor | None = None,
    every_sde_log_std: th.Tensor | None = None,
) -> th.Tensor:
    """
    ``log pi_w(a_t | s_t)`` of every option ``w`` at once, for Categorical (``log_std`` None) and diagonal Gaussian
    intra-option policies: the values and gradients of :class:`IntraOptionDistribution` built for each option in turn,
    in one pass over the options instead of one distribution each.

    :param params: Logits or means of every option, shape (batch, num_options, dim)
    :param actions: Actions taken, shape (batch,) (Discrete) or (batch, dim) (Box)
    :param log_std: Log standard deviations of every option, shape (num_options, dim) (Box only); with gSDE the
        log standard deviations of every option's exploration matrix, shape (num_options, latent_dim, dim)
    :param latent_sde: With gSDE: the detached policy latent, shape (batch, latent_dim)
    :param every_sde_log_std: With gSDE: :func:`sde_log_std` of ``latent_sde`` and ``log_std`` if computed already
    :return: Shape (batch, num_options)
    """
    rows, num_options = params.shape[:2]
    if log_std is None:
        index = actions.long().view(rows, 1, 1).expand(rows, num_options, 1)
        return th.log_softmax(params, dim=-1).gather(2, index).squeeze(2)
    if latent_sde is not None:
        every_log_std = sde_log_std(latent_sde, log_std) if every_sde_log_std is None else every_sde_log_std
        return _gaussian_log_density((actions.view(rows, 1, -1) - params) * th.exp(-every_log_std), every_log_std)
    # each row's log std picked by index_select, as for one option's distribution, so that its gradient sums the rows
    # in the same order (a broadcast's reduction would sum them in another, and move the last bits)
    options = th.arange(num_options, device=params.device).repeat(rows)
    log_std = log_std.index_select(0, options).view(rows, num_options, -1)
    return _gaussian_log_density((actions.view(rows, 1, -1) - params) * th.exp(-log_std), log_std)


def sde_variances(log_std: th.Tensor) -> th.Tensor:
    """
    :param log_std: Log standard deviations of every option's exploration matrix, shape (num_options, latent_dim, dim)
    :return: Their variances ``exp(log_std)^2`` laid out for :func:`sde_log_std`'s one matrix product, shape
        (latent_dim, num_options * dim)
    """
    num_options, latent_dim, dim = log_std.shape
    return th.exp(2.0 * log_std).transpose(0, 1).reshape(latent_dim, num_options * dim)


def sde_log_std(latent_sde: th.Tensor, log_std: th.Tensor, variances: th.Tensor | None = None) -> th.Tensor:
    """
    The log standard deviation of gSDE's actions (Raffin et al. 2022; SB3's ``StateDependentNoiseDistribution`` with
    ``full_std=True``) under every option: the noise ``latent @ E_w``, ``E_w,ij ~ N(0, exp(log_std_w,ij)^2)``, has the
    variance ``sum_i latent_i^2 exp(log_std_w,ij)^2`` in each action dimension ``j`` (plus SB3's 1e-6).

    :param latent_sde: Latents, shape (batch, latent_dim)
    :param log_std: Log standard deviations of every option's exploration matrix, shape (num_options, latent_dim, dim)
    :param variances: :func:`sde_variances` of ``log_std`` if computed already
    :return: Shape (batch, num_options, dim)
    """
    num_options, _, dim = log_std.shape
    # one matrix product for every option at once (a batched product would copy the matrices for every row)
    variance = latent_sde.pow(2) @ (sde_variances(log_std) if variances is None else variances)
    return 0.5 * th.log(variance + 1e-6).view(-1, num_options, dim)


def gaussian_entropy(log_std: th.Tensor, rows: int) -> th.Tensor:
    """
    :param log_std: Log standard deviations, shape (batch, dim) or (dim,) (the same for every row)
    :param rows: Number of rows
    :return: The diagonal Gaussian's entropy of each row, shape (rows,)
    """
    return (0.5 + _LOG_SQRT_2PI + log_std).sum(dim=-1).expand(rows)


def _gaussian_log_density(z: th.Tensor, log_std: th.Tensor) -> th.Tensor:
    """:return: the diagonal Gaussian log density of standardised values ``z``, summed over the last dimension"""
    return (-0.5 * z.pow(2) - log_std - _LOG_SQRT_2PI).sum(dim=-1)
