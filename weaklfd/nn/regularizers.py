"""Latent regularisers: how c is sampled from the encoder's output, its prior, and what keeps it near the prior.

One class per model family, named in the recipe (``model.network.regularizer``):

- ``GaussianKL`` (VAE): c ~ N(mu, sigma^2), KL to N(0, I).
- ``AdversarialUniform`` (AAE): c = tanh(mu + sigma * eps) in (-1, 1)^Z; a discriminator tells it from
  U(-1, 1)^Z samples (Makhzani et al. 2015) and the encoder is trained to fool it. The discriminator is
  training-only: :class:`~weaklfd.losses.LatentRegularization` owns it.
- ``GumbelSoftmaxGroups`` (GS): the axes tied to concept groups carry one relaxed categorical
  (Gumbel-Softmax, Jang et al. 2017) per group, KL to a uniform categorical; the other axes are
  Gaussian as in the VAE.

``penalty`` (the KL families) is reduced as sum over latent dimensions, mean over the batch; each axis'
share is scaled by ``axis_weights`` (ones unless the loss sets them: a stronger information bottleneck
on the axes tied to no concept).
"""

from __future__ import annotations

import math

import torch
from torch import nn

from weaklfd.errors import ConfigError


class LatentRegularizer(nn.Module):
    """Interface of a latent family; ``build`` is called once with the data-derived sizes."""

    adversarial: bool = False
    init_args: dict = {}  # constructor arguments

    @staticmethod
    def from_spec(spec: dict) -> "LatentRegularizer":
        """The regulariser of a checked ``{"class_path", "init_args"}`` (:func:`weaklfd.model.config.regularizer_spec`):
        looked up by name among this module's classes, nothing imported."""
        cls = {c.__name__: c for c in (GaussianKL, AdversarialUniform, GumbelSoftmaxGroups)}[spec["class_path"].rpartition(".")[2]]
        try:
            return cls(**spec.get("init_args", {}))
        except TypeError as err:
            raise ConfigError(f"{spec['class_path']}: {err}") from None

    def build(self, latent_dim: int, group_sizes: list[int], group_axes: list[int]) -> None:
        self.latent_dim = latent_dim
        self.group_sizes = list(group_sizes)
        self.group_axes = list(group_axes)
        # not persistent: derived from the module's hyper-parameters, so older checkpoints still load
        self.register_buffer("axis_weights", torch.ones(latent_dim), persistent=False)

    def set_axis_weights(self, weights: torch.Tensor) -> None:
        """(Z,) relative weight of each axis' KL (no effect on the adversarial family)."""
        self.axis_weights.copy_(torch.as_tensor(weights, dtype=self.axis_weights.dtype))

    def sample(
        self, mean: torch.Tensor, logvar: torch.Tensor, step: int, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict]:
        """Posterior sample c (B, Z) and extra values (GS: ``tau`` and ``group_logits``).

        ``generator`` draws every random number, so a sample is a pure function of it.
        """
        raise NotImplementedError

    def penalty(self, mean: torch.Tensor, logvar: torch.Tensor, extra: dict) -> torch.Tensor:
        """The KL to the prior (scalar): summed over axes (weighted by ``axis_weights``), averaged over the batch."""
        raise NotImplementedError

    def posterior(self, mean: torch.Tensor, logvar: torch.Tensor, n: int, step: int, generator=None) -> torch.Tensor:
        """(B, Z) posterior parameters -> (B, n, Z) samples of q(c | x, i), without gradients."""
        raise NotImplementedError

    def code(self, mean: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
        """(B, Z) posterior parameters -> (B, Z) the demonstration's code: the posterior's centre, in the samples'
        space, without their noise (the ``mixture`` sampler draws around it, :mod:`weaklfd.label_mixtures`)."""
        raise NotImplementedError

    def prior(self, n: int, generator: torch.Generator | None = None) -> torch.Tensor:
        """(n, Z) samples of the prior p(c)."""
        raise NotImplementedError


def gaussian_kl(mean: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mean, exp(logvar)) || N(0, 1)) per element."""
    return 0.5 * (mean.pow(2) + logvar.exp() - logvar - 1.0)


def _noise(shape, like: torch.Tensor, generator) -> torch.Tensor:
    return torch.randn(shape, generator=generator, dtype=like.dtype).to(like.device)


class GaussianKL(LatentRegularizer):
    """VAE: reparameterised Gaussian posterior, KL to the standard normal prior."""

    def sample(self, mean, logvar, step, generator=None):
        return mean + (0.5 * logvar).exp() * _noise(mean.shape, mean, generator), {}

    def penalty(self, mean, logvar, extra):
        return (gaussian_kl(mean, logvar) * self.axis_weights).sum(-1).mean()

    def posterior(self, mean, logvar, n, step, generator=None):
        eps = _noise((mean.shape[0], n, mean.shape[1]), mean, generator)
        return mean[:, None] + (0.5 * logvar).exp()[:, None] * eps

    def code(self, mean, logvar):
        return mean

    def prior(self, n, generator=None):
        return torch.randn(n, self.latent_dim, generator=generator)


class AdversarialUniform(LatentRegularizer):
    """AAE with a uniform prior U(low, high)^Z; its discriminator on c is the loss's
    (:class:`~weaklfd.losses.LatentRegularization`), so an export carries none.

    Args:
        low: lower end of the prior's support.
        high: upper end of the prior's support.
    """

    adversarial = True

    def __init__(self, low: float = -1.0, high: float = 1.0):
        super().__init__()
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ConfigError(f"AdversarialUniform needs finite low < high, got {low}, {high}")
        self.low, self.high = float(low), float(high)
        self.init_args = {"low": self.low, "high": self.high}

    def _squash(self, z: torch.Tensor) -> torch.Tensor:
        # bound the encoder's output to the prior's support
        return self.low + (self.high - self.low) * (torch.tanh(z) + 1.0) / 2.0

    def sample(self, mean, logvar, step, generator=None):
        return self._squash(mean + (0.5 * logvar).exp() * _noise(mean.shape, mean, generator)), {}

    def posterior(self, mean, logvar, n, step, generator=None):
        eps = _noise((mean.shape[0], n, mean.shape[1]), mean, generator)
        return self._squash(mean[:, None] + (0.5 * logvar).exp()[:, None] * eps)

    def code(self, mean, logvar):
        return self._squash(mean)  # the squashed Gaussian's median

    def prior(self, n, generator=None):
        return self.low + (self.high - self.low) * torch.rand(n, self.latent_dim, generator=generator)


class GumbelSoftmaxGroups(LatentRegularizer):
    """GS: one Gumbel-Softmax categorical per concept group on its axis, Gaussians elsewhere.

    The encoder's mean and log-variance (B, 2Z) feed a linear layer giving every group's logits. The
    relaxed one-hot y_j is embedded on axis c_j as sum_k y_jk v_k, with v evenly spaced in [-1, 1]
    (for two labels: -1 and +1), so every model family has the same |c| and label heads.

    Args:
        tau_start: Gumbel-Softmax temperature at step 0.
        tau_min: temperature floor.
        anneal_rate: tau(step) = max(tau_min, tau_start * exp(-anneal_rate * step)); a pure function
            of the global step, so it survives checkpoints and resumes.
        hard: straight-through one-hot samples in the forward pass.
        label_logits: the weak labels also supervise the categoricals' logits q(y_j | x, i) (their
            cross-entropy is added to the heads'); False: only the heads on c_j, as the paper's loss.
    """

    def __init__(
        self, tau_start: float = 1.0, tau_min: float = 0.5, anneal_rate: float = 3e-4, hard: bool = False, label_logits: bool = True
    ):
        super().__init__()
        self.tau_start, self.tau_min, self.anneal_rate, self.hard = tau_start, tau_min, anneal_rate, hard
        self.label_logits = label_logits
        self.init_args = {"tau_start": tau_start, "tau_min": tau_min, "anneal_rate": anneal_rate, "hard": hard, "label_logits": label_logits}

    def build(self, latent_dim, group_sizes, group_axes):
        super().build(latent_dim, group_sizes, group_axes)
        self.to_logits = nn.Linear(2 * latent_dim, sum(group_sizes))
        for j, k in enumerate(group_sizes):
            self.register_buffer(f"codes_{j}", torch.linspace(-1.0, 1.0, k), persistent=False)
        mask = torch.ones(latent_dim, dtype=torch.bool)
        mask[list(group_axes)] = False
        self.register_buffer("continuous", mask, persistent=False)

    def temperature(self, step: int) -> float:
        return max(self.tau_min, self.tau_start * math.exp(-self.anneal_rate * step))

    def _logits(self, mean, logvar) -> list[torch.Tensor]:
        return list(self.to_logits(torch.cat([mean, logvar], -1)).split(self.group_sizes, dim=-1))

    def _embed(self, c: torch.Tensor, onehots: list[torch.Tensor]) -> torch.Tensor:
        c = c.clone()
        for j, (axis, y) in enumerate(zip(self.group_axes, onehots)):
            c[..., axis] = (y * getattr(self, f"codes_{j}")).sum(-1)
        return c

    def _relaxed(self, logits: torch.Tensor, tau: float, shape, generator) -> torch.Tensor:
        """Gumbel-Softmax sample of ``shape`` (..., K) (straight-through one-hot when ``hard``)."""
        u = torch.rand(shape, generator=generator, dtype=logits.dtype).to(logits.device)
        gumbel = -torch.log((-torch.log(u.clamp(1e-10, 1.0))).clamp(min=1e-10))  # -log(-log u), finite
        soft = ((logits + gumbel) / tau).softmax(-1)
        if not self.hard:
            return soft
        hard = nn.functional.one_hot(soft.argmax(-1), soft.shape[-1]).to(soft)
        return hard + soft - soft.detach()

    def _continuous_logvar(self, logvar: torch.Tensor) -> torch.Tensor:
        """``logvar`` with the categorical axes' entries set to 0. Those entries only feed the logits
        (no KL bounds them): a GS-weak fit drove them past 30 and, by epoch 54, past exp's float32
        range, and inf x 0 made the masked KL NaN. Finite values are unchanged (those axes' KL and
        noise were multiplied by 0 or overwritten anyway)."""
        return torch.where(self.continuous, logvar, torch.zeros_like(logvar))

    def sample(self, mean, logvar, step, generator=None):
        tau = self.temperature(step)
        logits = self._logits(mean, logvar)
        onehots = [self._relaxed(lg, tau, lg.shape, generator) for lg in logits]
        logvar = self._continuous_logvar(logvar)
        c = self._embed(mean + (0.5 * logvar).exp() * _noise(mean.shape, mean, generator), onehots)
        # the categoricals are the groups' label variables: the weak-label loss reads them too (label_logits)
        return c, {"tau": tau, "group_logits": logits}

    def penalty(self, mean, logvar, extra):
        logvar = self._continuous_logvar(logvar)
        kl_gauss = (gaussian_kl(mean, logvar) * self.continuous * self.axis_weights).sum(-1)  # (B,)
        kl_cat = sum((lg.softmax(-1) * (lg.log_softmax(-1) + math.log(lg.shape[-1]))).sum(-1) for lg in extra["group_logits"])
        return (kl_gauss + kl_cat).mean()

    def posterior(self, mean, logvar, n, step, generator=None):
        eps = _noise((mean.shape[0], n, mean.shape[1]), mean, generator)
        c = mean[:, None] + (0.5 * self._continuous_logvar(logvar)).exp()[:, None] * eps  # (B, n, Z)
        tau = self.temperature(step)
        onehots = [self._relaxed(lg[:, None], tau, (lg.shape[0], n, lg.shape[1]), generator) for lg in self._logits(mean, logvar)]
        return self._embed(c, onehots)

    def code(self, mean, logvar):
        return self._embed(mean, [lg.softmax(-1) for lg in self._logits(mean, logvar)])  # each group's expected label code

    def prior(self, n, generator=None):
        c = torch.randn(n, self.latent_dim, generator=generator)
        onehots = [
            nn.functional.one_hot(torch.randint(k, (n,), generator=generator), k).float() for k in self.group_sizes
        ]
        return self._embed(c, onehots)
