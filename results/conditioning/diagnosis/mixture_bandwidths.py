"""The mixture sampler's bandwidths, measured: h on a label's own axis, h_o on the others.

For each checkpoint (one that keeps its demonstration codes: ``add_demo_codes.py``), the 10 single labels
and 8 compositions drawn by :class:`weaklfd.label_mixtures.LabelMixtures` at each (h, h_o), N draws in each of
the 5 held-out scenes, judged by the heuristics; the means, and the compositions' effective tuples.
A diagnosis, not part of the package. SIMULATED data.

    python results/conditioning/diagnosis/mixture_bandwidths.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import torch

from checkpoints_cli import load, run, share_in_scenes  # beside this script
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS

N = 100
SETTINGS = ((0.1, None), (0.1, 0.3), (0.1, 1.0), (0.2, 1.0), (0.05, 1.0))


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, test = load(ckpt, data, "test")
    scenes = held_out_scenes(test, s)
    composed = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    singles = [{j: l} for j in range(len(s.groups)) for l in range(len(s.groups[j].labels))]
    comps = [dict(zip(composed, labs)) for labs in itertools.product(*(range(len(s.groups[j].labels)) for j in composed))]

    def score(mix, spec) -> float:
        gen = torch.Generator().manual_seed(0)
        return share_in_scenes(m, lab, scenes, lambda: mix.sample(spec, N, gen), spec)

    print(f"== {ckpt}")
    for h, ho in SETTINGS:
        mix = dataclasses.replace(m.label_mixtures, bandwidth=h, other_bandwidth=ho)
        single = [score(mix, spec) for spec in singles]
        comp = [score(mix, spec) for spec in comps]
        eff = [mix.effective_tuples(spec) for spec in comps]
        print(f"  h {h:4.2f} h_o {str(ho):4s}: singles {np.mean(single):.2f} (min {min(single):.2f})  compositions {np.mean(comp):.2f}"
              f" [{' '.join(f'{v:.2f}' for v in comp)}]  effective tuples {np.median(eff):.1f}")


if __name__ == "__main__":
    run(diagnose, __doc__)
