"""Each label as a mixture over its own demonstrations' codes: the ``mixture`` sampler.

A label Gaussian (:mod:`weaklfd.conditioning`) summarises a label's demonstrations by one mean and
covariance. With one weak label per demonstration, a label's few demonstrations differ in every
other group: on the default build the 9 training demonstrations labelled `long` are hard and soft
presses, so the Gaussian's mean lies between a soft and a hard press, where the decoder has seen
nothing (decoded there, `long`'s mean is judged short; ``docs/decisions.md``, the sampler row).
And the product of a composition's Gaussians takes in how each label's demonstrations happen to lie
in the other groups (8 of the 10 `short` demonstrations are soft, so `hard short *` is drawn
half-soft).

A tuple's demonstrations are only those whose codes the model itself reads as every asked label (on
each specified axis, likelier under that label's Gaussian than under the group's others): a
`blue_cup` demonstration encoded behind the cup is no member of a `blue_cup sideways fully` tuple.
On the clean pouring build the heaviest tuples of that composition held such demonstrations, and
its draws were judged partially in 0.30-0.88 of each test scene (0.29 met it; 1.00 with the
reading, docs/decisions.md, the sampler row).

Here label (j, l) is the mixture of N(m_n, (h s)^2) over the posterior means m_n of the training
demonstrations labelled l in group j, with s the per-axis std of all of them and h the bandwidth (a
kernel density estimate). One label: a demonstration of that label is picked at random and the draw
is made around its code. A composition is the product of its labels' mixtures: a mixture over every
tuple of one demonstration per label, each weighted by how well their codes agree on the specified
groups' axes (the Gaussian overlap of the tuple) and drawn around the tuple's mean. A tuple whose
`short` demonstration pressed softly disagrees with a `hard` one on the force axis and gets little
weight. The price is variety: a composition is drawn near the few tuples that agree (the
``effective_tuples`` of a draw say how many).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import torch
from torch import Tensor

from weaklfd.conditioning import Emphasis, emphasis_of
from weaklfd.errors import WeakLFDError

BANDWIDTH = 0.1  # h, in units of each axis' std over the demonstrations (measured: 0.3 was worse)
MAX_TUPLES = 200_000  # a composition with more tuples of demonstrations is drawn from a random subset


class NoDemoCodes(WeakLFDError, RuntimeError):
    """A model saved before it kept its demonstrations' codes: the mixture sampler cannot draw for it."""


