"""Scene following on FRESH simulated scenes: does the generated dab follow a cube the model never saw?

The evaluation's scene-following correlation uses the 5 held-out test scenes, and a correlation over
5 points is noisy. Here the simulator draws ``--scenes`` new cube placements (the build's scene
sampler, its own random stream, the arm drawn at the first frame of the first test demonstration),
renders them, and for every spatial label generates ``--num`` trajectories per scene with the same
latent draws in every scene (so only the image differs). Per model and label it prints the Pearson
correlation of the mean dab pixel with the cube's pixel, along u (columns: left/right) and v (rows:
front/behind), the offset error against the label's expected offset (the training demonstrations'
mean, normalised image units as in ``weaklfd evaluate``), and how many dabs the heuristics judge as
the label. It draws cube against dab pixel for each model to ``--figure``.

    python results/conditioning/scene_augmentation/fresh_scenes.py --data weak-label-lfd \\
        --model NAME=CKPT[,CKPT...] [--model ...] [--scenes 30] [--num 50] [--figure out.png]

SIMULATED data.
"""

from __future__ import annotations

import argparse
import dataclasses

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from weaklfd.checkpoint import load_module  # noqa: E402
from weaklfd.evaluation import expected_offsets, load_demos, make_labeler, spatial_points  # noqa: E402
from weaklfd.metrics.scene_following import pearson  # noqa: E402
from weaklfd.metrics.segmentation import object_centroids  # noqa: E402
from weaklfd.robot.kinematics import PR2Arm  # noqa: E402
from weaklfd.robot.metadata import camera_from_metadata, load_metadata  # noqa: E402
from weaklfd.schema import task_schema  # noqa: E402
from weaklfd.sim.demonstrations import _sample_scene  # noqa: E402
from weaklfd.sim.scene import ARM_FRAMES, arm_capsules, render  # noqa: E402

SPATIAL = ("left", "right", "front", "behind")
STREAM = 20261218  # the fresh scenes' seed: not the build's


def fresh_scenes(data: str, n: int) -> list[tuple[torch.Tensor, np.ndarray, np.ndarray]]:
    """n new dabbing scenes: (image (3, H, W) in [0, 1], raw (H, W, 3) uint8, cube pixel (2,))."""
    meta = load_metadata(data, "dabbing")
    camera, arm = camera_from_metadata(meta), PR2Arm(torso_height=float(meta["torso_lift_m"]))
    from datamodules.datamodule import load_local

    first = load_local(data, "dabbing")["test"][0]
    start = torch.tensor(first["joint_positions"][0], dtype=torch.float64)  # the first test demonstration's first frame
    capsules = arm_capsules({k: v.numpy() for k, v in arm.frame_poses(start, ARM_FRAMES).items()})
    out = []
    for k, rng in enumerate(np.random.SeedSequence(STREAM).spawn(n)):
        scene = dataclasses.replace(_sample_scene("dabbing", np.random.default_rng(rng), camera, arm), arm=capsules)
        raw = render(scene, camera, np.random.default_rng([STREAM, k]))
        out.append((torch.from_numpy(raw).permute(2, 0, 1).float() / 255.0, raw, object_centroids(raw, task_schema("dabbing").objects)[0]))
    return out


@torch.no_grad()
def follow(ckpt: str, data: str, scenes, num: int) -> dict:
    module = load_module(ckpt)
    module.eval()
    labeler, schema = make_labeler(module), module.schema
    train = load_demos(data, schema, "train", module.channel_min, module.channel_max)
    expected = expected_offsets(module, labeler, train)
    size = np.array([labeler.camera.width, labeler.camera.height], dtype=float)
    cubes = np.stack([c for _, _, c in scenes])  # (S, 2) px
    out = {}
    for name in SPATIAL:
        group = schema.group_of(name)
        j, l = schema.group_index(group.name), group.labels.index(name)
        points, hits = [], []
        for image, raw, cube in scenes:
            gen = module.generate(image, {j: l}, num, seed=7)
            points.append(spatial_points(labeler, gen["positions"]).mean(0).numpy())
            landmarks = torch.from_numpy(cube[None, None]).expand(num, 1, 2)
            pred = labeler(gen["positions"].double(), gen["efforts"], landmarks)
            hits.append(float((pred[:, j] == l).float().mean()))
        points = np.stack(points)
        error = np.linalg.norm((points - cubes - expected[(j, l)]) / size, axis=1).mean()
        out[name] = {"corr_u": pearson(points[:, 0], cubes[:, 0]), "corr_v": pearson(points[:, 1], cubes[:, 1]),
                     "offset_error": float(error), "acc": float(np.mean(hits)), "points": points}
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True)
    p.add_argument("--model", action="append", required=True, help="NAME=CKPT[,CKPT...]")
    p.add_argument("--scenes", type=int, default=30)
    p.add_argument("--num", type=int, default=50)
    p.add_argument("--figure")
    args = p.parse_args()
    torch.set_num_threads(1)
    scenes = fresh_scenes(args.data, args.scenes)
    cubes = np.stack([c for _, _, c in scenes])
    print(f"{len(scenes)} fresh scenes, {args.num} draws per scene and label; mean over the model's checkpoints (std)")
    print("model | label | corr u | corr v | offset error | judged the label")
    models = {}
    for spec in args.model:
        name, ckpts = spec.split("=", 1)
        runs = [follow(c, args.data, scenes, args.num) for c in ckpts.split(",")]
        models[name] = runs
        for label in SPATIAL:
            cell = {k: (np.mean([r[label][k] for r in runs]), np.std([r[label][k] for r in runs])) for k in ("corr_u", "corr_v", "offset_error", "acc")}
            print(f"{name} | {label} | " + " | ".join(f"{m:.3f} ({s:.3f})" for m, s in cell.values()), flush=True)
        means = {k: np.mean([r[label][k] for r in runs for label in SPATIAL]) for k in ("corr_u", "corr_v", "offset_error", "acc")}
        print(f"{name} | mean of 4 | " + " | ".join(f"{v:.3f}" for v in means.values()), flush=True)
    if args.figure:
        fig, axes = plt.subplots(len(models), 2, figsize=(8, 3.6 * len(models)), squeeze=False)
        for row, (name, runs) in enumerate(models.items()):
            pts = runs[0]
            for col, (labels, axis, word) in enumerate(((("left", "right"), 0, "u (column)"), (("front", "behind"), 1, "v (row)"))):
                ax = axes[row, col]
                for label, color in zip(labels, ("tab:blue", "tab:orange")):
                    ax.scatter(cubes[:, axis], pts[label]["points"][:, axis], s=12, color=color,
                               label=f"{label}: corr {pts[label]['corr_' + 'uv'[axis]]:.2f}")
                lo, hi = cubes[:, axis].min(), cubes[:, axis].max()
                ax.plot([lo, hi], [lo, hi], color="grey", lw=0.8, ls="--")
                ax.set_xlabel(f"cube {word}, px")
                ax.set_ylabel(f"generated dab {word}, px")
                ax.set_title(f"{name} (first checkpoint)", fontsize=9)
                ax.legend(fontsize=8)
        fig.suptitle(f"SIMULATED: generated dab against the cube, {len(scenes)} fresh scenes", fontsize=10)
        fig.tight_layout()
        fig.savefig(args.figure, dpi=110)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
