"""Why `long` is generated too short: the hold the heuristic measures, demonstrations against the model.

For each checkpoint: the heuristic's held steps (steps within 0.2 of the press signal's maximum, averaged over
the shoulder-lift and upper-arm-roll efforts; long above 50) of the training demonstrations intended long and
short (the simulator's hidden intents), of their reconstructions in their own scene, of the same codes decoded in the held-out scenes, and of `long` and
`short` drawn by the product sampler in the 5 held-out scenes (N each), of the label Gaussian's mean, and of draws with
only the force axis set to the Gaussian's mean; median and the share above 50.
A diagnosis, not part of the package. SIMULATED data.

    python results/conditioning/diagnosis/long_hold.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import torch

from checkpoints_cli import load, run  # beside this script
from weaklfd.conditioning import sample_product
from weaklfd.evaluation import held_out_scenes
from weaklfd.metrics.heuristics import held_steps

N = 100


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, train, test = load(ckpt, data, "train", "test")
    scenes = held_out_scenes(test, s)
    i, mean, _ = m.encode(train.images, train.trajectories)
    j = s.group_index("duration")
    gen = torch.Generator().manual_seed(0)

    def held(x: torch.Tensor) -> torch.Tensor:
        _, efforts = m.denormalize(x)
        return held_steps(lab.normalize_efforts(efforts))  # as the heuristics judge it

    def line(name: str, h: torch.Tensor) -> str:
        return f"  {name:28s} n={len(h):4d} median {float(h.median()):6.1f}  share > 50 {float((h > 50).float().mean()):.2f}"

    print(f"== {ckpt}")
    for l, word in enumerate(s.groups[j].labels):
        rows = train.true_labels[:, j] == l
        print(line(f"{word} demos", held(train.trajectories[rows])))
        print(line(f"{word} reconstructions", held(m.decode(mean[rows], i[rows]))))
        own = [held(m.decode(mean[rows], m.image_encoder(sc.image[None]).expand(int(rows.sum()), -1))) for sc in scenes]
        print(line(f"{word} own codes, held-out", torch.cat(own)))
        drawn = [held(m.decode(sample_product(m.label_gaussians, {j: l}, N, generator=gen), m.image_encoder(sc.image[None]).expand(N, -1))) for sc in scenes]
        print(line(f"{word} drawn (product)", torch.cat(drawn)))
        centre = m.label_gaussians.means[j, l][None].expand(N, -1)
        print(line(f"{word}'s Gaussian mean", torch.cat([held(m.decode(centre, m.image_encoder(sc.image[None]).expand(N, -1))) for sc in scenes])))
        z = sample_product(m.label_gaussians, {j: l}, N, generator=torch.Generator().manual_seed(1))
        force = m.hparams.group_axes[s.group_index("force")]
        z[:, force] = m.label_gaussians.means[j, l, force]
        print(line(f"{word} drawn, force axis at mean", torch.cat([held(m.decode(z, m.image_encoder(sc.image[None]).expand(N, -1))) for sc in scenes])))


if __name__ == "__main__":
    run(diagnose, __doc__)
