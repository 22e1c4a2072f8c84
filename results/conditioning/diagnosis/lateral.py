"""Why `right` fails: where a checkpoint puts the dab, left or right of the cube, and why.

For each checkpoint, in pixels of the dab's u minus the cube's u (positive: right of the cube):
- the generated dabs of `left` and `right` (Algorithm 1, 200 per held-out scene);
- each label Gaussian's mean decoded on every training scene and every held-out scene;
- the training demonstrations and their reconstructions from the posterior mean, by true label;
- the posterior mean of the lateral axis c0 by true label, and the label Gaussians along c0.

    python results/conditioning/diagnosis/lateral.py CKPT [CKPT ...] [--data weak-label-lfd]

SIMULATED data. Output of the committed run: lateral.txt beside this file.
"""

from __future__ import annotations

import numpy as np
import torch

from weaklfd.checkpoint import load_module
from weaklfd.evaluation import held_out_scenes, load_demos, make_labeler, spatial_points
from weaklfd.metrics.segmentation import object_centroids


def offsets(module, labeler, images, trajectories_or_codes, cube_u, decode: bool) -> np.ndarray:
    """du (px) of the spatial point of decoded codes (decode=True) or of given trajectories."""
    x = module.decode(trajectories_or_codes, module.image_encoder(images)) if decode else trajectories_or_codes
    positions, _ = module.denormalize(x)
    return spatial_points(labeler, positions).numpy()[:, 0] - cube_u


def line(name: str, du: np.ndarray) -> str:
    return f"  {name:48s} du median {np.median(du):+6.1f} px, share right of the cube {np.mean(du >= 0):.2f} (n={len(du)})"


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m = load_module(ckpt)
    m.eval()
    s, lab = m.schema, make_labeler(m)
    lateral = s.group_index("lateral")
    axis = m.hparams.group_axes[lateral]
    print(f"== {ckpt}")
    test, train = (load_demos(data, s, split, m.channel_min, m.channel_max) for split in ("test", "train"))
    scenes = held_out_scenes(test, s)
    for l, word in enumerate(s.groups[lateral].labels):
        du = np.concatenate([
            spatial_points(lab, m.generate(sc.image, {lateral: l}, 200, seed=k)["positions"]).numpy()[:, 0] - float(sc.landmarks[0, 0])
            for k, sc in enumerate(scenes)
        ])
        print(line(f"generated `{word}`, held-out scenes", du))
    for split, d in (("training", train), ("held-out", test)):
        _, first = np.unique(d.scene_ids, return_index=True)
        cube_u = np.stack([object_centroids(d.raw_images[k], s.objects)[0] for k in first])[:, 0]
        for l, word in enumerate(s.groups[lateral].labels):
            z = m.gauss_means[lateral, l][None].expand(len(first), -1)
            print(line(f"`{word}` Gaussian mean decoded, {split} scenes", offsets(m, lab, d.images[first], z, cube_u, True)))
    cube_u = np.stack([object_centroids(img, s.objects)[0] for img in train.raw_images])[:, 0]
    _, mean, _ = m.encode(train.images, train.trajectories)
    demo = offsets(m, lab, None, train.trajectories, cube_u, False)
    recon = offsets(m, lab, train.images, mean, cube_u, True)
    for l, word in enumerate(s.groups[lateral].labels):
        rows = train.true_labels[:, lateral] == l
        print(line(f"training demos, true `{word}`", demo[rows]))
        print(line("their reconstructions (posterior mean)", recon[rows]))
        print(f"  {'posterior c' + str(axis) + ', true `' + word + '`':48s} mean {float(mean[rows, axis].mean()):+.2f}, std {float(mean[rows, axis].std()):.2f}; "
              f"label Gaussian mean {float(m.gauss_means[lateral, l, axis]):+.2f}, std {float(m.gauss_covariances[lateral, l, axis, axis].sqrt()):.2f}")


if __name__ == "__main__":
    from checkpoints_cli import run  # beside this script

    run(diagnose, __doc__)
