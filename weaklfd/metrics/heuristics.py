"""The paper's hand-designed heuristics (appendix B), as batched functions.

Each function takes trajectories and returns, per trajectory, the class index within its concept
group (the order of ``TaskSchema.groups[j].labels``). Effort heuristics act on efforts normalised per
channel to [-1, 1] over the training set; spatial heuristics on joint positions in rad, through the
arm's forward kinematics and the Kinect2 camera model.

Pouring has no heuristics in the paper; ours are defined the same way (see ``PouringThresholds``).

The geometry (camera, torso lift, rim height) comes from the dataset's ``robot.json``:
``HeuristicLabeler(task, lo, hi, **heuristic_geometry(load_metadata(folder, task)))`` judges data
recorded with another head pose or torso height with its own camera; without it the defaults are
the simulated recordings' (``Kinect2Camera()``, ``PR2Arm()``, rim 0.80 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.robot.metadata import arm_from_metadata, camera_from_metadata

SHOULDER_LIFT, UPPER_ARM_ROLL, WRIST_ROLL = 1, 2, 6  # joint indices in JOINT_NAMES order
# the direction in which pressing on the table moves each heuristic joint's effort (PR2 right arm
# reaching down at the table: lift effort rises, upper-arm-roll effort falls)
PRESS_JOINTS: dict[int, float] = {SHOULDER_LIFT: 1.0, UPPER_ARM_ROLL: -1.0}


@dataclass(frozen=True)
class DabbingThresholds:
    """Thresholds of the dabbing heuristics (paper, appendix B).

    Args:
        soft_lift_max: soft when shoulder-lift efforts stay below this (normalised).
        soft_roll_min: ... and upper-arm-roll efforts stay above this (normalised).
        band: the near-maximal band: efforts within [max - band, max] (normalised).
        long_steps: long when the band is held for more than this many steps. The appendix says
            "short" here, which reads inverted; we use the sensible meaning (long = held longer).
        slow_steps: slow when the maximal effort is reached after more than this many steps.
    """

    soft_lift_max: float = 0.5
    soft_roll_min: float = -0.5
    band: float = 0.2
    long_steps: int = 50
    slow_steps: int = 80


@dataclass(frozen=True)
class PouringThresholds:
    """Thresholds of our pouring heuristics (the paper gives none).

    Every pouring heuristic reads the pour where the container is held tilted, not at a single step: at the
    largest tilt held for ``hold_steps`` consecutive steps (:func:`held_pour`). Every demonstration holds its pour
    15 steps or more; a decoder can tip the container for one step (measured: a model trained on the largest tilt
    alone started every generated pour at its target angle and poured far less in the pour itself).

    Args:
        full_tilt_rad: fully when the held container tilts more than this from upright.
        hold_steps: the consecutive steps a tilt must be held to be the pour.
    """

    full_tilt_rad: float = 1.5708
    hold_steps: int = 10


def held_stretch(tilt: torch.Tensor, steps: int = PouringThresholds.hold_steps) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, T) tilt -> the pour's stretch, the ``steps`` consecutive steps whose least tilt is largest: (B,) long its
    least tilted step and (B,) long its most tilted step."""
    steps = max(1, min(int(steps), tilt.shape[1]))
    windows = tilt.unfold(1, steps, 1)  # (B, T - steps + 1, steps)
    start = windows.amin(dim=-1).argmax(dim=1)
    stretch = windows[torch.arange(len(tilt)), start]  # (B, steps)
    return start + stretch.argmin(dim=-1), start + stretch.argmax(dim=-1)


