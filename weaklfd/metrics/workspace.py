"""Does a generated trajectory land on the asked side of the object everywhere in the workspace?

The paper's accuracy is measured on a few held-out scenes; :func:`workspace_scores` measures it on
the grid of :mod:`weaklfd.sim.workspace`, which spans the whole workspace. For every label of every
spatial group and every scene, ``num`` trajectories are generated from that single label
(Algorithm 1) and judged by the heuristics against the landmarks segmented from the scene's image,
as the evaluation judges its test scenes:

- ``acc_mean`` / ``acc_std`` (ddof 0) / ``acc_per_scene``: the share judged as the asked label, per
  scene; ``worst_scene`` and ``worst_scene_id``: the lowest share and its scene (the first on ties);
- ``share_on_side``: that share pooled over every draw of every scene;
- ``slope`` (u and v): the least-squares slope, across the scenes, of the mean generated point
  (dabbing: the dab; pouring: the pour point at rim height) against the pixel position of the label's
  landmark: 1 where the point follows the object, 0 where it ignores it; NaN with fewer than two
  distinct landmark positions. ``slope`` is the mean over the labels, ``slope_per_label`` each one.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch


def slope(landmarks: np.ndarray, points: np.ndarray, eps: float = 1e-9) -> float:
    """Least-squares slope of (S,) ``points`` against (S,) ``landmarks``; NaN if the landmarks are constant.

    Example:
        >>> round(slope(np.array([10.0, 20.0, 40.0]), np.array([15.0, 25.0, 45.0])), 6)
        1.0
        >>> slope(np.array([10.0, 20.0, 40.0]), np.full(3, 7.0))
        0.0
    """
    x, y = np.asarray(landmarks, dtype=np.float64), np.asarray(points, dtype=np.float64)
    dx = x - x.mean()
    var = float((dx**2).sum())
    return float((dx * (y - y.mean())).sum() / var) if var > eps else float("nan")


def _label_summary(hits: list[np.ndarray], scene_ids: list[int]) -> dict:
    """The accuracy entries of one label from its per-scene (num,) bool hits."""
    accs = [float(h.mean()) for h in hits]
    worst = int(np.argmin(accs))
    return {
        "acc_mean": float(np.mean(accs)), "acc_std": float(np.std(accs)),
        "share_on_side": float(np.concatenate(hits).mean()),
        "worst_scene": accs[worst], "worst_scene_id": scene_ids[worst],
        "acc_per_scene": accs,
    }


@torch.no_grad()
def workspace_scores(
    module, labeler, scenes: list, num: int, seed: int, progress: Callable[[int], None] | None = None, **draws
) -> dict:
    """Single-label accuracy and scene following of every spatial label over the workspace scenes.

    Args:
        module: the network (``WeakLabelModel.from_pretrained(path).net``): ``schema`` and ``generate``.
        labeler: ``labeler(positions, efforts, landmarks) -> (num, G)`` heuristic labels
            (:func:`weaklfd.evaluation.make_labeler`).
        scenes: :class:`weaklfd.sim.workspace.WorkspaceScene` of the model's task.
        num: trajectories per scene and label.
        seed: seed of every latent draw; scene k (its place in ``scenes``), group j, label l draw
            with ``_seed(seed, 900001, k, j, l)``.
        progress: called with ``num`` after every generated batch.
        draws: ``spread``, ``emphasis`` (and ``sampler``) of ``module.generate``.

    Returns:
        ``scenes``, ``scene_ids``, ``num``, ``spatial`` {label: accuracy entries}, ``slope`` {u, v} and
        ``slope_per_label`` {label: {u, v}} (see the module docstring).

    Raises:
        EvaluationError: a non-positive ``num``, a negative ``seed``, no scenes, or scenes of another task.
    """
    from weaklfd.errors import EvaluationError
    from weaklfd.metrics.points import SPATIAL, _seed, landmark_of, spatial_points
    from weaklfd.metrics.segmentation import object_centroids

    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise EvaluationError(f"num must be a positive integer, got {num!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise EvaluationError(f"seed must be a non-negative integer, got {seed!r}")
    schema = module.schema
    if not scenes:
        raise EvaluationError("no workspace scenes to score")
    if any(len(s.objects_xyz) != len(schema.objects) for s in scenes):
        raise EvaluationError(f"the scenes are not {schema.task} scenes: each should hold {', '.join(schema.objects)}")
    scene_ids = [int(s.scene_id) for s in scenes]
    images = [torch.tensor(s.image).permute(2, 0, 1).float() / 255.0 for s in scenes]  # (3, H, W)
    landmarks = [torch.from_numpy(object_centroids(s.image, schema.objects)) for s in scenes]  # (n_objects, 2) px
    spatial, slopes = {}, {}
    for j, group in enumerate(schema.groups):
        if group.modality != SPATIAL:
            continue
        for l, word in enumerate(group.labels):
            hits, points = [], []
            for k, (image, marks) in enumerate(zip(images, landmarks)):
                gen = module.generate(image, {j: l}, num, seed=_seed(seed, 900001, k, j, l), **draws)
                pred = labeler(gen["positions"].double(), gen["efforts"], marks[None].expand(num, -1, -1))  # (num, G)
                hits.append((torch.as_tensor(pred)[:, j] == l).numpy())
                points.append(spatial_points(labeler, gen["positions"]).double().mean(0).numpy())  # (2,) px
                if progress:
                    progress(num)
            spatial[word] = _label_summary(hits, scene_ids)
            target = np.stack([m[landmark_of(schema, l)].double().numpy() for m in landmarks])  # (S, 2)
            points = np.stack(points)  # (S, 2)
            slopes[word] = {axis: slope(target[:, i], points[:, i]) for i, axis in enumerate("uv")}
    return {
        "scenes": len(scenes), "scene_ids": scene_ids, "num": num,
        "spatial": spatial,
        "slope": {axis: float(np.mean([s[axis] for s in slopes.values()])) for axis in "uv"},
        "slope_per_label": slopes,
    }
