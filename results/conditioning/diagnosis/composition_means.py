"""Where a force/duration/speed composition is lost: at its typical code, or in the spread around it.

For each checkpoint and each of the 8 compositions, with the package's default sampler (``product``:
the product of the three labels' Gaussians), on the 5 held-out scenes:
- ``mean``: the product's mean decoded (spread 0), the composition's typical code; the share of
  scenes judged as the whole composition;
- ``0.5``, ``1``: 200 draws per scene at spread 0.5 and 1 (1 is the evaluation's), the share judged
  as the whole composition, and at spread 1 the share each group gets right (force / duration / speed);
- ``axis``: where the product's mean sits on each composed group's aligned axis, between the group's
  two label Gaussians' means on that axis: 0 at the first label's (soft, short, slow), 1 at the
  second's (hard, long, fast). A composition whose group reads, say, 0.3 for ``long`` sits closer to
  ``short`` on the duration axis than to ``long``: the other labels' Gaussians pulled it there.

    python results/conditioning/diagnosis/composition_means.py CKPT [CKPT ...] [--data weak-label-lfd]

A diagnosis, not part of the package. SIMULATED data.
"""

from __future__ import annotations

import itertools

import torch

from checkpoints_cli import load, run  # beside this script
from weaklfd.conditioning import sample_product
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS

DRAWS = 200


def judged(m, lab, scene, spec: dict[int, int], spread: float, n: int) -> torch.Tensor:
    """(n, G) heuristic labels of n trajectories generated for ``spec`` in ``scene``."""
    out = m.generate(scene.image, spec, n, seed=0, sampler="product", spread=spread)
    return lab(out["positions"].double(), out["efforts"], scene.landmarks[None].expand(n, -1, -1))


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, test = load(ckpt, data, "test")
    scenes = held_out_scenes(test, s)
    groups = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    g = m.label_gaussians
    print(f"== {ckpt}")
    print(f"  {'composition':18s} {'mean':>5s} {'0.5':>5s} {'1':>5s}   per group at 1   axis (0 first label, 1 second)")
    for labels in itertools.product(*(range(len(s.groups[j].labels)) for j in groups)):
        spec = dict(zip(groups, labels))
        words = " ".join(s.groups[j].labels[l] for j, l in spec.items())
        share = {}
        for spread, n in ((0.0, 1), (0.5, DRAWS), (1.0, DRAWS)):
            y = torch.cat([judged(m, lab, sc, spec, spread, n) for sc in scenes])  # (scenes x n, G)
            hits = torch.stack([y[:, j] == l for j, l in spec.items()], -1)  # (N, 3)
            share[spread] = (hits.all(-1).float().mean(), hits.float().mean(0))
        mean = sample_product(g, spec, 1, spread=0.0)[0]
        axis = []
        for j in groups:
            a = g.group_axes[j]
            lo, hi = g.means[j, 0, a], g.means[j, 1, a]
            axis.append(float((mean[a] - lo) / (hi - lo)))
        per = " / ".join(f"{float(v):.2f}" for v in share[1.0][1])
        print(f"  {words:18s} {float(share[0.0][0]):5.2f} {float(share[0.5][0]):5.2f} {float(share[1.0][0]):5.2f}"
              f"   {per}   " + " / ".join(f"{v:5.2f}" for v in axis))


if __name__ == "__main__":
    run(diagnose, __doc__)