@dataclass
class LabelMixtures:
    """The training demonstrations' codes and weak labels, sampled as one mixture per label.

    Args:
        codes: (N, Z) posterior means of the demonstrations the label Gaussians were fitted to.
        labels: (N, G) long label index within each group, -1 where the group has no label.
        group_sizes: labels per group.
        group_axes: the latent axis tied to each group.
        bandwidth: h, the kernels' std in units of each axis' std over ``codes``.
        other_bandwidth: the kernels' std on the axes of the other groups and the free axes (None: h).
            Wider, a label decides its own axis in a composition and only weakly the others.
    """

    codes: Tensor
    labels: Tensor
    group_sizes: tuple[int, ...]
    group_axes: tuple[int, ...]
    bandwidth: float = BANDWIDTH
    other_bandwidth: float | None = None

    def __post_init__(self) -> None:
        if self.codes.ndim != 2 or self.labels.shape != (len(self.codes), len(self.group_sizes)):
            raise ValueError(f"codes {tuple(self.codes.shape)} and labels {tuple(self.labels.shape)} should be (N, Z) and (N, {len(self.group_sizes)})")
        if not self.bandwidth > 0:
            raise ValueError(f"bandwidth must be > 0, got {self.bandwidth}")

    @property
    def scale(self) -> Tensor:
        """(Z,) each axis' std over the codes (1 where it is 0)."""
        std = self.codes.std(0) if len(self.codes) > 1 else torch.ones_like(self.codes[0])
        return torch.where(std > 0, std, torch.ones_like(std))

    def members(self, group: int, label: int) -> Tensor:
        """Indices of the demonstrations labelled ``label`` in ``group``; ValueError for none."""
        if not 0 <= group < len(self.group_sizes) or not 0 <= label < self.group_sizes[group]:
            raise ValueError(f"unknown label {label} of group {group}")
        rows = torch.nonzero(self.labels[:, group] == label).flatten()
        if len(rows) == 0:
            raise ValueError(f"no demonstration is labelled {label} in group {group}")
        return rows

    def emphasis_shift(self, spec: dict[int, int], emphasis: Emphasis) -> Tensor:
        """(Z,) as :meth:`weaklfd.conditioning.LabelGaussians.emphasis_shift`, with the labels' mean codes."""
        shift = torch.zeros(self.codes.shape[1], dtype=self.codes.dtype)
        for j, l in spec.items():
            a = self.group_axes[j]
            means = torch.stack([self.codes[self.members(j, k), a].mean() for k in range(self.group_sizes[j])])
            shift[a] = (emphasis_of(emphasis, j) - 1.0) * (means[l] - means.mean())
        return shift

    def reads(self, group: int, label: int) -> Tensor:
        """(N,) bool: the codes whose axis of ``group`` is likelier under ``label``'s Gaussian on that axis (the mean
        and std of its demonstrations' codes there) than under any other label's of the group."""
        a = self.group_axes[group]
        x = self.codes[:, a]
        log_density = []
        for k in range(self.group_sizes[group]):
            v = self.codes[self.members(group, k), a]
            std = (v.std() if len(v) > 1 else self.scale[a]).clamp_min(1e-6)
            log_density.append(-0.5 * ((x - v.mean()) / std).pow(2) - std.log())
        return torch.stack(log_density, 1).argmax(1) == label

    def agreeing_members(self, spec: dict[int, int]) -> list[Tensor]:
        """For each specified group in order, its label's demonstrations whose codes read (:meth:`reads`) as every
        label of ``spec``; all of its demonstrations where none does."""
        groups = sorted(spec)
        members = [self.members(j, spec[j]) for j in groups]  # ValueError for an unknown label
        agree = torch.ones(len(self.codes), dtype=torch.bool)
        for j in groups:
            agree &= self.reads(j, spec[j])
        return [m[agree[m]] if bool(agree[m].any()) else m for m in members]

    def tuples(self, spec: dict[int, int], generator: torch.Generator | None = None) -> tuple[Tensor, Tensor]:
        """The mixture of ``spec``: (M,) weights summing to 1 and (M, Z) centres, one per tuple of one demonstration
        per specified label, from :meth:`agreeing_members` (a random subset of MAX_TUPLES where there are more)."""
        groups = sorted(spec)
        members = self.agreeing_members(spec)
        if math.prod(len(m) for m in members) <= MAX_TUPLES:
            index = torch.tensor(list(itertools.product(*[m.tolist() for m in members])))  # (M, K)
        else:
            index = torch.stack([m[torch.randint(len(m), (MAX_TUPLES,), generator=generator)] for m in members], 1)
        codes = self.codes[index]  # (M, K, Z)
        precision = self.precisions(groups)  # (K, Z)
        centres = (precision * codes).sum(1) / precision.sum(0)  # the product of the tuple's kernels: its mean
        axes = [self.group_axes[j] for j in groups]
        disagreement = (precision[:, axes] * (codes[..., axes] - centres[:, None, axes]).pow(2)).sum((1, 2))
        return torch.softmax(-0.5 * disagreement, 0), centres

    def precisions(self, groups: list[int]) -> Tensor:
        """(K, Z) the kernels' precisions, one row per specified group: 1 / (h s)^2 on the group's own
        axis, 1 / (h_o s)^2 on every other (h_o = ``other_bandwidth``, h when None)."""
        other = self.bandwidth if self.other_bandwidth is None else self.other_bandwidth
        width = torch.full((len(groups), self.codes.shape[1]), float(other), dtype=self.codes.dtype)
        for k, j in enumerate(groups):
            width[k, self.group_axes[j]] = self.bandwidth
        return 1.0 / (width * self.scale).pow(2)

    def effective_tuples(self, spec: dict[int, int]) -> float:
        """1 / sum(w^2) of the composition's tuple weights: how many tuples its draws come from."""
        weights, _ = self.tuples(spec)
        return float(1.0 / weights.pow(2).sum())

    def sample(
        self, spec: dict[int, int], n: int, generator: torch.Generator | None = None, spread: float = 1.0, emphasis: Emphasis = 1.0,
    ) -> Tensor:
        """(n, Z) latents for one label or a composition (module docstring). ``spread`` scales the
        kernels' width (0: the tuples' centres); ``emphasis`` shifts the specified axes as the
        Gaussian samplers do."""
        if not spec:
            raise ValueError("the mixture sampler needs at least one label")
        weights, centres = self.tuples(spec, generator)
        pick = torch.multinomial(weights, n, replacement=True, generator=generator)
        width = spread * self.precisions(sorted(spec)).sum(0).rsqrt()  # the product of the K kernels
        noise = torch.randn(n, self.codes.shape[1], generator=generator, dtype=self.codes.dtype)
        return centres[pick] + width * noise + self.emphasis_shift(spec, emphasis)
