"""Label predictors: one linear layer per concept group, reading only that group's latent axis."""

from __future__ import annotations

import torch
from torch import nn


class LabelHeads(nn.Module):
    """p(y_j | c_j) for every group j: softmax(w_j c_j + b_j) over the group's labels.

    Args:
        group_sizes: labels per group.
        group_axes: latent axis each group reads.
    """

    def __init__(self, group_sizes: list[int], group_axes: list[int]):
        super().__init__()
        if len(group_sizes) != len(group_axes):
            raise ValueError(f"{len(group_sizes)} group sizes but {len(group_axes)} axes")
        self.heads = nn.ModuleList(nn.Linear(1, k) for k in group_sizes)
        self.group_axes = list(group_axes)

    def forward(self, c: torch.Tensor) -> list[torch.Tensor]:
        """(B, Z) latents -> one (B, L_j) logit tensor per group."""
        return [head(c[:, axis : axis + 1]) for head, axis in zip(self.heads, self.group_axes)]


def masked_cross_entropy(logits: list[torch.Tensor], labels: torch.Tensor) -> torch.Tensor:
    """sum_j 1[y_j present] CE(logits_j, y_j), averaged over the samples that carry a label.

    Args:
        logits: one (B, L_j) tensor per group.
        labels: (B, G) long, -1 where the group has no label.

    Returns:
        A scalar; 0 for a batch where no sample is labelled.
    """
    present = labels >= 0  # (B, G)
    per_sample = logits[0].new_zeros(labels.shape[0])
    for j, group_logits in enumerate(logits):
        ce = nn.functional.cross_entropy(group_logits, labels[:, j].clamp(min=0), reduction="none")  # (B,)
        per_sample = per_sample + torch.where(present[:, j], ce, torch.zeros_like(ce))
    labelled = present.any(dim=1)
    return per_sample.sum() / labelled.sum().clamp(min=1)
