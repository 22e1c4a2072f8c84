"""The force a ``scene_to_efforts: physics`` decoder gives, and how the heuristics judge it.

For each checkpoint (a physics decoder: its channels 7-9 are the tool's force, 20 N per unit):
- over the training demonstrations, by the simulator's hidden force intent: the decoded peak |f| of the
  reconstructions from the posterior mean (own scene);
- the same by force x duration x speed intent, with the share of reconstructions judged hard;
- generated `hard`, `hard short slow` and `hard long fast` in the 5 held-out scenes (200 draws each,
  ``product`` and ``paper`` samplers): the decoded peak |f|, the shares judged hard / long / fast, and
  the share judged hard by decoded peak force (below 30, 30-35, 35-40, above 40 N).

    python results/conditioning/diagnosis/physics_force.py CKPT [CKPT ...] [--data weak-label-lfd]

A diagnosis, not part of the package. SIMULATED data.
"""

from __future__ import annotations

import itertools

import torch

from checkpoints_cli import load, run  # beside this script
from weaklfd.metrics.heuristics import duration_class, force_class, speed_class
from weaklfd.nn.physics import FORCE_CHANNELS
from weaklfd.schema import N_JOINTS

FORCE = slice(N_JOINTS, N_JOINTS + FORCE_CHANNELS)
BINS = ((0, 30), (30, 35), (35, 40), (40, 1000))


def peak_force(module, c: torch.Tensor, i: torch.Tensor) -> torch.Tensor:
    """(N,) peak |f| (N) over time of the decoder's force channels for codes c in scenes i."""
    with torch.no_grad():
        out = module.decoder(torch.cat([c, i], dim=-1))
    return (out[..., FORCE] * module._physics.force_scale).norm(dim=-1).amax(1)


def diagnose(ckpt: str, data: str) -> None:
    m, schema, _, train, test = load(ckpt, data, "train", "test")
    if not m.hparams.scene_to_efforts.startswith("physics"):
        print(f"{ckpt}: not a physics decoder (scene_to_efforts {m.hparams.scene_to_efforts})")
        return
    print(ckpt)
    with torch.no_grad():
        i, mean, _ = m.encode(train.images, train.trajectories)
        recon = m.decode(mean, i)
    peak, y = peak_force(m, mean, i), torch.from_numpy(train.true_labels)
    names = [g.name for g in schema.groups]
    f, d, s = names.index("force"), names.index("duration"), names.index("speed")
    for k, label in enumerate(schema.groups[f].labels):
        sel = y[:, f] == k
        print(f"  training, intended {label}: n={int(sel.sum())}, decoded peak |f| {peak[sel].mean():.1f} ({peak[sel].std():.1f}) N")
    for a, b, e in itertools.product((0, 1), repeat=3):
        sel = (y[:, f] == a) & (y[:, d] == b) & (y[:, s] == e)
        name = " ".join(schema.groups[g].labels[v] for g, v in ((f, a), (d, b), (s, e)))
        hard = force_class(recon[sel][..., N_JOINTS:]).float().mean()
        print(f"  training, intended {name:<16} n={int(sel.sum()):>2}: decoded peak |f| {peak[sel].mean():.1f} N, reconstructions judged hard {hard:.2f}")
    scenes = sorted(set(test.scene_ids.tolist()))
    specs = {"hard": {f: 1}, "hard short slow": {f: 1, d: 0, s: 0}, "hard long fast": {f: 1, d: 1, s: 1}}
    for sampler, (name, spec) in itertools.product(("product", "paper"), specs.items()):
        peaks, judged = [], []
        for scene in scenes:
            image = test.images[int((test.scene_ids == scene).nonzero()[0][0])]
            g = m.generate(image, spec, n=200, seed=0, sampler=sampler)
            with torch.no_grad():
                code = m.image_encoder(image[None]).expand(len(g["c"]), -1)
            peaks.append(peak_force(m, g["c"], code))
            e = g["normalized"][..., N_JOINTS:]
            judged.append(torch.stack([force_class(e), duration_class(e), speed_class(e)], dim=1))
        p, j = torch.cat(peaks), torch.cat(judged).float()
        by_bin = ", ".join(f"{lo}-{hi if hi < 1000 else ''} N {j[(p >= lo) & (p < hi), 0].mean():.2f} (n={int(((p >= lo) & (p < hi)).sum())})" for lo, hi in BINS)
        print(f"  {sampler:<7} {name:<15}: peak |f| median {p.median():.1f} N; judged hard {j[:, 0].mean():.2f}, long {j[:, 1].mean():.2f}, "
              f"fast {j[:, 2].mean():.2f}; judged hard by peak |f|: {by_bin}")


if __name__ == "__main__":
    run(diagnose, __doc__)
