"""Where the training demonstrations of each force/duration/speed composition put their codes.

For each checkpoint and each of the 8 compositions of the simulator's hidden intents (``sim_label_*``,
every group known; a model sees one label per demonstration), over the training demonstrations
intended as it:
- ``demos``: the share the heuristics judge as the whole composition (the demonstrators' agreement);
- ``recon``: their reconstructions from the posterior mean in their own scene;
- ``own codes``: the same codes decoded in each of the 5 held-out scenes (no scene to recognise);
- ``codes' mean`` and ``product mean``: the mean of those codes, and the mean of the product of the
  three labels' Gaussians (the default sampler's typical code), each decoded in the 5 held-out
  scenes; with both vectors printed, so one can see on which axes they differ.

    python results/conditioning/diagnosis/composition_codes.py CKPT [CKPT ...] [--data weak-label-lfd]

A diagnosis, not part of the package. SIMULATED data.
"""

from __future__ import annotations

import itertools

import numpy as np
import torch

from checkpoints_cli import judged, load, run  # beside this script
from weaklfd.conditioning import sample_product
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS


def fmt(z: torch.Tensor) -> str:
    return "[" + " ".join(f"{float(v):5.2f}" for v in z) + "]"


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, train, test = load(ckpt, data, "train", "test")
    scenes = held_out_scenes(test, s)
    i, mean, _ = m.encode(train.images, train.trajectories)
    groups = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]

    def matches(x: torch.Tensor, landmarks: torch.Tensor, spec: dict[int, int]) -> np.ndarray:
        y = judged(m, lab, x, landmarks).numpy()
        return np.all([y[:, j] == l for j, l in spec.items()], axis=0)

    def in_held_out_scenes(z: torch.Tensor, spec: dict[int, int]) -> float:  # z (N, Z): share over N x scenes
        return float(np.mean([matches(m.decode(z, m.image_encoder(sc.image[None]).expand(len(z), -1)),
                                      sc.landmarks[None].expand(len(z), -1, -1), spec) for sc in scenes]))

    no_landmarks = torch.zeros(len(mean), len(s.objects), 2)  # the effort heuristics do not read them
    print(f"== {ckpt}\n  posterior-mean std per axis {fmt(mean.std(0))}")
    print(f"  {'composition':16s} {'n':>3s} {'demos':>5s} {'recon':>5s} {'own codes':>9s} {'codes mean':>10s} {'product mean':>12s}")
    for labels in itertools.product(*(range(len(s.groups[j].labels)) for j in groups)):
        spec = dict(zip(groups, labels))
        rows = torch.from_numpy(np.all([train.true_labels[:, j] == l for j, l in spec.items()], axis=0))
        words = " ".join(s.groups[j].labels[l] for j, l in spec.items())
        demos = matches(train.trajectories[rows], no_landmarks[rows], spec).mean()
        recon = matches(m.decode(mean[rows], i[rows]), no_landmarks[rows], spec).mean()
        centre, product = mean[rows].mean(0), sample_product(m.label_gaussians, spec, 1, spread=0.0)[0]
        print(f"  {words:16s} {int(rows.sum()):3d} {demos:5.2f} {recon:5.2f} {in_held_out_scenes(mean[rows], spec):9.2f}"
              f" {in_held_out_scenes(centre[None], spec):10.2f} {in_held_out_scenes(product[None], spec):12.2f}")
        print(f"  {'':16s} codes' mean {fmt(centre)}\n  {'':16s} product     {fmt(product)}")


if __name__ == "__main__":
    run(diagnose, __doc__)
