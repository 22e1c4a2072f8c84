"""Where a generated trajectory's spatial point lies: the dab or the pour point in the image, and its landmark.

Shared by :mod:`weaklfd.evaluation` (the test scenes) and :mod:`weaklfd.metrics.workspace` (the workspace grid).
"""

from __future__ import annotations

import numpy as np
import torch

from weaklfd.metrics import heuristics as h
from weaklfd.schema import TaskSchema

SPATIAL = "spatial"  # the modality of the groups judged against a landmark


def spatial_points(labeler, positions: torch.Tensor) -> torch.Tensor:
    """(B, T, 7) rad -> (B, 2) px: the trajectory's spatial point (dabbing: the dab, the tool's
    lowest point; pouring: the pour point, :func:`~weaklfd.metrics.heuristics.held_pour`, dropped to the rim height)."""
    q = positions.detach().cpu().double()
    cam = labeler.camera
    if labeler.schema.task == "dabbing":
        return h.dab_pixels(q, labeler.arm, cam)
    point = h.pour_at(q, labeler.arm, labeler.thresholds)[:, :3, 3].clone()
    point[:, 2] = labeler.rim_z
    return cam.project(point)[0]


def landmark_error(labeler, positions: torch.Tensor, landmarks: torch.Tensor, target: int) -> torch.Tensor:
    """(B, T, 7) rad -> (B,) distance in normalised image coordinates (u / W, v / H) from the
    trajectory's spatial point (:func:`spatial_points`) to the landmark ``target`` (dabbing: the
    cube; pouring: the cup)."""
    cam = labeler.camera
    size = torch.tensor([cam.width, cam.height], dtype=torch.float64)
    return ((spatial_points(labeler, positions) - landmarks[target].double()) / size).norm(dim=-1)


def landmark_of(schema: TaskSchema, label: int) -> int:
    """The landmark a spatial label is judged against: dabbing's one cube; pouring's conditioned-on cup."""
    return 0 if len(schema.objects) == 1 else label


def _seed(*key: int) -> int:
    return int(np.random.SeedSequence([abs(int(k)) for k in key]).generate_state(1)[0])
