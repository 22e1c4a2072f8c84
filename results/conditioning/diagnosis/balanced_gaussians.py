"""The label Gaussians refitted with the other groups balanced: a prototype for the product sampler.

Each label's Gaussian is fitted to its 10 demonstrations (default build: one label per demonstration, 10
per label), and the product sampler multiplies the three labels' Gaussians of a composition. Where a
label's demonstrations happen to lean one way in another group (the 10 `short` ones are 8 soft, 2 hard by
the simulator's hidden intents), its Gaussian leans that way on that group's axis, and the product draws
`hard short *` half-soft. Here each sample's weight in its label's fit (the head's p of its own label, as
:class:`weaklfd.callbacks.LabelGaussianCallback`) is multiplied, for every other group k, by
sum_l' p_k(l' | c) / (L_k f_k(l')), where f_k(l') is the label's weighted share of samples the head of group
k puts at l': each other group's labels then weigh the same in the fit. Judged with the product sampler
in the 5 held-out scenes, N draws per scene, against the stored Gaussians and a plain refit.
A diagnosis, not part of the package. SIMULATED data.

    python results/conditioning/diagnosis/balanced_gaussians.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import itertools

import numpy as np
import pyarrow.parquet as pq
import torch

from checkpoints_cli import load, run, share_in_scenes  # beside this script
from weaklfd.conditioning import fit_label_gaussians, sample_product
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS

N, S = 100, 10


def balance(probs: list[torch.Tensor], labels: torch.Tensor, own: torch.Tensor) -> torch.Tensor:
    """(N, S, G) weights: own (N, S, G) times, for each labelled group j, the balance factor over the others."""
    out = own.clone()
    G = len(probs)
    for j in range(G):
        for l in range(probs[j].shape[-1]):
            rows = labels[:, j] == l
            w = own[rows, :, j]  # (n, S)
            factor = torch.ones_like(w)
            for k in range(G):
                if k == j:
                    continue
                p = probs[k][rows]  # (n, S, L_k)
                share = (w[..., None] * p).sum((0, 1)) / w.sum()  # (L_k,)
                factor = factor * (p / (p.shape[-1] * share.clamp(min=1e-3))).sum(-1)
            out[rows, :, j] = w * factor
    return out


def pseudo_fit(c: torch.Tensor, labels: torch.Tensor, probs: list[torch.Tensor], sizes, axes):
    """Every demonstration in every label's fit: a demonstration labelled in group j with weight 1 for its
    label (0 for the others), an unlabelled one with its head's p(l | c) (each label's fit then sees ~half
    of all demonstrations, not its 9-10)."""
    G, L = len(sizes), max(sizes)
    means, covs, counts = c.new_zeros(G, L, c.shape[-1]), c.new_zeros(G, L, c.shape[-1], c.shape[-1]), c.new_zeros(G, L)
    x = c.reshape(-1, c.shape[-1])
    for j in range(G):
        for l in range(sizes[j]):
            w = torch.where(labels[:, j, None] >= 0, (labels[:, j, None] == l).float().expand_as(probs[j][..., l]), probs[j][..., l])
            w = w.reshape(-1, 1) / w.sum()
            mu = (w * x).sum(0)
            d = x - mu
            means[j, l], covs[j, l], counts[j, l] = mu, (w * d).T @ d + 1e-3 * torch.eye(x.shape[-1]), 1.0
    from weaklfd.conditioning import LabelGaussians
    return LabelGaussians(means, covs, counts, tuple(sizes), tuple(axes))


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, train, test = load(ckpt, data, "train", "test")
    scenes = held_out_scenes(test, s)
    table = pq.read_table(f"{data}/{s.task}/train-00000-of-00001.parquet", columns=["group", "label"]).to_pydict()
    offsets = np.cumsum([0] + [len(g.labels) for g in s.groups])
    labels = torch.full((len(table["group"]), len(s.groups)), -1, dtype=torch.long)
    for row, (g, l) in enumerate(zip(table["group"], table["label"])):
        labels[row, g] = l - offsets[g]
    _, mean, logvar = m.encode(train.images, train.trajectories)
    gen = torch.Generator().manual_seed(0)
    c = m.regularizer.posterior(mean, logvar, S, m.global_step, gen)  # (N, S, Z)
    probs = [x.softmax(-1).reshape(len(mean), S, -1) for x in m.heads(c.reshape(-1, c.shape[-1]))]
    own = torch.stack([p.gather(-1, labels[:, j].clamp(min=0)[:, None, None].expand(-1, S, 1))[..., 0] for j, p in enumerate(probs)], -1)
    sizes, axes = m.hparams.group_sizes, m.hparams.group_axes
    fits = {"stored": m.label_gaussians, "refit": fit_label_gaussians(c, labels, own, sizes, axes),
            "balanced": fit_label_gaussians(c, labels, balance(probs, labels, own), sizes, axes),
            "pseudo": pseudo_fit(c, labels, probs, sizes, axes)}
    groups = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]

    def score(g, spec) -> float:
        return share_in_scenes(m, lab, scenes, lambda: sample_product(g, spec, N, generator=gen), spec)

    print(f"== {ckpt}\n  {'composition':16s} " + " ".join(f"{k:>8s}" for k in fits))
    res = []
    for labs in itertools.product(*(range(len(s.groups[j].labels)) for j in groups)):
        spec = dict(zip(groups, labs))
        res.append([score(g, spec) for g in fits.values()])
        words = " ".join(s.groups[j].labels[l] for j, l in spec.items())
        print(f"  {words:16s} " + " ".join(f"{v:8.2f}" for v in res[-1]))
    print(f"  {'mean':16s} " + " ".join(f"{v:8.2f}" for v in np.mean(res, 0)))


if __name__ == "__main__":
    run(diagnose, __doc__)
