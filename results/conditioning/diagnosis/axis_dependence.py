"""How much the concept axes of the training codes depend on each other, and how the intents sit on them.

For each checkpoint, over the 100 training demonstrations' posterior means (no augmentation):
- the normalised HSIC of every pair of concept axes (``weaklfd.nn.independence``: 0 independent, 1 one
  axis a function of the other), and their mean, the quantity ``independence_weight`` penalises;
- for the 4 force x duration intents (``sim_label_*``: every group known; a model sees one label per
  demonstration), the mean code on the force and duration axes. Unrotated axes put the soft and hard
  intents at the same force value whatever the duration, and the other way round.

    python results/conditioning/diagnosis/axis_dependence.py CKPT [CKPT ...] [--data weak-label-lfd]

A diagnosis, not part of the package. SIMULATED data.
"""

from __future__ import annotations

import itertools

import torch

from checkpoints_cli import load, run  # beside this script
from weaklfd.nn.independence import pairwise_dependence


def diagnose(ckpt: str, data: str) -> None:
    m, schema, _, train = load(ckpt, data, "train")
    with torch.no_grad():
        _, mean, _ = m.encode(train.images, train.trajectories)
    axes = list(m.hparams.group_axes)
    names = [g.name for g in schema.groups]
    dep = pairwise_dependence(mean[:, axes].double())
    pairs = {f"{names[a]}-{names[b]}": float(dep[a, b]) for a, b in itertools.combinations(range(len(axes)), 2)}
    print(ckpt)
    print(f"  mean pairwise dependence {sum(pairs.values()) / len(pairs):.3f}; " + ", ".join(f"{k} {v:.2f}" for k, v in pairs.items()))
    force, duration = names.index("force"), names.index("duration")
    y = torch.from_numpy(train.true_labels)
    for f, d in itertools.product((0, 1), repeat=2):
        sel = (y[:, force] == f) & (y[:, duration] == d)
        mu = mean[sel][:, [axes[force], axes[duration]]].mean(0)
        label = f"{schema.groups[force].labels[f]} {schema.groups[duration].labels[d]}"
        print(f"  {label:<11} n={int(sel.sum()):>2}: force axis {mu[0]:+.2f}, duration axis {mu[1]:+.2f}")


if __name__ == "__main__":
    run(diagnose, __doc__)
