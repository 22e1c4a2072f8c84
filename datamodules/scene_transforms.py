"""A scene augmentation: turn the table, its objects and the arm together about the shoulder-pan axis.

Not in the paper (its augmentations change the trajectory only, :mod:`datamodules.transforms`). With
the paper's 100 training scenes the decoder sees the cube in only 100 places, and it does not learn
to follow the cube to a new one (measured: scene-following correlation 0.59 on the paper-sized build
against 0.95 with 500 scenes). This transform makes new scenes from old ones, exactly where the
robot allows it:

- ``r_shoulder_pan_joint`` turns everything after it about a vertical axis. Adding ``angle`` to
  the pan channel turns the whole arm motion by ``angle`` about that axis, and turning the table
  plane and the objects on it the same way gives a demonstration of the same label in a new scene.
- The efforts do not change. Gravity is vertical, so its torque about the pan axis stays 0 and the
  other joints' torques depend only on the joints after the pan. A contact force on the table
  turns with the arm. So the effort channels are left as they are.
- The camera does not turn, so the image changes: a point of the table plane moves as
  ``H = P R P^-1``, where ``P`` maps the plane to pixels (the camera from the dataset's
  ``robot.json``) and ``R`` is the turn in the plane. That is a homography. It is exact for the table
  plane and off by under a pixel for a 6 cm cube's centre. The arm's drawing, which is not on the
  plane, is warped only approximately.
- The landmarks (the segmented object centres that the scene loss regresses) go through the same
  ``H``.

Example::

    turn = PanRotation.from_metadata(load_metadata("weak-label-lfd", "dabbing"), pan_span, max_angle=0.1)
    image, trajectory, landmarks = turn(image, trajectory, landmarks, generator)
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import torch
from torch import Tensor

from weaklfd.robot.metadata import arm_from_metadata, camera_from_metadata

PAN_CHANNEL = 0  # r_shoulder_pan_joint, the first joint of the chain and the first channel
PAN_LINK = "r_shoulder_pan_link"


def landmark_pixels(landmarks: Tensor, width: int, height: int) -> Tensor:
    """(n, 2) float64 pixels (u, v) of landmarks given in [-1, 1] (-1 the first pixel, 1 the last)."""
    return (landmarks.double() + 1) / 2 * torch.tensor([width - 1.0, height - 1.0], dtype=torch.float64)


def pixel_landmarks(pixels: Tensor, width: int, height: int) -> Tensor:
    """The inverse of :func:`landmark_pixels`."""
    return pixels.double() / torch.tensor([width - 1.0, height - 1.0], dtype=torch.float64) * 2 - 1


def plane_rotation(center_xy: tuple[float, float], angle: float) -> np.ndarray:
    """(3, 3) map of the plane's homogeneous (x, y, 1): turn by ``angle`` (rad, about +z) about ``center_xy``."""
    c, s = math.cos(angle), math.sin(angle)
    cx, cy = center_xy
    return np.array([[c, -s, cx - c * cx + s * cy], [s, c, cy - s * cx - c * cy], [0.0, 0.0, 1.0]])


class PanRotation:
    """Turn one demonstration's scene and arm by a random angle about the shoulder-pan axis.

    Args:
        camera: the :class:`~weaklfd.robot.camera.Kinect2Camera` the images were taken with.
        table_z: the table plane's height in base_link (m).
        pan_axis_xy: where the pan axis meets the plane, in base_link (m).
        pan_span: the pan channel's normalisation span, max - min (rad): normalised values move by
            ``2 * angle / pan_span``.
        max_angle: largest turn (rad); each call draws one uniformly in ``[-max_angle, max_angle]``.
    """

    def __init__(self, camera, table_z: float, pan_axis_xy: tuple[float, float], pan_span: float, max_angle: float):
        if not max_angle > 0 or not math.isfinite(max_angle):
            raise ValueError(f"max_angle must be a finite number > 0, got {max_angle}")
        if not pan_span > 0:
            raise ValueError(f"pan_span must be > 0, got {pan_span}")
        self.camera, self.table_z = camera, float(table_z)
        self.pan_axis_xy = (float(pan_axis_xy[0]), float(pan_axis_xy[1]))
        self.pan_span, self.max_angle = float(pan_span), float(max_angle)
        w, h = camera.width, camera.height
        corners = torch.tensor([[0.0, 0.0], [w - 1.0, 0.0], [w - 1.0, h - 1.0], [0.0, h - 1.0]], dtype=torch.float64)
        self._corners_uv = corners.numpy().astype(np.float32)
        self._corners_xy = camera.backproject_to_plane(corners, self.table_z)[:, :2].numpy()  # (4, 2)

    @classmethod
    def from_metadata(cls, meta: dict, pan_span: float, max_angle: float) -> "PanRotation":
        """From a dataset's ``robot.json`` (:func:`weaklfd.robot.metadata.load_metadata`)."""
        arm = arm_from_metadata(meta)
        pan = arm.frame_poses(torch.zeros(len(arm.joint_limits), dtype=arm.dtype), (PAN_LINK,))[PAN_LINK]
        return cls(camera_from_metadata(meta), meta["table_z_m"], (float(pan[0, 3]), float(pan[1, 3])), pan_span, max_angle)

    def homography(self, angle: float) -> np.ndarray:
        """(3, 3) pixel map of the table plane turned by ``angle`` (rad) about the pan axis."""
        xy = np.c_[self._corners_xy, np.ones(4)] @ plane_rotation(self.pan_axis_xy, angle).T  # (4, 3)
        points = torch.from_numpy(np.c_[xy[:, :2], np.full(4, self.table_z)])
        uv, _ = self.camera.project(points)
        return cv2.getPerspectiveTransform(self._corners_uv, uv.numpy().astype(np.float32))

    def apply(self, image: Tensor, trajectory: Tensor, landmarks: Tensor, angle: float) -> tuple[Tensor, Tensor, Tensor]:
        """Turn by ``angle`` (rad).

        Args:
            image: uint8 (3, H, W).
            trajectory: normalised (T, C), channel 0 the shoulder pan.
            landmarks: (n_objects, 2) in [-1, 1] (NaN where not found).

        Returns:
            The turned image (uint8, border pixels repeated), trajectory and landmarks.
        """
        hmat = self.homography(angle)
        _, h, w = image.shape
        warped = cv2.warpPerspective(image.permute(1, 2, 0).numpy(), hmat, (w, h), flags=cv2.INTER_LINEAR,
                                     borderMode=cv2.BORDER_REPLICATE)
        px = landmark_pixels(landmarks, w, h).numpy()  # (n, 2)
        moved = np.c_[px, np.ones(len(px))] @ hmat.T
        moved = torch.from_numpy(moved[:, :2] / moved[:, 2:])
        out = trajectory.clone()
        out[:, PAN_CHANNEL] += 2.0 * angle / self.pan_span
        return (
            torch.from_numpy(np.ascontiguousarray(warped)).permute(2, 0, 1).contiguous(),
            out,
            pixel_landmarks(moved, w, h).to(landmarks.dtype),
        )

    def __call__(self, image: Tensor, trajectory: Tensor, landmarks: Tensor,
                 generator: torch.Generator | None = None) -> tuple[Tensor, Tensor, Tensor]:
        angle = float((torch.rand((), generator=generator, dtype=torch.float64) * 2 - 1) * self.max_angle)
        return self.apply(image, trajectory, landmarks, angle)

    def __repr__(self) -> str:
        return f"PanRotation(max_angle={self.max_angle:g})"
