"""How varied a composition's trajectories are, by sampler: the std across draws, as the evaluation's single-label variety.

For each checkpoint (keeping its demonstration codes) and each of the 8 force/duration/speed compositions, N
trajectories drawn in each held-out scene by the ``product`` and ``mixture`` samplers; the std across the
draws per normalised value, averaged over values, scenes and compositions, and the mixture's median
effective tuples. A diagnosis, not part of the package. SIMULATED data.

    python results/conditioning/diagnosis/composition_variety.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import itertools

import numpy as np
import torch

from checkpoints_cli import load, run  # beside this script
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS

N = 100


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, test = load(ckpt, data, "test")
    scenes = held_out_scenes(test, s)
    composed = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    comps = [dict(zip(composed, labs)) for labs in itertools.product(*(range(len(s.groups[j].labels)) for j in composed))]
    out = {}
    for sampler in ("product", "mixture"):
        out[sampler] = np.mean([float(m.generate(sc.image, spec, N, seed=k, sampler=sampler)["normalized"].std(0, correction=0).mean())
                                for spec in comps for k, sc in enumerate(scenes)])
    singles = [{j: l} for j in range(len(s.groups)) for l in range(len(s.groups[j].labels))]
    single = {sampler: np.mean([float(m.generate(sc.image, spec, N, seed=k, sampler=sampler)["normalized"].std(0, correction=0).mean())
                                for spec in singles for k, sc in enumerate(scenes)]) for sampler in ("product", "mixture")}
    eff = np.median([m.label_mixtures.effective_tuples(spec) for spec in comps])
    print(f"{ckpt}: compositions' variety product {out['product']:.3f}, mixture {out['mixture']:.3f} (median effective tuples {eff:.1f}); "
          f"single labels' variety Algorithm 1 {single['product']:.3f}, mixture {single['mixture']:.3f}")


if __name__ == "__main__":
    run(diagnose, __doc__)
