"""Where the scene augmentation's effort cost could come from: for each checkpoint, what each
aligned axis of the posterior carries, and how far the posterior moves when a demonstration is
turned by data.pan_rotation's transform.

Printed per checkpoint, over the train and test demonstrations of ``--data``:
- the chance-corrected mutual information of each group's aligned axis with every group's true label
  (``aligned_information``, whose diagonal over the row sum is weaklfd's axis purity);
- for each axis, the mean absolute change of the posterior mean when every demonstration is turned
  by -/+ ``--angle`` rad (image and pan channel together, as in training), in units of that axis's
  std across the demonstrations. An augmentation the posterior is invariant to moves nothing.

    python results/conditioning/scene_augmentation/pan_leak.py CKPT [CKPT ...] --data weak-label-lfd

SIMULATED data.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
import torch

from datamodules.scene_transforms import PAN_CHANNEL, PanRotation
from weaklfd.checkpoint import load_module
from weaklfd.evaluation import load_demos, posterior_codes
from weaklfd.metrics.disentanglement import aligned_information
from weaklfd.robot.metadata import load_metadata


@torch.no_grad()
def turned_codes(module, demos, turn: PanRotation, angle: float, seed: int = 0) -> torch.Tensor:
    images, trajectories = [], []
    for raw, traj in zip(demos.raw_images, demos.trajectories):
        image, t, _ = turn.apply(torch.from_numpy(raw).permute(2, 0, 1), traj, torch.zeros(1, 2), angle)
        images.append(image.float() / 255.0)
        trajectories.append(t)
    turned = dataclasses.replace(demos, images=torch.stack(images), trajectories=torch.stack(trajectories))
    return posterior_codes(module, turned, seed)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ckpts", nargs="+")
    p.add_argument("--data", required=True)
    p.add_argument("--angle", type=float, default=0.1)
    args = p.parse_args()
    torch.set_num_threads(1)
    for ckpt in args.ckpts:
        module = load_module(ckpt)
        module.eval()
        schema = module.schema
        names = [g.name for g in schema.groups]
        axes = [g.axis for g in schema.groups]
        splits = [load_demos(args.data, schema, s, module.channel_min, module.channel_max) for s in ("train", "test")]
        codes = torch.cat([posterior_codes(module, d) for d in splits]).numpy()
        factors = np.concatenate([d.true_labels for d in splits])
        rows = aligned_information(codes, factors, axes)
        print(f"\n{ckpt}")
        print("MI (nats) of aligned axis x true label: " + " ".join(f"{n:>8}" for n in names) + " | purity")
        for k, name in enumerate(names):
            print(f"  c{axes[k]} ({name:>8})" + " " * 26 + " ".join(f"{v:8.3f}" for v in rows[k]) + f" | {rows[k, k] / max(rows[k].sum(), 1e-12):.2f}")
        span = float(module.channel_max[PAN_CHANNEL] - module.channel_min[PAN_CHANNEL])
        turn = PanRotation.from_metadata(load_metadata(args.data, schema.task), span, max_angle=abs(args.angle))
        std = codes.std(0)
        for angle in (-args.angle, args.angle):
            moved = torch.cat([turned_codes(module, d, turn, angle) for d in splits]).numpy()
            shift = np.abs(moved - codes).mean(0) / np.maximum(std, 1e-9)
            print(f"  turned {angle:+.2f} rad: mean |change| / std per axis: " + " ".join(f"c{a}={shift[a]:.2f}" for a in range(len(shift))))


if __name__ == "__main__":
    main()