def held_pour(tilt: torch.Tensor, steps: int = PouringThresholds.hold_steps) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, T) tilt -> (B,) the largest tilt held for ``steps`` consecutive steps (the least tilt of
    :func:`held_stretch`) and (B,) long the step the pour is read at: the stretch's most tilted step.

    Example:
        >>> tilt = torch.tensor([[2.0, 0.0, 0.0, 1.0, 1.2, 1.1, 0.0]])  # a one-step spike, then a pour held 3 steps
        >>> held_pour(tilt, 3)
        (tensor([1.]), tensor([4]))
    """
    weakest, peak = held_stretch(tilt, steps)
    return tilt.gather(1, weakest[:, None])[:, 0], peak


def heuristic_geometry(metadata: dict) -> dict:
    """The ``arm``, ``camera`` and ``rim_z`` keyword arguments of ``HeuristicLabeler`` from a dataset's
    metadata (:func:`weaklfd.robot.metadata.load_metadata`); ``rim_z`` only when the metadata has it."""
    out = {"arm": arm_from_metadata(metadata), "camera": camera_from_metadata(metadata)}
    if metadata.get("rim_z_m") is not None:
        out["rim_z"] = float(metadata["rim_z_m"])
    return out


def press_signals(efforts_norm: torch.Tensor) -> torch.Tensor:
    """(B, T, 7) normalised efforts -> (B, T, P) press signals, rising with the press for each joint."""
    cols = [efforts_norm[..., j] * sign for j, sign in PRESS_JOINTS.items()]
    return torch.stack(cols, dim=-1)


def force_class(efforts_norm: torch.Tensor, th: DabbingThresholds = DabbingThresholds()) -> torch.Tensor:
    """(B, T, 7) normalised efforts -> (B,) 0 = soft, 1 = hard."""
    soft = (efforts_norm[..., SHOULDER_LIFT].amax(-1) < th.soft_lift_max) & (
        efforts_norm[..., UPPER_ARM_ROLL].amin(-1) > th.soft_roll_min
    )
    return (~soft).long()


def held_steps(efforts_norm: torch.Tensor, band: float = 0.2) -> torch.Tensor:
    """(B, T, 7) -> (B,) steps within [max - band, max], averaged over the heuristic joints."""
    s = press_signals(efforts_norm)  # (B, T, P)
    inside = s >= s.amax(dim=1, keepdim=True) - band
    return inside.sum(dim=1).float().mean(-1)


def duration_class(efforts_norm: torch.Tensor, th: DabbingThresholds = DabbingThresholds()) -> torch.Tensor:
    """(B, T, 7) normalised efforts -> (B,) 0 = short, 1 = long."""
    return (held_steps(efforts_norm, th.band) > th.long_steps).long()


def steps_to_peak(efforts_norm: torch.Tensor) -> torch.Tensor:
    """(B, T, 7) -> (B,) time step of the maximal press effort, averaged over the heuristic joints."""
    return press_signals(efforts_norm).argmax(dim=1).float().mean(-1)


def speed_class(efforts_norm: torch.Tensor, th: DabbingThresholds = DabbingThresholds()) -> torch.Tensor:
    """(B, T, 7) normalised efforts -> (B,) 0 = slow, 1 = fast."""
    return (steps_to_peak(efforts_norm) <= th.slow_steps).long()


def dab_pixels(positions: torch.Tensor, arm: PR2Arm, camera: Kinect2Camera) -> torch.Tensor:
    """(B, T, 7) joint positions (rad) -> (B, 2) image pixel of the dab: the tool's lowest point."""
    tool = arm.tool_position(positions)  # (B, T, 3)
    lowest = tool[..., 2].argmin(dim=1)  # (B,)
    point = tool[torch.arange(len(tool)), lowest]  # (B, 3)
    return camera.project(point)[0]


def lateral_class(dab_uv: torch.Tensor, object_uv: torch.Tensor) -> torch.Tensor:
    """(B, 2) dab and object pixels -> (B,) 0 = left (smaller u), 1 = right."""
    return (dab_uv[:, 0] >= object_uv[:, 0]).long()


def depth_class(dab_uv: torch.Tensor, object_uv: torch.Tensor) -> torch.Tensor:
    """(B, 2) dab and object pixels -> (B,) 0 = front (lower in the image, nearer the robot), 1 = behind."""
    return (dab_uv[:, 1] < object_uv[:, 1]).long()


def pour_pose(positions: torch.Tensor, arm: PR2Arm) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, T, 7) -> tool poses (B, T, 4, 4) and (B, T) tilt of the held container from upright (rad).

    The container is held along the tool z axis, upright at the first step.
    """
    pose = arm.tool_pose(positions)  # (B, T, 4, 4)
    up = pose[..., :3, 2]  # (B, T, 3) container axis
    tilt = torch.arccos(up[..., 2].clamp(-1.0, 1.0))
    return pose, tilt


def amount_class(positions: torch.Tensor, arm: PR2Arm, th: PouringThresholds = PouringThresholds()) -> torch.Tensor:
    """(B, T, 7) joint positions -> (B,) 0 = fully, 1 = partially."""
    _, tilt = pour_pose(positions, arm)
    return (held_pour(tilt, th.hold_steps)[0] <= th.full_tilt_rad).long()


def pour_at(positions: torch.Tensor, arm: PR2Arm, th: PouringThresholds = PouringThresholds()) -> torch.Tensor:
    """(B, T, 7) -> (B, 4, 4) the tool pose in the pour (:func:`held_pour`'s step), where the side and cup heuristics
    read it."""
    pose, tilt = pour_pose(positions, arm)
    return pose[torch.arange(len(pose)), held_pour(tilt, th.hold_steps)[1]]


def side_class(positions: torch.Tensor, arm: PR2Arm, th: PouringThresholds = PouringThresholds()) -> torch.Tensor:
    """(B, T, 7) -> (B,) 0 = behind (gripper across the table, tilting towards the robot), 1 = sideways.

    In the pour (:func:`held_pour`) the gripper (tool x axis) points along base_link y when pouring
    from behind the cup and along x when pouring from its side.
    """
    gripper = pour_at(positions, arm, th)[:, :3, 0]  # (B, 3)
    return (gripper[:, 0].abs() > gripper[:, 1].abs()).long()


def cup_class(
    positions: torch.Tensor, cups_uv: torch.Tensor, arm: PR2Arm, camera: Kinect2Camera, rim_z: float,
    th: PouringThresholds = PouringThresholds(),
) -> torch.Tensor:
    """(B, T, 7) joint positions and (B, 2, 2) red and blue cup pixels -> (B,) 0 = red cup, 1 = blue.

    The pour point (the tool in the pour, :func:`held_pour`) is dropped onto the cups' rim height, projected, and
    compared with the segmented cup centres: the nearer cup is the target.
    """
    point = pour_at(positions, arm, th)[:, :3, 3].clone()  # (B, 3)
    point[:, 2] = rim_z
    uv = camera.project(point)[0][:, None, :]  # (B, 1, 2)
    dist = (uv - cups_uv.to(uv.dtype)).norm(dim=-1)  # (B, 2)
    return dist.argmin(dim=1)
