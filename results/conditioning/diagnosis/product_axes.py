"""Which axes of the product sampler's typical code lose a composition the demonstrations' own codes keep.

For each checkpoint and each force/duration/speed composition, the mean of the training demonstrations'
codes intended as it (``codes' mean``, every group of the hidden intents known) and the mean of the
product of the three labels' Gaussians (``product``, the default sampler at spread 0) are decoded in the
5 held-out scenes, and then the product with one part replaced by the codes' mean: the spatial axes
(lateral, depth), each composed axis (force, duration, speed), and the unaligned axes. The share of the
5 scenes judged as the composition is printed for each. A diagnosis, not part of the package. SIMULATED data.

    python results/conditioning/diagnosis/product_axes.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import itertools

import numpy as np
import torch

from checkpoints_cli import judged, load, run  # beside this script
from weaklfd.conditioning import sample_product
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, train, test = load(ckpt, data, "train", "test")
    scenes = held_out_scenes(test, s)
    _, mean, _ = m.encode(train.images, train.trajectories)
    groups = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    axes = {g.name: a for g, a in zip(s.groups, m.hparams.group_axes)}
    parts = {"spatial": [axes["lateral"], axes["depth"]], **{n: [axes[n]] for n in COMPOSED_GROUPS[s.task]},
             "unaligned": [a for a in range(mean.shape[1]) if a not in axes.values()]}

    def share(z: torch.Tensor, spec: dict[int, int]) -> float:  # z (Z,): share of the held-out scenes judged as spec
        hits = []
        for sc in scenes:
            y = judged(m, lab, m.decode(z[None], m.image_encoder(sc.image[None])), sc.landmarks[None])[0]
            hits.append(all(int(y[j]) == l for j, l in spec.items()))
        return float(np.mean(hits))

    print(f"== {ckpt}")
    print(f"  {'composition':16s} {'codes':>5s} {'prod':>5s} " + " ".join(f"{'prod+' + k:>14s}" for k in parts))
    for labels in itertools.product(*(range(len(s.groups[j].labels)) for j in groups)):
        spec = dict(zip(groups, labels))
        rows = torch.from_numpy(np.all([train.true_labels[:, j] == l for j, l in spec.items()], axis=0))
        centre, product = mean[rows].mean(0), sample_product(m.label_gaussians, spec, 1, spread=0.0)[0]
        swapped = []
        for idx in parts.values():
            z = product.clone()
            z[idx] = centre[idx]
            swapped.append(share(z, spec))
        words = " ".join(s.groups[j].labels[l] for j, l in spec.items())
        print(f"  {words:16s} {share(centre, spec):5.2f} {share(product, spec):5.2f} " + " ".join(f"{v:14.2f}" for v in swapped))


if __name__ == "__main__":
    run(diagnose, __doc__)
