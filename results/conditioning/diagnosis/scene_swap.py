"""Whether the decoder takes how a demonstration was done from its scene: reconstructions with another scene's image code.

For each checkpoint, every training demonstration's posterior mean c is decoded with its own image
code i and with the image code of another training scene (5 random permutations), and the force,
duration and speed heuristics judge both. Rows: the demonstrations whose simulator intent is the
label; columns: the share judged as the label for the demonstrations themselves, the reconstruction
in their own scene, in another scene, and how often another scene keeps the own-scene class.
With one demonstration per scene, a drop from "own scene" to "other scene" means the decoder reads
part of *how* from i (which scene, hence which demonstration) instead of from c.

    python results/conditioning/diagnosis/scene_swap.py CKPT [CKPT ...] [--data weak-label-lfd]

SIMULATED data.
"""

from __future__ import annotations

import torch

from checkpoints_cli import judged, load  # beside this script
from weaklfd.schema import COMPOSED_GROUPS

PERMUTATIONS = 5


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, train = load(ckpt, data, "train")
    landmarks = torch.zeros(len(train.images), len(s.objects), 2)  # the effort heuristics do not look at them
    i, mean, _ = m.encode(train.images, train.trajectories)
    demo, own = judged(m, lab, train.trajectories, landmarks), judged(m, lab, m.decode(mean, i), landmarks)
    generator = torch.Generator().manual_seed(0)
    other = [judged(m, lab, m.decode(mean, i[torch.randperm(len(i), generator=generator)]), landmarks) for _ in range(PERMUTATIONS)]
    truth = torch.from_numpy(train.true_labels)
    print(f"== {ckpt}  ({len(i)} training demonstrations, image-code std {float(i.std(0).mean()):.3f})")
    print(f"  {'label':8s} {'demos':>6s} {'own scene':>10s} {'other scene':>12s} {'class kept':>11s}")
    for name in COMPOSED_GROUPS[s.task]:
        j = s.group_index(name)
        for l, word in enumerate(s.groups[j].labels):
            rows = truth[:, j] == l

            def share(x):
                return float((x[rows, j] == l).float().mean())

            kept = sum(float((x[rows, j] == own[rows, j]).float().mean()) for x in other) / PERMUTATIONS
            print(f"  {word:8s} {share(demo):6.2f} {share(own):10.2f} {sum(map(share, other)) / PERMUTATIONS:12.2f} {kept:11.2f}")


if __name__ == "__main__":
    from checkpoints_cli import run

    run(diagnose, __doc__)
