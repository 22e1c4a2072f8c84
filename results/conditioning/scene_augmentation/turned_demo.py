"""Draw one training demonstration turned by data.pan_rotation's transform: the warped image, with the
dab point of the turned joints (forward kinematics, projected by the dataset's camera) and the
turned landmark on it. If the transform is right, the dab sits beside the cube as in the original.

    python results/conditioning/scene_augmentation/turned_demo.py --data weak-label-lfd --index 0 --out turned.png

SIMULATED data.
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from datamodules.datamodule import WeakLabelDataModule  # noqa: E402
from datamodules.scene_transforms import PAN_CHANNEL, PanRotation, landmark_pixels  # noqa: E402
from weaklfd.robot.metadata import arm_from_metadata, camera_from_metadata, load_metadata  # noqa: E402

ANGLES = (-0.1, 0.0, 0.1)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True)
    p.add_argument("--index", type=int, default=0)
    p.add_argument("--out", required=True)
    args = p.parse_args()
    dm = WeakLabelDataModule(args.data, copies=1)
    dm.setup()
    meta = load_metadata(args.data, "dabbing")
    camera, arm = camera_from_metadata(meta), arm_from_metadata(meta)
    span = float(dm.normalizer.maximum[PAN_CHANNEL] - dm.normalizer.minimum[PAN_CHANNEL])
    turn = PanRotation.from_metadata(meta, span, max_angle=max(abs(a) for a in ANGLES))
    ds, k = dm.train_set, args.index
    label = [dm.schema.groups[j].labels[int(y)] for j, y in enumerate(ds.labels[k]) if y >= 0][0]
    fig, axes = plt.subplots(1, len(ANGLES), figsize=(3.2 * len(ANGLES), 3.6))
    for ax, angle in zip(axes, ANGLES):
        image, traj, landmarks = turn.apply(ds.images[k], ds.trajectories[k], ds.landmarks[k], angle)
        tool = arm.tool_position(dm.denormalize(traj)[0].double())  # (T, 3)
        uv, _ = camera.project(tool)
        dab = int(tool[:, 2].argmin())
        cube = landmark_pixels(landmarks[:1], image.shape[2], image.shape[1])[0]
        ax.imshow(image.permute(1, 2, 0).numpy())
        ax.plot(uv[:, 0], uv[:, 1], color="white", lw=0.8, label="tool path")
        ax.scatter([uv[dab, 0]], [uv[dab, 1]], color="yellow", edgecolor="black", s=40, zorder=3, label="dab")
        ax.scatter([cube[0]], [cube[1]], marker="+", color="cyan", s=60, zorder=3, label="cube landmark")
        ax.set_title(f"pan turned {angle:+.2f} rad", fontsize=9)
        ax.axis("off")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(f"SIMULATED training demonstration {k} ({label}), turned about the shoulder-pan axis", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
