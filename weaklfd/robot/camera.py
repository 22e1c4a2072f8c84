"""The head-mounted Kinect2 RGB camera as a pinhole model, posed by the URDF's head chain.

Pixel coordinates are (u, v) = (column, row) with the centre of pixel (0, 0) at (0, 0). Pixels are
square: the 640x480 Kinect2 frame (57 degree pinhole, f = 320 / tan(28.5 deg) = 589.37 px) is cropped
to the largest centred region with the output's aspect ratio (480x480 for the 128x128 image), then
resized, so fx = fy = 589.37 * 128 / 480 = 157.16 px and cx = cy = 63.5 (horizontal and vertical
field of view 44.3 degrees). A camera can also be given explicit intrinsics and pose
(:meth:`Kinect2Camera.from_metadata`), e.g. for imported recordings with another head pose.
"""

from __future__ import annotations

import math

import pytorch_kinematics as pk
import torch

from weaklfd.robot.kinematics import DEFAULT_TORSO_HEIGHT, ROOT_LINK, TORSO_ORIGIN, urdf_text

RGB_FRAME = "head_mount_kinect2_rgb_optical_frame"
HFOV_RAD = 0.9948376736  # 57 degrees, from the Kinect2 Gazebo xacro
NATIVE_SIZE = (640, 480)
# Head pose of the recordings: looking down at the table in front of the right arm, found by
# Kinect2Camera.looking_at(LOOK_AT) at the default torso height (a test checks it).
LOOK_AT = (0.54, -0.20, 0.70)
DEFAULT_HEAD_PAN = -0.1623
DEFAULT_HEAD_TILT = 1.2546


def square_crop_intrinsics(width: int, height: int) -> tuple[float, float, float, float, tuple[float, float, float, float]]:
    """Intrinsics of a ``width`` x ``height`` image cut from the native Kinect2 frame with square pixels.

    The native frame is cropped to the largest centred region with the output's aspect ratio, then
    resized to the output size.

    Returns:
        (fx, fy, cx, cy, crop) with ``crop`` = (x0, y0, w, h) of the region in native pixels.
    """
    nw, nh = NATIVE_SIZE
    scale = min(nw / width, nh / height)  # native px per output px
    cw, ch = width * scale, height * scale
    x0, y0 = (nw - cw) / 2, (nh - ch) / 2
    f_native = (nw / 2) / math.tan(HFOV_RAD / 2)  # 589.37 px at 640x480
    # native principal point at the frame centre ((W - 1) / 2 with pixel centres at integers)
    cx = ((nw - 1) / 2 - x0 + 0.5) / scale - 0.5
    cy = ((nh - 1) / 2 - y0 + 0.5) / scale - 0.5
    return f_native / scale, f_native / scale, cx, cy, (x0, y0, cw, ch)


