"""A composition drawn from the aggregate posterior, weighted by the label heads: a prototype.

p(c | y_1..y_K) is proportional to q(c) prod_k p(y_k | c) when the labels are independent given c. q(c) is the
mixture of the training demonstrations' posteriors, p(y_k | c) the model's own head for group k (it reads
only that group's axis). Drawn by picking a demonstration with weight prod_k p(y_k | mean_n) and then
c ~ N(mean_n, diag(var_n)). The product of the labels' Gaussians (the default sampler) also multiplies in
how each label's demonstrations lie on the other groups' axes: on the default build the 10 `short`
demonstrations are 8 soft and 2 hard, so `hard short *` is drawn half-soft. ``known``: the same, but a
demonstration's own weak label replaces its head's prediction for that group.
Judged in the 5 held-out scenes, N draws each, against the product sampler with the same N.
A diagnosis, not part of the package. SIMULATED data.

    python results/conditioning/diagnosis/heads_sampler.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import itertools

import numpy as np
import pyarrow.parquet as pq
import torch

from checkpoints_cli import load, run, share_in_scenes  # beside this script
from weaklfd.conditioning import sample_product
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS

N = 100


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, train, test = load(ckpt, data, "train", "test")
    scenes = held_out_scenes(test, s)
    _, mean, logvar = m.encode(train.images, train.trajectories)
    probs = [torch.softmax(x, -1) for x in m.heads(mean)]  # one (D, L_j) per group
    table = pq.read_table(f"{data}/{s.task}/train-00000-of-00001.parquet", columns=["demo_id", "group", "label"]).to_pydict()
    offsets = np.cumsum([0] + [len(g.labels) for g in s.groups])
    known = [dict() for _ in s.groups]  # group -> {row: label within the group}
    for row, (g, l) in enumerate(zip(table["group"], table["label"])):
        known[g][row] = l - offsets[g]
    groups = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    gen = torch.Generator().manual_seed(0)

    def score(draw, spec) -> float:
        return share_in_scenes(m, lab, scenes, draw, spec)

    def mixture(weights: torch.Tensor):
        def draw():
            n = torch.multinomial(weights, N, replacement=True, generator=gen)
            return mean[n] + (0.5 * logvar[n]).exp() * torch.randn(N, mean.shape[1], generator=gen)
        return draw

    print(f"== {ckpt}\n  {'composition':16s} {'product':>7s} {'heads':>6s} {'known':>6s} {'eff. n (heads)':>14s}")
    res = []
    for labels in itertools.product(*(range(len(s.groups[j].labels)) for j in groups)):
        spec = dict(zip(groups, labels))
        w_heads = torch.ones(len(mean))
        w_known = torch.ones(len(mean))
        for j, l in spec.items():
            w_heads = w_heads * probs[j][:, l]
            p = probs[j][:, l].clone()
            for row, kl in known[j].items():
                p[row] = float(kl == l)
            w_known = w_known * p
        eff = float(w_heads.sum() ** 2 / (w_heads ** 2).sum())
        prod = score(lambda: sample_product(m.label_gaussians, spec, N, generator=gen), spec)
        r = (prod, score(mixture(w_heads), spec), score(mixture(w_known), spec))
        res.append(r)
        words = " ".join(s.groups[j].labels[l] for j, l in spec.items())
        print(f"  {words:16s} {r[0]:7.2f} {r[1]:6.2f} {r[2]:6.2f} {eff:14.1f}")
    print(f"  {'mean':16s} " + " ".join(f"{v:6.2f}" for v in np.mean(res, 0)))


if __name__ == "__main__":
    run(diagnose, __doc__)
