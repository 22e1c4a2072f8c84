"""Loss terms on reconstructions and scene codes, beyond the paper's MSE, KL and CE (each off by default).

Used by :mod:`weaklfd.losses`; shapes: B batch, T time, C channels, O objects.
"""

from __future__ import annotations

import torch

from weaklfd.metrics.heuristics import held_stretch, pour_pose


def scene_loss(predicted: torch.Tensor, landmarks: torch.Tensor) -> torch.Tensor:
    """Squared error of (B, 2 * O) predicted object positions against (B, O, 2) segmented ones,
    summed over coordinates and averaged over the objects that were found (0 if none)."""
    target = landmarks.reshape(len(landmarks), -1)  # (B, 2 * O), NaN where an object was not found
    found = torch.isfinite(target)
    err = torch.where(found, predicted - torch.nan_to_num(target), torch.zeros_like(predicted)).pow(2)
    return err.sum() / (found.sum() / 2).clamp(min=1)


def extremes_loss(recon: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Squared error of the (B, T, C) reconstructions' per-channel maximum and minimum over time,
    summed over channels and both extremes, averaged over the batch."""
    err = (recon.amax(dim=1) - target.amax(dim=1)).pow(2) + (recon.amin(dim=1) - target.amin(dim=1)).pow(2)
    return err.sum(-1).mean()


def soft_extreme_times(x: torch.Tensor, temperature: float = 0.02) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, T, C) -> the (B, C) times of each channel's maximum and minimum as fractions of T, each the
    mean time under a softmax over time of the values / ``temperature`` (differentiable argmax/argmin)."""
    t = torch.linspace(0.0, 1.0, x.shape[1], device=x.device, dtype=x.dtype)[None, :, None]
    t_max = (torch.softmax(x / temperature, dim=1) * t).sum(1)
    t_min = (torch.softmax(-x / temperature, dim=1) * t).sum(1)
    return t_max, t_min


def timing_loss(recon: torch.Tensor, target: torch.Tensor, temperature: float = 0.02) -> torch.Tensor:
    """Squared error of the (B, T, C) reconstructions' per-channel peak and dip times
    (:func:`soft_extreme_times`, the target's held fixed), summed over channels and both, averaged over the batch."""
    r_max, r_min = soft_extreme_times(recon, temperature)
    with torch.no_grad():
        t_max, t_min = soft_extreme_times(target, temperature)
    return ((r_max - t_max).pow(2) + (r_min - t_min).pow(2)).sum(-1).mean()


def soft_held_fraction(signals: torch.Tensor, band: float = 0.2, temperature: float = 0.02) -> torch.Tensor:
    """(B, T, P) press signals -> (B, P) the fraction of steps within ``band`` of each signal's maximum, each step
    counted by a sigmoid of its distance inside the band / ``temperature`` (the duration heuristic's count, smooth)."""
    inside = torch.sigmoid((signals - (signals.amax(dim=1, keepdim=True) - band)) / temperature)
    return inside.mean(dim=1)


def dab_landmarks(positions: torch.Tensor, arm, camera, search=None) -> torch.Tensor:
    """(B, T, 7) joint positions (rad) -> (B, 2) the dab, the tool's lowest point, in the image in the
    landmarks' units ([-1, 1], -1 the first pixel and 1 the last), differentiable in the positions of the
    lowest step (found without gradient). ``arm``: a :class:`~weaklfd.robot.kinematics.PR2Arm`;
    ``camera``: a :class:`~weaklfd.robot.camera.Kinect2Camera`; ``search``: forward kinematics of the same
    arm that finds the lowest step (a :class:`~weaklfd.robot.fast_fk.SerialArmKinematics` is ~8x faster
    than the arm's own over B x T poses); None: the arm's.

    Example:
        >>> from weaklfd.robot.camera import Kinect2Camera
        >>> from weaklfd.robot.kinematics import PR2Arm
        >>> q = torch.zeros(2, 5, 7, requires_grad=True)
        >>> uv = dab_landmarks(q, PR2Arm(dtype=torch.float32), Kinect2Camera())
        >>> tuple(uv.shape), uv.requires_grad
        ((2, 2), True)
    """
    with torch.no_grad():
        lowest = (search or arm).tool_position(positions.detach())[..., 2].argmin(dim=1)  # (B,)
    uv, _ = camera.project(arm.tool_position(positions[torch.arange(len(positions)), lowest]))
    size = torch.tensor([camera.width - 1.0, camera.height - 1.0], dtype=uv.dtype)
    return (uv / size * 2 - 1).to(positions.dtype)


def pour_stretch(positions: torch.Tensor, arm) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, T, 7) joint positions (rad) -> the pour's stretch (:func:`~weaklfd.metrics.heuristics.held_stretch`), found
    without gradient: (B,) its least and (B,) its most tilted step."""
    with torch.no_grad():
        return held_stretch(pour_pose(positions.detach(), arm)[1])


def pour_landmarks(positions: torch.Tensor, arm, camera, rim_z: float, search=None, stretch=None) -> torch.Tensor:
    """(B, T, 7) joint positions (rad) -> (B, 2) the pour point, as the cup heuristic finds it (the tool in the
    pour, :func:`~weaklfd.metrics.heuristics.held_pour`, dropped onto the rim height ``rim_z``), in the image in the
    landmarks' units ([-1, 1]); differentiable in the positions of that step (found without gradient). Arguments
    as :func:`dab_landmarks`'s; ``stretch``: :func:`pour_stretch` of these positions, where it was found already."""
    _, at = pour_stretch(positions, search or arm) if stretch is None else stretch
    point = arm.tool_position(positions[torch.arange(len(positions)), at])
    point = torch.cat([point[:, :2], torch.full_like(point[:, 2:], rim_z)], dim=1)
    uv, _ = camera.project(point)
    size = torch.tensor([camera.width - 1.0, camera.height - 1.0], dtype=uv.dtype)
    return (uv / size * 2 - 1).to(positions.dtype)


def pour_manner(positions: torch.Tensor, arm, search=None, stretch=None) -> torch.Tensor:
    """(B, T, 7) joint positions (rad) -> (B, 3) what the side and amount heuristics read in the pour
    (:func:`~weaklfd.metrics.heuristics.held_pour`): the held tilt (rad; the tilt at the least tilted step of the
    held stretch) and the gripper's (tool x axis) |x| and |y| in base_link at the pour's step, as a unit vector in
    the table plane; differentiable in the positions of those steps (found without gradient). Arguments as
    :func:`pour_landmarks`'s."""
    weakest, at = pour_stretch(positions, search or arm) if stretch is None else stretch
    rows = torch.arange(len(positions))
    tilt = torch.arccos(arm.tool_pose(positions[rows, weakest])[:, 2, 2].clamp(-1.0 + 1e-6, 1.0 - 1e-6))
    pose = arm.tool_pose(positions[rows, at])  # (B, 4, 4)
    gripper = pose[:, :2, 0].abs()
    gripper = gripper / gripper.norm(dim=-1, keepdim=True).clamp(min=1e-6)
    return torch.cat([tilt[:, None], gripper], dim=-1).to(positions.dtype)