class Kinect2Camera:
    """Pinhole model of the head Kinect2 RGB camera.

    Args:
        head_pan: head_pan_joint value (rad).
        head_tilt: head_tilt_joint value (rad); positive looks down.
        torso_height: torso lift (m), the same as the arm's.
        width: image width (px).
        height: image height (px).
        intrinsics: (fx, fy, cx, cy) in px; None: the square-pixel crop of the native frame
            (:func:`square_crop_intrinsics`).
        pose: (4, 4) optical frame in base_link; None: from the URDF head chain at the given
            head joints and torso height.
    """

    def __init__(
        self,
        head_pan: float = DEFAULT_HEAD_PAN,
        head_tilt: float = DEFAULT_HEAD_TILT,
        torso_height: float = DEFAULT_TORSO_HEIGHT,
        width: int = 128,
        height: int = 128,
        intrinsics: tuple[float, float, float, float] | None = None,
        pose=None,
    ):
        self.head_pan, self.head_tilt, self.torso_height = head_pan, head_tilt, torso_height
        self.width, self.height = width, height
        fx, fy, cx, cy, crop = square_crop_intrinsics(width, height)
        self.crop = crop  # (x0, y0, w, h) of the native frame, for the default intrinsics
        if intrinsics is not None:
            fx, fy, cx, cy = (float(v) for v in intrinsics)
            self.crop = None
        self.fx, self.fy, self.cx, self.cy = fx, fy, cx, cy
        if pose is not None:
            m = torch.as_tensor(pose, dtype=torch.float64).clone()
            if m.shape != (4, 4):
                raise ValueError(f"a camera pose is a (4, 4) matrix, got shape {tuple(m.shape)}")
        else:
            chain = pk.build_serial_chain_from_urdf(urdf_text(), RGB_FRAME, ROOT_LINK).to(dtype=torch.float64)
            m = chain.forward_kinematics(torch.tensor([[head_pan, head_tilt]], dtype=torch.float64)).get_matrix()[0]
            m[2, 3] += TORSO_ORIGIN[2] + torso_height
            m[0, 3] += TORSO_ORIGIN[0]
            m[1, 3] += TORSO_ORIGIN[1]
        self.pose = m  # (4, 4) optical frame in base_link (z forward, x right, y down)

    @classmethod
    def from_metadata(cls, camera: dict) -> "Kinect2Camera":
        """The camera described by the ``camera`` entry of a dataset's metadata file.

        Args:
            camera: a mapping with ``width``, ``height``, ``fx``, ``fy``, ``cx``, ``cy`` (px) and
                ``pose_in_base_link`` (4x4 nested list); ``head_pan_rad``, ``head_tilt_rad`` and
                ``torso_lift_m`` are kept as attributes when present.
        """
        try:
            intrinsics = tuple(float(camera[k]) for k in ("fx", "fy", "cx", "cy"))
            width, height = int(camera["width"]), int(camera["height"])
            pose = torch.tensor(camera["pose_in_base_link"], dtype=torch.float64)
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"camera metadata needs width, height, fx, fy, cx, cy and pose_in_base_link ({err})") from None
        fx, fy, cx, cy = intrinsics
        if not (math.isfinite(fx) and fx > 0 and math.isfinite(fy) and fy > 0):
            raise ValueError(f"camera metadata: fx and fy must be positive focal lengths in pixels, got {fx:g} and {fy:g}")
        if not (math.isfinite(cx) and math.isfinite(cy)):
            raise ValueError(f"camera metadata: cx and cy must be finite, got {cx:g} and {cy:g}")
        if not (0 < width <= 8192 and 0 < height <= 8192):
            raise ValueError(f"camera metadata: width and height must be 1 .. 8192 pixels, got {width}x{height}")
        if pose.shape != (4, 4) or not bool(torch.isfinite(pose).all()):
            raise ValueError(f"camera metadata: pose_in_base_link must be a finite 4x4 matrix, got shape {tuple(pose.shape)}"
                             + ("" if pose.shape != (4, 4) else " with NaN or inf"))
        rotation = pose[:3, :3]
        if not torch.allclose(rotation @ rotation.T, torch.eye(3, dtype=pose.dtype), atol=1e-4) or torch.det(rotation) < 0:
            raise ValueError("camera metadata: pose_in_base_link's rotation is not a rotation (orthonormal, det +1)")
        return cls(
            float(camera.get("head_pan_rad", float("nan"))), float(camera.get("head_tilt_rad", float("nan"))),
            float(camera.get("torso_lift_m", float("nan"))), width, height, intrinsics, pose,
        )

    def metadata(self) -> dict:
        """The JSON-ready description :meth:`from_metadata` reads back (plus the native frame)."""
        out = {
            "model": "pinhole, no distortion",
            "frame": RGB_FRAME,
            "width": self.width, "height": self.height,
            "fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy,
            "pixel_convention": "(u, v) = (column, row), centre of pixel (0, 0) at (0, 0)",
            "head_pan_rad": self.head_pan, "head_tilt_rad": self.head_tilt, "torso_lift_m": self.torso_height,
            "pose_in_base_link": [[float(v) for v in row] for row in self.pose.tolist()],
            "pose_convention": "optical frame in base_link: z forward, x right, y down (4x4, m)",
        }
        if self.crop is not None:
            out["native"] = {"width": NATIVE_SIZE[0], "height": NATIVE_SIZE[1], "hfov_rad": HFOV_RAD,
                             "crop_xywh": list(self.crop), "note": "centred crop to the output aspect, then resize"}
        return out

    @classmethod
    def looking_at(cls, point: tuple[float, float, float], torso_height: float = DEFAULT_TORSO_HEIGHT, **kwargs):
        """A camera whose head pan/tilt put ``point`` (base_link, m) at the image centre."""
        pan, tilt = 0.0, 0.5
        for _ in range(50):  # Gauss-Newton on the two head joints, finite differences
            cam = cls(pan, tilt, torso_height, **kwargs)
            err = cam.project(torch.tensor(point, dtype=torch.float64))[0] - torch.tensor([cam.cx, cam.cy])
            if err.abs().max() < 1e-3:
                return cam
            eps = 1e-4
            du = (cls(pan + eps, tilt, torso_height, **kwargs).project(torch.tensor(point, dtype=torch.float64))[0]
                  - cam.project(torch.tensor(point, dtype=torch.float64))[0]) / eps
            dv = (cls(pan, tilt + eps, torso_height, **kwargs).project(torch.tensor(point, dtype=torch.float64))[0]
                  - cam.project(torch.tensor(point, dtype=torch.float64))[0]) / eps
            jac = torch.stack([du, dv], dim=1)
            step = torch.linalg.solve(jac, err.to(torch.float64))
            pan, tilt = pan - float(step[0]), tilt - float(step[1])
        return cam

    @property
    def intrinsics(self) -> torch.Tensor:
        """(3, 3) camera matrix K."""
        return torch.tensor(
            [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]], dtype=torch.float64
        )

    def to_camera(self, points: torch.Tensor) -> torch.Tensor:
        """(..., 3) points in base_link -> (..., 3) in the optical frame."""
        points = torch.as_tensor(points, dtype=torch.float64)
        rot, origin = self.pose[:3, :3], self.pose[:3, 3]
        return (points - origin) @ rot  # R^T (p - o), row-vector form

    def project(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(..., 3) points in base_link -> (..., 2) pixels (u, v) and (...,) depth along the optical axis (m)."""
        pc = self.to_camera(points)
        z = pc[..., 2]
        uv = torch.stack([self.fx * pc[..., 0] / z + self.cx, self.fy * pc[..., 1] / z + self.cy], dim=-1)
        return uv, z

    def backproject_to_plane(self, uv: torch.Tensor, plane_z: float) -> torch.Tensor:
        """(..., 2) pixels -> (..., 3) base_link points where their rays meet the plane z = plane_z."""
        uv = torch.as_tensor(uv, dtype=torch.float64)
        rays_cam = torch.stack(
            [(uv[..., 0] - self.cx) / self.fx, (uv[..., 1] - self.cy) / self.fy, torch.ones_like(uv[..., 0])], dim=-1
        )
        rays = rays_cam @ self.pose[:3, :3].T  # to base_link axes
        origin = self.pose[:3, 3]
        t = (plane_z - origin[2]) / rays[..., 2]
        return origin + t[..., None] * rays
