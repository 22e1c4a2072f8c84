"""Where a force, duration or speed label is lost: in the decoder or in the label's Gaussian.

For each checkpoint and each label of the composed groups (force, duration, speed), the share of
trajectories the heuristics judge as that label, for:
- the training demonstrations intended as it (the demonstrators' own agreement);
- their reconstructions from the posterior mean (what the decoder can reproduce);
- the label Gaussian's mean decoded on every training scene (the label's typical code);
- 200 trajectories per held-out scene generated from the label (Algorithm 1, as the evaluation).

    python results/conditioning/diagnosis/effort_groups.py CKPT [CKPT ...] [--data weak-label-lfd]

SIMULATED data.
"""

from __future__ import annotations

import torch

from checkpoints_cli import judged  # beside this script
from weaklfd.checkpoint import load_module
from weaklfd.evaluation import held_out_scenes, load_demos, make_labeler
from weaklfd.schema import COMPOSED_GROUPS


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m = load_module(ckpt)
    m.eval()
    s, lab = m.schema, make_labeler(m)
    test, train = (load_demos(data, s, split, m.channel_min, m.channel_max) for split in ("test", "train"))
    scenes = held_out_scenes(test, s)
    landmarks = torch.zeros(len(train.images), len(s.objects), 2)  # the effort heuristics do not look at them
    _, mean, _ = m.encode(train.images, train.trajectories)
    demo = judged(m, lab, train.trajectories, landmarks)
    recon = judged(m, lab, m.decode(mean, m.image_encoder(train.images)), landmarks)
    print(f"== {ckpt}")
    print(f"  {'label':8s} {'demos':>7s} {'recon.':>7s} {'Gaussian mean':>14s} {'generated':>10s}   (share judged as the label)")
    for name in COMPOSED_GROUPS[s.task]:
        j = s.group_index(name)
        for l, word in enumerate(s.groups[j].labels):
            rows = torch.from_numpy(train.true_labels[:, j] == l)
            z = m.gauss_means[j, l][None].expand(len(train.images), -1)
            typical = judged(m, lab, m.decode(z, m.image_encoder(train.images)), landmarks)[:, j] == l
            gen = torch.cat([
                lab(out["positions"].double(), out["efforts"], sc.landmarks[None].expand(200, -1, -1))[:, j] == l
                for k, sc in enumerate(scenes) for out in [m.generate(sc.image, {j: l}, 200, seed=k)]
            ])
            print(f"  {word:8s} {float((demo[rows, j] == l).float().mean()):7.3f} {float((recon[rows, j] == l).float().mean()):7.3f} "
                  f"{float(typical.float().mean()):14.3f} {float(gen.float().mean()):10.3f}")


if __name__ == "__main__":
    from checkpoints_cli import run  # beside this script

    run(diagnose, __doc__)
