"""Does a generated trajectory follow the object when the scene changes?

For one fixed specification, a model that reads the scene moves its dab point (pouring: its pour
point) with the object from one test scene to the next; a model whose image code is constant puts
it in the same place everywhere. Two numbers per specification, over the scenes:

- ``corr``: Pearson correlation between the generated point and the object's pixel position, per
  image coordinate (u and v), averaged; 0 where either does not vary (nothing follows);
- ``offset_error``: distance, in normalised image coordinates (u / W, v / H), between the generated
  offset from the object and the offset the demonstrations of that label show (its expected side).
"""

from __future__ import annotations

import numpy as np


def pearson(x: np.ndarray, y: np.ndarray, eps: float = 1e-9) -> float:
    """Correlation of two (S,) series; 0 where either is constant (to within ``eps``)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    dx, dy = x - x.mean(), y - y.mean()
    sx, sy = np.sqrt((dx**2).sum()), np.sqrt((dy**2).sum())
    if sx < eps or sy < eps:
        return 0.0
    return float((dx * dy).sum() / (sx * sy))


def scene_following(points: np.ndarray, landmarks: np.ndarray, expected_offset: np.ndarray, size: tuple[float, float]) -> dict:
    """Scene-following of one specification.

    Args:
        points: (S, 2) the mean generated point (u, v) px in each of S scenes.
        landmarks: (S, 2) the object's pixel position in each scene.
        expected_offset: (2,) px, the mean point-minus-object offset of the label's demonstrations.
        size: image (width, height) px.

    Returns:
        ``corr``, ``corr_u``, ``corr_v`` and ``offset_error`` (see the module docstring).

    Example:
        >>> cube = np.array([[40.0, 60.0], [70.0, 65.0], [55.0, 80.0]])
        >>> r = scene_following(cube + [-8.0, 0.0], cube, np.array([-8.0, 0.0]), (128, 128))
        >>> round(r["corr"], 3), round(r["offset_error"], 3)
        (1.0, 0.0)
        >>> scene_following(np.full((3, 2), 50.0), cube, np.array([-8.0, 0.0]), (128, 128))["corr"]
        0.0
    """
    points, landmarks = np.asarray(points, dtype=np.float64), np.asarray(landmarks, dtype=np.float64)
    if points.shape != landmarks.shape or points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"points {points.shape} and landmarks {landmarks.shape} should both be (S, 2)")
    corr_u, corr_v = pearson(points[:, 0], landmarks[:, 0]), pearson(points[:, 1], landmarks[:, 1])
    offset = (points - landmarks - np.asarray(expected_offset, dtype=np.float64)) / np.asarray(size, dtype=np.float64)
    return {
        "corr": (corr_u + corr_v) / 2, "corr_u": corr_u, "corr_v": corr_v,
        "offset_error": float(np.linalg.norm(offset, axis=1).mean()),
    }
