"""The intra-option policies of all options as one distribution object: Categorical or diagonal Gaussian."""

import numpy as np
import torch as th


class IntraOptionDistribution:
    """
    The intra-option policy of each row's own option: Categorical (``Discrete``) or diagonal Gaussian (``Box``).

    Written with plain tensor operations rather than ``torch.distributions``, whose argument checks cost more than
    the small networks of classic control on every step (and ``log_softmax`` rather than ``logits - logsumexp``,
    a single kernel where ``logsumexp`` is several: ten times faster on a rollout step's few rows).

    :param params: Logits (Discrete) or means (Box), shape (batch, action_dim)
    :param log_std: Log standard deviations (Box only), shape (batch, action_dim)
    """

    def __init__(self, params: th.Tensor, log_std: th.Tensor | None = None):
        self.log_std = log_std
        if log_std is None:
            self.log_probs = th.log_softmax(params, dim=-1)
        self.params = params

    @property
    def discrete(self) -> bool:
        return self.log_std is None

    def sample(self) -> th.Tensor:
        if self.discrete:
            # Gumbel-max trick: one uniform draw per logit
            uniform = th.rand_like(self.params).clamp_(min=1e-20)
            return (self.log_probs - (-uniform.log()).log()).argmax(dim=-1)
        assert self.log_std is not None
        return self.params + self.log_std.exp() * th.randn_like(self.params)

    def sample_with_log_prob(self) -> tuple[th.Tensor, th.Tensor]:
        """
        :return: Actions drawn as :meth:`sample` draws them, and their log probability (for the Gaussian, from the
            standard normal draw itself, which :meth:`log_prob` would recompute from the actions)
        """
        if self.discrete:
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
        return (-0.5 * z.pow(2) - self.log_std - 0.5 * np.log(2 * np.pi)).sum(dim=-1)

    def entropy(self) -> th.Tensor:
        if self.discrete:
            return -(self.log_probs.exp() * self.log_probs).sum(dim=-1)
        assert self.log_std is not None
        return (0.5 + 0.5 * np.log(2 * np.pi) + self.log_std).sum(dim=-1).expand(self.params.shape[0])
