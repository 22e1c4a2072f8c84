"""Label Gaussians: fit them to encoded demonstrations, then sample latents for a specification.

After training, the posterior over c for label l of concept group j is approximated by a Gaussian
N(mu_jl, Sigma_jl), fitted by weighted MLE to samples of q(c|x, i) of the demonstrations labelled l
(paper, "Weak Labelling and User Specification"). Generation is conditioned on one label
(Algorithm 1) or on a composition of labels from different groups (Algorithm 2). Pure tensor code:
a LightningModule keeps a :class:`LabelGaussians` in buffers through its ``state_dict``.

Every sampler takes ``spread``, the scale of its draws' deviation from their Gaussian's mean: 1 (the
default, the paper) samples the fitted Gaussians, 0 only their means (every draw alike, but for the
labels a completion gives, WeakLabelNet.generate); between
them it draws the more typical demonstrations of a label (the truncation trick of Brock et al.,
2019): fewer draws fall where a label's demonstrations overlap another label's, at the cost of
variety.

Every sampler also takes ``emphasis``, how far each specified label is pushed along its group's
axis away from the group's other labels: each specified axis is shifted by ``(emphasis - 1) *
(mu_jl[a] - m_j[a])``, where ``m_j[a]`` is the mean of the group's label means on that axis (for two
labels, the midpoint between them). 1 (the paper) shifts nothing; 1.5 moves a label
half its distance from that midpoint further out, so a composition of labels whose demonstrations
lie near a heuristic's boundary (a long press that is also fast) is drawn where each label is
unambiguous; 0 draws every label at its group's midpoint. Like a guidance scale, it extrapolates
beyond the demonstrations, so too large a value leaves them (docs/decisions.md has where it was measured).
``emphasis`` is one number for every specified group or a mapping group -> emphasis (1 for a group it
leaves out): a model pushes only the labels of its :data:`EMPHASIS_MODALITIES` groups, the *how* of a
demonstration, by :data:`DEFAULT_EMPHASIS` unless told otherwise (:func:`group_emphasis`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from itertools import combinations

import torch
from torch import Tensor

from weaklfd.errors import WeakLFDError

# prior(n, generator) -> (n, Z) latent samples; the caller picks it to match the model's regulariser
Prior = Callable[[int, torch.Generator | None], Tensor]
# one emphasis for every specified group, or group index -> emphasis (1 for a group left out)
Emphasis = float | Mapping[int, float]


def emphasis_of(emphasis: Emphasis, group: int) -> float:
    """The emphasis ``emphasis`` gives group ``group``.

    Example:
        >>> emphasis_of(1.5, 0), emphasis_of({2: 1.5}, 0), emphasis_of({2: 1.5}, 2)
        (1.5, 1.0, 1.5)
    """
    return float(emphasis.get(group, 1.0)) if isinstance(emphasis, Mapping) else float(emphasis)


@dataclass
class LabelGaussians:
    """One Gaussian over the latent c per label per concept group.

    Groups have different numbers of labels, so tensors are padded to L = max(group_sizes); padded
    slots hold zeros and are never sampled.

    Args:
        means: (G, L, Z) mu_jl.
        covariances: (G, L, Z, Z) Sigma_jl, ridge-regularised so they are positive definite.
        counts: (G, L) effective sample weight behind each fit (sum of the sample weights).
        group_sizes: labels per group.
        group_axes: the latent axis c_j tied to each group.
    """

    means: Tensor
    covariances: Tensor
    counts: Tensor
    group_sizes: tuple[int, ...]
    group_axes: tuple[int, ...]

    def __post_init__(self) -> None:
        self.group_sizes = tuple(int(k) for k in self.group_sizes)
        self.group_axes = tuple(int(a) for a in self.group_axes)
        G, L, Z = self.means.shape
        if self.covariances.shape != (G, L, Z, Z) or self.counts.shape != (G, L):
            shapes = [tuple(t.shape) for t in (self.means, self.covariances, self.counts)]
            raise ValueError(f"means, covariances and counts {shapes} do not agree on (G, L, Z)")
        _check_groups(self.group_sizes, self.group_axes, G, L, Z)

    @property
    def latent_dim(self) -> int:
        return self.means.shape[-1]

    def state_dict(self) -> dict[str, Tensor]:
        """Tensors only, so a LightningModule can register them as buffers and checkpoint them."""
        return {
            "means": self.means,
            "covariances": self.covariances,
            "counts": self.counts,
            "group_sizes": torch.tensor(self.group_sizes, dtype=torch.long),
            "group_axes": torch.tensor(self.group_axes, dtype=torch.long),
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Tensor]) -> LabelGaussians:
        """Inverse of :meth:`state_dict`."""
        sizes, axes = tuple(state["group_sizes"].tolist()), tuple(state["group_axes"].tolist())
        return cls(state["means"], state["covariances"], state["counts"], sizes, axes)

    def to(self, device: torch.device | str) -> LabelGaussians:
        """A copy with the tensors on ``device``."""
        tensors = (self.means.to(device), self.covariances.to(device), self.counts.to(device))
        return LabelGaussians(*tensors, self.group_sizes, self.group_axes)

    def separation(self) -> Tensor:
        """(G,) how well each group's aligned axis separates the group's labels.

        For two labels this is the sensitivity index d' = |mu_1[a] - mu_0[a]| / sqrt((var_0[a] +
        var_1[a]) / 2) along the group's axis a (variances include the ridge); for more labels the
        mean d' over all label pairs; 0 for a group with a single label. Large (say > 2) means the
        axis carries the concept; ~0 means the labels are indistinguishable along it.
        """
        out = torch.zeros(len(self.group_sizes), dtype=self.means.dtype, device=self.means.device)
        for j, (k, a) in enumerate(zip(self.group_sizes, self.group_axes)):
            mu, var = self.means[j, :k, a], self.covariances[j, :k, a, a]  # (k,), (k,)
            pairs = [(mu[l] - mu[m]).abs() / torch.sqrt((var[l] + var[m]) / 2) for l, m in combinations(range(k), 2)]
            if pairs:
                out[j] = torch.stack(pairs).mean()
        return out

    def emphasis_shift(self, spec: dict[int, int], emphasis: Emphasis) -> Tensor:
        """(Z,) the shift that ``emphasis`` adds to latents drawn for ``spec`` (module docstring):
        ``(e_j - 1) * (mu_jl[a] - m_j[a])`` on each specified group's axis a (e_j: the group's
        emphasis, :func:`emphasis_of`), 0 elsewhere."""
        shift = torch.zeros(self.latent_dim, dtype=self.means.dtype, device=self.means.device)
        for j, l in spec.items():
            self._check_label(j, l)
            k, a = self.group_sizes[j], self.group_axes[j]
            shift[a] = (emphasis_of(emphasis, j) - 1.0) * (self.means[j, l, a] - self.means[j, :k, a].mean())
        return shift

    def _check_label(self, group: int, label: int) -> None:
        if not 0 <= group < len(self.group_sizes):
            raise ValueError(f"unknown group index {group}; there are {len(self.group_sizes)} groups")
        if not 0 <= label < self.group_sizes[group]:
            k = self.group_sizes[group]
            raise ValueError(f"label index {label} out of range for group {group} ({k} labels)")


def _check_groups(group_sizes: tuple[int, ...], group_axes: tuple[int, ...], G: int, L: int, Z: int) -> None:
    if len(group_sizes) != G or len(group_axes) != G:
        raise ValueError(f"{G} groups, but group_sizes {group_sizes} and group_axes {group_axes}")
    if any(not 1 <= k <= L for k in group_sizes):
        raise ValueError(f"group_sizes {group_sizes} must lie in [1, {L}]")
    # one-to-one: each group owns its own axis (paper: one latent axis per concept group)
    if any(not 0 <= a < Z for a in group_axes) or len(set(group_axes)) != G:
        raise ValueError(f"group_axes {group_axes} must be distinct axes in [0, {Z})")


def fit_label_gaussians(
    latents: Tensor,
    labels: Tensor,
    weights: Tensor | None,
    group_sizes: tuple[int, ...],
    group_axes: tuple[int, ...],
    ridge: float = 1e-3,
    min_weight: float = 1e-6,
) -> LabelGaussians:
    """Weighted maximum-likelihood Gaussians of the posterior samples of each label.

    Args:
        latents: (N, S, Z) S samples of q(c|x, i) per demonstration.
        labels: (N, G) long label index within each group, -1 where the group has no label.
        weights: (N, S, G) weight of each sample in group j's fit: the label head's probability
            p(y_j = l | c_j) of the demonstration's label l. None weighs samples uniformly (for
            models trained with gamma = 0, whose label heads are untrained).
        group_sizes: labels per group.
        group_axes: the latent axis tied to each group.
        ridge: added to the covariance diagonal, so it stays invertible with few demonstrations.
        min_weight: a label whose total sample weight is below this cannot be fitted.

    Returns:
        The fitted :class:`LabelGaussians`; covariances are the MLE (divided by the weight sum)
        plus ``ridge * I``.

    Raises:
        ValueError: shapes disagree, a label index is out of range, weights are negative, or a
            label of a group has no (or only ~zero-weight) demonstrations.
    """
    N, S, Z = latents.shape
    G = len(group_sizes)
    if labels.shape != (N, G):
        raise ValueError(f"labels {tuple(labels.shape)} should be (N, G) = ({N}, {G})")
    weights = latents.new_ones(N, S, G) if weights is None else weights
    if weights.shape != (N, S, G):
        raise ValueError(f"weights {tuple(weights.shape)} should be (N, S, G) = ({N}, {S}, {G})")
    if (weights < 0).any():
        raise ValueError("sample weights must be non-negative")
    L = max(group_sizes, default=0)
    _check_groups(tuple(group_sizes), tuple(group_axes), G, L, Z)
    sizes = torch.tensor(group_sizes, device=labels.device)
    if ((labels < -1) | (labels >= sizes)).any():
        raise ValueError(f"labels must be -1 or a label index below the group size {tuple(group_sizes)}")

    means = latents.new_zeros(G, L, Z)
    covs = latents.new_zeros(G, L, Z, Z)
    counts = latents.new_zeros(G, L)
    eye = torch.eye(Z, dtype=latents.dtype, device=latents.device)
    x = latents.reshape(N * S, Z)  # (N*S, Z)
    for j in range(G):
        for l in range(group_sizes[j]):
            # demos not labelled l in group j get weight 0 rather than being gathered out: no loop over N
            w = weights[:, :, j] * (labels[:, j] == l).to(weights.dtype)[:, None]  # (N, S)
            total = w.sum()
            if total <= min_weight:
                raise ValueError(f"cannot fit a Gaussian for group {j} label {l}: no demonstrations with weight > 0")
            w = w.reshape(N * S, 1) / total  # (N*S, 1) normalised weights
            mu = (w * x).sum(0)  # (Z,)
            d = x - mu  # (N*S, Z)
            means[j, l] = mu
            covs[j, l] = (w * d).T @ d + ridge * eye  # MLE: divided by the weight sum, not sum - 1
            counts[j, l] = total
    return LabelGaussians(means, covs, counts, tuple(group_sizes), tuple(group_axes))


def _randn(n: int, z: int, like: Tensor, generator: torch.Generator | None) -> Tensor:
    """(n, z) standard normals drawn on the generator's device (so it is honoured), moved to ``like``'s."""
    device = generator.device if generator is not None else like.device
    return torch.randn(n, z, generator=generator, device=device, dtype=like.dtype).to(like.device)


def sample_single(
    g: LabelGaussians, group: int, label: int, n: int, generator: torch.Generator | None = None, spread: float = 1.0,
    emphasis: Emphasis = 1.0,
) -> Tensor:
    """Algorithm 1: (n, Z) latents with every axis drawn from N(mu_jl, Sigma_jl).

    Args:
        g: the fitted label Gaussians.
        group: group index j.
        label: label index l within the group.
        n: number of samples.
        generator: random generator, for reproducible samples.
        spread: scale of the draws' deviation from the mean (module docstring): 1 the fitted
            Gaussian (the paper), 0 its mean only.
        emphasis: how far the label is pushed along its axis from its group's other labels
            (module docstring): 1 not at all (the paper).

    Raises:
        ValueError: unknown group or label index.
    """
    g._check_label(group, label)
    mu = g.means[group, label]  # (Z,)
    tril = torch.linalg.cholesky(g.covariances[group, label])  # (Z, Z)
    # randn @ L^T rather than MultivariateNormal.sample, which takes no generator
    return mu + g.emphasis_shift({group: label}, emphasis) + spread * _randn(n, g.latent_dim, mu, generator) @ tril.T  # (n, Z)


def sample_composition(
    g: LabelGaussians,
    spec: dict[int, int],
    n: int,
    prior: Prior,
    generator: torch.Generator | None = None,
    spread: float = 1.0,
    emphasis: Emphasis = 1.0,
) -> Tensor:
    """Algorithm 2: (n, Z) latents with axis c_j from label y_j's Gaussian, every other axis from the prior.

    The prior is sampled first for all axes, then each specified group's axis a is overwritten with
    draws from the marginal N(mu_jl[a], Sigma_jl[a, a]): the same distribution as the a-th value of
    a full Z-dim sample (the paper's wording), without drawing the Z - 1 values it throws away.
    Groups are visited in index order so the generator's stream does not depend on dict order.

    Args:
        g: the fitted label Gaussians.
        spec: group index j -> label index l; groups absent from it keep their prior values.
        n: number of samples.
        prior: ``prior(n, generator) -> (n, Z)``, matching the model's regulariser:
            :func:`standard_normal_prior` (VAE, GS) or :func:`uniform_prior` (AAE).
        generator: random generator, for reproducible samples.
        spread: scale of the specified axes' deviation from their labels' means; the prior's
            draws are left as they are (a GS prior's one-hot categories cannot be scaled).
        emphasis: how far each specified label is pushed along its axis (module docstring).

    Raises:
        ValueError: unknown group or label index, or a prior sample of the wrong shape.
    """
    for j, l in spec.items():
        g._check_label(j, l)
    c = prior(n, generator).to(device=g.means.device, dtype=g.means.dtype)  # (n, Z)
    if c.shape != (n, g.latent_dim):
        raise ValueError(f"the prior gave {tuple(c.shape)} samples, expected ({n}, {g.latent_dim})")
    c = c.clone()  # never write into a tensor the prior might hold on to
    shift = g.emphasis_shift(spec, emphasis)
    for j in sorted(spec):
        a = g.group_axes[j]
        mu, var = g.means[j, spec[j], a], g.covariances[j, spec[j], a, a]
        c[:, a] = mu + shift[a] + spread * var.sqrt() * _randn(n, 1, c, generator)[:, 0]
    return c


def aggregate_gaussian(g: LabelGaussians) -> tuple[Tensor, Tensor]:
    """Mean (Z,) and covariance (Z, Z) of the aggregate posterior, from the label Gaussians.

    Every training demonstration carries one group's label, so the label Gaussians of all groups,
    weighted by their counts, form a mixture over the whole training set; its first two moments
    approximate the aggregate posterior q(c) = E_x q(c | x, i) without another pass over the data.
    """
    mask = torch.zeros_like(g.counts, dtype=torch.bool)
    for j, k in enumerate(g.group_sizes):
        mask[j, :k] = True
    w = (g.counts * mask).flatten()  # (G*L,)
    w = w / w.sum()
    mu, cov = g.means.flatten(0, 1), g.covariances.flatten(0, 1)  # (G*L, Z), (G*L, Z, Z)
    mean = (w[:, None] * mu).sum(0)
    d = mu - mean
    second = (w[:, None, None] * (cov + d[:, :, None] * d[:, None, :])).sum(0)
    return mean, (second + second.T) / 2


def _specified_axes(
    g: LabelGaussians, spec: dict[int, int], n: int, like: Tensor, generator, spread: float = 1.0, emphasis: Emphasis = 1.0
) -> tuple[list[int], Tensor]:
    """The specified groups' axes (index order) and (n, len) draws from their labels' marginals."""
    axes, values = [], []
    shift = g.emphasis_shift(spec, emphasis)
    for j in sorted(spec):
        a = g.group_axes[j]
        mu, var = g.means[j, spec[j], a], g.covariances[j, spec[j], a, a]
        axes.append(a)
        values.append(mu + shift[a] + spread * var.sqrt() * _randn(n, 1, like, generator)[:, 0])
    return axes, torch.stack(values, dim=1)


def sample_conditional(
    g: LabelGaussians, spec: dict[int, int], n: int, generator: torch.Generator | None = None, spread: float = 1.0,
    emphasis: Emphasis = 1.0,
) -> Tensor:
    """(n, Z): each specified axis from its label's marginal (as Algorithm 2), every other axis from
    the aggregate posterior's Gaussian conditioned on those values.

    Algorithm 2 draws the other axes from the prior, which the trained aggregate posterior need not
    match (measured: axis means up to 1.3 and stds 0.5-0.7 against N(0, 1)), and ignores how
    they co-vary with the specified axes; the conditional keeps both. ``spread`` scales every
    draw's deviation from its mean (the specified values' and the conditional's); ``emphasis`` shifts
    the specified values before the rest is conditioned on them.
    """
    mean, cov = aggregate_gaussian(g)
    axes, values = _specified_axes(g, spec, n, mean, generator, spread, emphasis)
    rest = [a for a in range(g.latent_dim) if a not in axes]
    s_ss, s_rs = cov[axes][:, axes], cov[rest][:, axes]  # (S, S), (R, S)
    gain = torch.linalg.solve(s_ss, s_rs.T).T  # (R, S): S_rs S_ss^-1
    cond_mean = mean[rest] + (values - mean[axes]) @ gain.T  # (n, R)
    cond_cov = cov[rest][:, rest] - gain @ s_rs.T
    tril = torch.linalg.cholesky((cond_cov + cond_cov.T) / 2 + 1e-6 * torch.eye(len(rest), dtype=cov.dtype))
    c = mean.new_empty(n, g.latent_dim)
    c[:, axes] = values
    c[:, rest] = cond_mean + spread * _randn(n, len(rest), mean, generator) @ tril.T
    return c


def sample_product(
    g: LabelGaussians, spec: dict[int, int], n: int, generator: torch.Generator | None = None, spread: float = 1.0,
    emphasis: Emphasis = 1.0,
) -> Tensor:
    """(n, Z) from the product of the specified labels' full Gaussians, prod_j N(mu_jl, Sigma_jl).

    The product is the Gaussian whose precision is the sum of the labels' precisions: where every
    label's demonstrations agree it stays, where one label is sharp it wins. One label: Algorithm 1.
    ``spread`` scales the draws' deviation from the product's mean; ``emphasis`` shifts its mean
    along the specified axes.
    """
    precision, shift = 0, 0
    for j in sorted(spec):
        g._check_label(j, spec[j])
        inv = torch.linalg.inv(g.covariances[j, spec[j]])
        precision = precision + inv
        shift = shift + inv @ g.means[j, spec[j]]
    cov = torch.linalg.inv(precision)
    mean = cov @ shift + g.emphasis_shift(spec, emphasis)
    tril = torch.linalg.cholesky((cov + cov.T) / 2)
    return mean + spread * _randn(n, g.latent_dim, mean, generator) @ tril.T


def sample_marginal_product(
    g: LabelGaussians, spec: dict[int, int], n: int, generator: torch.Generator | None = None, spread: float = 1.0,
    emphasis: Emphasis = 1.0,
) -> Tensor:
    """(n, Z) from the product of the specified labels' Gaussians, each first marginalised off the axes of the
    *other* specified groups: label y_j speaks for its own axis and for the axes no label was given for.

    With one label per demonstration, a label's Gaussian also spans the other groups' axes only through which
    labels its few demonstrations happened to co-occur with; in :func:`sample_product` such a Gaussian can be the
    sharpest on another specified group's axis and overrule that group's own label (measured: "left soft long
    fast" drawn slow because the ``left`` demonstrations were). Here every specified axis is drawn from its own
    label's precision alone, and the unspecified axes (the free ones included) from all of theirs. One label:
    Algorithm 1. ``spread`` and ``emphasis`` as in :func:`sample_product`.
    """
    z = g.latent_dim
    specified = {g.group_axes[j] for j in spec}
    precision = g.means.new_zeros(z, z)
    shift = g.means.new_zeros(z)
    for j in sorted(spec):
        g._check_label(j, spec[j])
        keep = torch.tensor([a for a in range(z) if a not in specified or a == g.group_axes[j]])
        inv = torch.linalg.inv(g.covariances[j, spec[j]][keep][:, keep])  # the marginal's precision
        precision[keep[:, None], keep[None, :]] += inv
        shift[keep] += inv @ g.means[j, spec[j]][keep]
    cov = torch.linalg.inv(precision)
    mean = cov @ shift + g.emphasis_shift(spec, emphasis)
    tril = torch.linalg.cholesky((cov + cov.T) / 2)
    return mean + spread * _randn(n, z, mean, generator) @ tril.T


PAPER_DRAWS = {"spread": 1.0, "emphasis": 1.0}  # every sampler's latent-draw settings, at the paper's values


def changed_draws(settings: dict) -> dict:
    """The latent-draw settings of ``settings`` (a metrics dict, a summary, ...) that differ from
    :data:`PAPER_DRAWS`, in its order; a missing one counts as the paper's.

    Example:
        >>> changed_draws({"spread": 0.5, "emphasis": 1.0, "num": 200})
        {'spread': 0.5}
    """
    return {name: settings[name] for name, paper in PAPER_DRAWS.items() if settings.get(name, paper) != paper}


def draws_note(summary: dict, sampler: bool = False) -> str:
    """How the charted trajectories were drawn, for a title: the composition sampler (``sampler``)
    and the latent spread and emphasis where they are not the paper's 1; empty when there is nothing to say."""
    parts = [f"{summary['sampler']} sampler"] if sampler and summary.get("sampler") else []
    parts += [f"{name} {value:g}" for name, value in changed_draws(summary).items()]
    return "".join(f", {p}" for p in parts)


SAMPLERS = ("paper", "conditional", "product", "marginal", "mixture")  # how a composition of labels is sampled; mixture: weaklfd.label_mixtures
DEFAULT_SAMPLER = "marginal"  # measured (docs/decisions.md, the sampler row); "paper" is Algorithm 2
TASK_SAMPLERS = {"pouring": "mixture"}  # a task's own default, where it is not DEFAULT_SAMPLER (docs/decisions.md, the sampler row):
# pouring sideways is two motions (beside the cup on its left or on its right), which one Gaussian per label averages
DEFAULT_EMPHASIS = 1.25  # measured (docs/decisions.md, the emphasis row); the paper's sampling is 1
TASK_EMPHASIS = {"pouring": 1.5}  # a task's own default, where it is not DEFAULT_EMPHASIS (docs/decisions.md, the emphasis row):
# pouring's one pushed group, the amount: `fully` is met more often half as far again out
EMPHASIS_MODALITIES = ("effort", "manner")  # the groups a model's emphasis pushes: the how of a demonstration (dabbing's force, duration
# and speed; pouring's amount; not pouring's side, LabelGroup.emphasised), never where (docs/decisions.md, the emphasis row)
DEFAULT_COMPLETE = True  # measured (docs/decisions.md, the completion row): WeakLabelNet.generate completes the how groups
COMPLETED_MODALITIES = ("effort", "manner")  # the how of a demonstration: left out of a specification, each draw picks a label


def group_emphasis(groups, spec: dict[int, int], emphasis: float) -> dict[int, float]:
    """``emphasis`` for each specified group of an :data:`EMPHASIS_MODALITIES` modality that is ``emphasised``
    (``groups``: the task's LabelGroups), none for the others (measured, docs/decisions.md): further out along the
    depth axis a dab lands nearer the robot, where the same press reads soft; pushing pouring's cup with its side
    and amount lowered its compositions; and pouring's `sideways` is two motions (beside the cup on its left or
    right) on one axis, which one push cannot serve (pushing it lowered the compositions too).

    Example:
        >>> from weaklfd.schema import task_schema
        >>> group_emphasis(task_schema("dabbing").groups, {0: 1, 2: 1}, 1.5)
        {2: 1.5}
        >>> group_emphasis(task_schema("pouring").groups, {0: 1, 1: 1, 2: 0}, 1.25)
        {2: 1.25}
    """
    return {j: float(emphasis) for j in spec if groups[j].modality in EMPHASIS_MODALITIES and groups[j].emphasised}


def drawn_emphasis(groups, emphasis: float) -> float:
    """The emphasis a task's draws are made at: ``emphasis``, or 1 where no group is of an
    :data:`EMPHASIS_MODALITIES` modality, whose draws are then the paper's whatever was asked.

    Example:
        >>> from weaklfd.schema import task_schema
        >>> drawn_emphasis(task_schema("dabbing").groups, 1.25), drawn_emphasis(task_schema("pouring").groups, 1.25)
        (1.25, 1.25)
    """
    return float(emphasis) if any(g.modality in EMPHASIS_MODALITIES for g in groups) else 1.0


class SamplerError(WeakLFDError, ValueError):
    """A composition sampler that is not one of :data:`SAMPLERS`, or a spread or emphasis that is not a number >= 0."""


def check_spread(spread, flag: str = "spread") -> float:
    """``spread`` as a float if it is a finite number >= 0; SamplerError naming ``flag`` otherwise.

    Example:
        >>> check_spread("0.5")
        0.5
    """
    try:
        value = float(spread)
    except (TypeError, ValueError):
        raise SamplerError(f"{flag} must be a number >= 0, got {spread!r}") from None
    if isinstance(spread, bool) or not (math.isfinite(value) and value >= 0):
        raise SamplerError(f"{flag} must be a finite number >= 0, got {spread!r}")
    return value


def default_emphasis(task: str | None = None) -> float:
    """The emphasis a task's draws are made at unless told: :data:`TASK_EMPHASIS` for the task, else
    :data:`DEFAULT_EMPHASIS`.

    Example:
        >>> default_emphasis("dabbing"), default_emphasis("pouring"), default_emphasis()
        (1.25, 1.5, 1.25)
    """
    return TASK_EMPHASIS.get(task, DEFAULT_EMPHASIS)


def check_emphasis(emphasis, flag: str = "emphasis", task: str | None = None) -> float:
    """``emphasis`` as a float if it is a finite number >= 0, the task's :func:`default_emphasis` for None;
    SamplerError naming ``flag`` otherwise.

    Example:
        >>> check_emphasis(None), check_emphasis(None, task="pouring"), check_emphasis("1")
        (1.25, 1.5, 1.0)
    """
    return default_emphasis(task) if emphasis is None else check_spread(emphasis, flag)


def default_sampler(task: str, has_demo_codes: bool = True) -> str:
    """The sampler a model of ``task`` draws with when none is named: :data:`TASK_SAMPLERS`' or
    :data:`DEFAULT_SAMPLER`, which is also a ``mixture`` task's for a model that keeps no demonstration codes.

    Example:
        >>> default_sampler("dabbing"), default_sampler("pouring"), default_sampler("pouring", has_demo_codes=False)
        ('marginal', 'mixture', 'marginal')
    """
    sampler = TASK_SAMPLERS.get(task, DEFAULT_SAMPLER)
    return DEFAULT_SAMPLER if sampler == "mixture" and not has_demo_codes else sampler


def single_label_other(default: str) -> str:
    """The sampler whose single labels an evaluation records beside the default's: ``mixture`` (around a
    demonstration) beside a Gaussian default, :data:`DEFAULT_SAMPLER` (Algorithm 1, as every Gaussian sampler draws one
    label) beside ``mixture``.

    Example:
        >>> single_label_other("marginal"), single_label_other("mixture")
        ('mixture', 'marginal')
    """
    return DEFAULT_SAMPLER if default == "mixture" else "mixture"


def resolve_sampler(sampler: str | None, flag: str = "sampler", task: str | None = None) -> str:
    """``sampler``, or the default for None (``task``'s, :func:`default_sampler`; :data:`DEFAULT_SAMPLER` without
    one); SamplerError naming ``flag`` otherwise.

    Example:
        >>> resolve_sampler(None), resolve_sampler("paper"), resolve_sampler(None, task="pouring")
        ('marginal', 'paper', 'mixture')
    """
    sampler = (DEFAULT_SAMPLER if task is None else default_sampler(task)) if sampler is None else sampler
    if sampler not in SAMPLERS:
        raise SamplerError(f"{flag} must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    return sampler


def standard_normal_prior(latent_dim: int) -> Prior:
    """The N(0, I) prior of the VAE and GS models, as ``prior(n, generator) -> (n, Z)``.

    Args:
        latent_dim: Z.
    """

    def prior(n: int, generator: torch.Generator | None = None) -> Tensor:
        device = generator.device if generator is not None else None
        return torch.randn(n, latent_dim, generator=generator, device=device)

    return prior


def uniform_prior(latent_dim: int, low: float = -1.0, high: float = 1.0) -> Prior:
    """The U(low, high)^Z prior of the AAE models, as ``prior(n, generator) -> (n, Z)``.

    Args:
        latent_dim: Z.
        low: lower bound of every axis.
        high: upper bound of every axis.
    """
    if not low < high:
        raise ValueError(f"uniform prior needs low < high, got [{low}, {high}]")

    def prior(n: int, generator: torch.Generator | None = None) -> Tensor:
        device = generator.device if generator is not None else None
        return low + (high - low) * torch.rand(n, latent_dim, generator=generator, device=device)

    return prior
