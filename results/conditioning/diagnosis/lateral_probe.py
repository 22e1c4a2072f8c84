"""Where a checkpoint keeps the dab's side: which latent axes carry it, and which the decoder reads.

For each checkpoint, over the training demonstrations (du: the dab's u minus the cube's u, px,
positive right of the cube, from the demonstration itself):
- the correlation of du with each axis' posterior mean, for the demonstrations labelled lateral
  (the lateral head learns from them) and for the others;
- the share of du's variance a linear fit explains from c0 alone, from the other seven axes, and from all 8;
  and of the cube's u (what the image code should carry, not c) from all 8 axes;
- the side (sign of du) read from the 8 standardised posterior means by leave-one-out 5 nearest neighbours
  (a nonlinear read-out: is the side in c at all?), and the side of each demonstration's reconstruction;
- the decoder's use of each axis: the `right` and `left` label Gaussians' means decoded in every training
  scene with that axis moved by +-1 aggregate-posterior std; the median change of du (px) per std.

    python results/conditioning/diagnosis/lateral_probe.py CKPT [CKPT ...] [--data weak-label-lfd]

SIMULATED data. Output of the committed run: lateral_probe.txt beside this file.
"""

from __future__ import annotations

import numpy as np
import torch

from weaklfd.evaluation import spatial_points
from weaklfd.metrics.segmentation import object_centroids


def knn_accuracy(x: np.ndarray, y: np.ndarray, k: int = 5) -> float:
    """Leave-one-out accuracy of the majority vote of the k nearest neighbours (Euclidean, standardised x)."""
    x = (x - x.mean(0)) / x.std(0)
    d = ((x[:, None] - x[None]) ** 2).sum(-1)
    np.fill_diagonal(d, np.inf)
    votes = y[np.argsort(d, axis=1)[:, :k]].mean(1)
    return float(((votes > 0.5) == y).mean())


def r2(x: np.ndarray, y: np.ndarray) -> float:
    """Share of y's variance explained by a least-squares affine fit on the columns of x."""
    a = np.column_stack([x, np.ones(len(x))])
    residual = y - a @ np.linalg.lstsq(a, y, rcond=None)[0]
    return 1.0 - residual.var() / y.var()


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    from checkpoints_cli import load  # beside this script
    from datamodules.datamodule import load_local

    m, s, lab, train = load(ckpt, data, "train")
    lateral = s.group_index("lateral")
    axis = m.hparams.group_axes[lateral]
    print(f"== {ckpt}")
    cube_u = np.stack([object_centroids(img, s.objects)[0] for img in train.raw_images])[:, 0]
    positions, _ = m.denormalize(train.trajectories)
    du = spatial_points(lab, positions).numpy()[:, 0] - cube_u
    _, mean, _ = m.encode(train.images, train.trajectories)
    mean = mean.numpy()
    rows = load_local(data, s.task, split="train").with_format("numpy")[:]
    labelled = rows["group"] == lateral  # the demonstrations whose weak label is lateral
    for name, sel in (("labelled lateral", labelled), ("other demos", ~labelled)):
        corr = [np.corrcoef(mean[sel, k], du[sel])[0, 1] for k in range(mean.shape[1])]
        print(f"  corr(du, c_k), {name:17s} (n={sel.sum():3d}): " + " ".join(f"c{k} {c:+.2f}" for k, c in enumerate(corr)))
    others = [k for k in range(mean.shape[1]) if k != axis]
    print(f"  R^2 of du: from c{axis} {r2(mean[:, [axis]], du):.2f}, from the other axes {r2(mean[:, others], du):.2f}, from all {r2(mean, du):.2f}")
    print(f"  R^2 of the cube's u from all 8 axes {r2(mean, cube_u):.2f} (the image code's job; the adversary asks for ~0)")
    right = du > 0
    recon, _ = m.denormalize(m.decode(torch.as_tensor(mean), m.image_encoder(train.images)))
    du_recon = spatial_points(lab, recon).numpy()[:, 0] - cube_u
    print(f"  side from c by 5-NN (leave one out) {knn_accuracy(mean, right):.2f}; the reconstructions' side right "
          f"{((du_recon > 0) == right).mean():.2f} (labelled lateral {((du_recon > 0) == right)[labelled].mean():.2f}, "
          f"others {((du_recon > 0) == right)[~labelled].mean():.2f})")
    std = mean.std(0)
    images = train.images
    _, first = np.unique(train.scene_ids, return_index=True)
    codes_i = m.image_encoder(images[first])
    for l, word in enumerate(s.groups[lateral].labels):
        base = m.gauss_means[lateral, l][None].expand(len(first), -1).clone()
        use = []
        for k in range(mean.shape[1]):
            moved = []
            for sign in (1.0, -1.0):
                z = base.clone()
                z[:, k] += sign * float(std[k])
                p, _ = m.denormalize(m.decode(z, codes_i))
                moved.append(spatial_points(lab, p).numpy()[:, 0])
            use.append(np.median((moved[0] - moved[1]) / 2.0))
        print(f"  decoder: d du / d c_k (px per std) at the `{word}` mean: " + " ".join(f"c{k} {u:+.1f}" for k, u in enumerate(use)))


if __name__ == "__main__":
    from checkpoints_cli import run  # beside this script

    run(diagnose, __doc__)
