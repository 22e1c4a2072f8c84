"""What the GS encoder puts on its categorical axes: are the unbounded entries driven by the weak labels?

GS feeds the encoder's mean and log-variance (2Z) through one linear layer to every group's logits.
On the categorical axes neither the mean nor the log-variance entry has a KL (they feed only the
logits), so nothing but the loss through the logits bounds them. Section 9 of the conditioning
README explains a GS-weak fit's log-variance overflow by the weak labels' cross-entropy (gamma 300,
on the logits too: ``label_logits``), which rewards ever larger logits. If that is the cause, GS
(gamma 0) must keep those entries and its logits small, and GS-weak must not.

Per checkpoint, over the clean training demonstrations (posterior means, no sampling):
- ``|mean|``, ``|logvar|``: median and max of the categorical axes' entries;
- ``|logit gap|``: median of |logit_1 - logit_0| per two-label group (how confident q(y_j | x, i) is);
- ``from logvar``: the share of that gap the log-variance entries give (the layer's logvar columns
  alone, against the whole layer without its bias), median over demos and groups.

    python results/conditioning/diagnosis/gs_logvar.py CKPT [CKPT ...] [--data weak-label-lfd]

A diagnosis, not part of the package. SIMULATED data.
"""

from __future__ import annotations

import torch

from checkpoints_cli import load, run  # beside this script


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, _, train = load(ckpt, data, "train")
    reg = m.regularizer
    _, mean, logvar = m.encode(train.images, train.trajectories)
    axes = list(reg.group_axes)
    layer = reg.to_logits
    z = mean.shape[-1]
    whole = torch.cat([mean, logvar], -1) @ layer.weight.T  # (B, sum K), bias left out
    from_logvar = logvar @ layer.weight[:, z:].T
    gaps, shares, start = [], [], 0
    for k in reg.group_sizes:
        if k == 2:
            gap = whole[:, start + 1] - whole[:, start]
            gap_lv = from_logvar[:, start + 1] - from_logvar[:, start]
            gaps.append((gap + layer.bias[start + 1] - layer.bias[start]).abs())
            shares.append(gap_lv.abs() / (gap_lv.abs() + (gap - gap_lv).abs()).clamp(min=1e-12))
        start += k
    cat_mean, cat_logvar = mean[:, axes].abs(), logvar[:, axes].abs()
    gap, share = torch.cat(gaps), torch.cat(shares)
    print(
        f"{ckpt}\n  gamma {m.hparams.gamma:g}, {len(mean)} demos, {len(axes)} categorical axes:"
        f" |mean| median {cat_mean.median():.2f} max {cat_mean.max():.2f};"
        f" |logvar| median {cat_logvar.median():.2f} max {cat_logvar.max():.2f};"
        f" |logit gap| median {gap.median():.1f} max {gap.max():.1f}; from logvar {share.median():.2f}"
    )


if __name__ == "__main__":
    run(diagnose, __doc__)
