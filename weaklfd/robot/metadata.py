"""The sensor and robot metadata that travels with a dataset: ``<dataset>/<task>/robot.json``.

It says how the rows were recorded: the sampling rate, the torso lift, the head joints, the camera
model (intrinsics and the optical frame's pose in base_link), the joints with their limits, the
table and rim heights the heuristics use, and (simulated data) the effort model. The camera and the
heuristics are built from it (:func:`camera_from_metadata`, :func:`arm_from_metadata`), so data
recorded with another head pose or torso height is read with its own geometry.

Example::

    meta = load_metadata("weak-label-lfd", "dabbing")
    camera, arm = camera_from_metadata(meta), arm_from_metadata(meta)
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from weaklfd.limits import MAX_JSON_BYTES, check_file
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import JOINT_NAMES, METADATA_FILE

FORMAT = "weaklfd-robot-metadata"
VERSION = 1
REQUIRED = ("sampling_rate_hz", "torso_lift_m", "camera", "joints", "table_z_m")


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(float(x)) else None


def robot_metadata(
    camera,
    arm,
    sampling_rate_hz: float,
    table_z_m: float,
    rim_z_m: float | None = None,
    source: str = "simulated",
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The metadata dict of one task's recordings.

    Args:
        camera: the :class:`~weaklfd.robot.camera.Kinect2Camera` the images were taken with.
        arm: the :class:`~weaklfd.robot.kinematics.PR2Arm` (joint limits, torso lift).
        sampling_rate_hz: time steps per second of ``joint_positions`` / ``joint_efforts``.
        table_z_m: table height in base_link (m).
        rim_z_m: cups' rim height in base_link (m), pouring only.
        source: ``simulated`` or ``imported``.
        extra: more JSON-ready entries (e.g. the simulator's effort model), merged in.
    """
    limits = arm.joint_limits.tolist()
    joints = [
        {
            "name": name,
            "lower_rad": _finite(lo),
            "upper_rad": _finite(hi),
            "effort_limit_nm": float(effort),
            "velocity_limit_rad_s": float(vel),
        }
        for name, (lo, hi), effort, vel in zip(JOINT_NAMES, limits, arm.effort_limits.tolist(), arm.velocity_limits.tolist())
    ]
    meta: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "source": source,
        "robot": "PR2, right arm (base_link frame)",
        "sampling_rate_hz": float(sampling_rate_hz),
        "torso_lift_m": float(arm.torso_height),
        "head": {"pan_rad": _finite(camera.head_pan), "tilt_rad": _finite(camera.head_tilt)},
        "camera": camera.metadata(),
        "joints": joints,
        "table_z_m": float(table_z_m),
    }
    if rim_z_m is not None:
        meta["rim_z_m"] = float(rim_z_m)
    meta.update(extra or {})
    return meta


def check_metadata(meta: Any, where: str = "metadata") -> dict[str, Any]:
    """``meta`` if it has every entry the camera and the heuristics read; ValueError naming what is missing."""
    if not isinstance(meta, dict):
        raise ValueError(f"{where}: expected a JSON object, got {type(meta).__name__}")
    missing = [k for k in REQUIRED if k not in meta]
    if missing:
        raise ValueError(f"{where}: missing {', '.join(missing)}")
    names = [j.get("name") for j in meta["joints"]] if isinstance(meta["joints"], list) else None
    if names != list(JOINT_NAMES):
        raise ValueError(f"{where}: joints must be the 7 right-arm joints in order {', '.join(JOINT_NAMES)}")

    for key in ("sampling_rate_hz", "torso_lift_m", "table_z_m", *(("rim_z_m",) if "rim_z_m" in meta else ())):
        value = meta[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"{where}: {key} must be a finite number, got {value!r}")
    if meta["sampling_rate_hz"] <= 0:
        raise ValueError(f"{where}: sampling_rate_hz must be positive, got {meta['sampling_rate_hz']!r}")
    try:
        Kinect2Camera.from_metadata(meta["camera"])
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None
    return meta


def write_metadata(task_dir: str | Path, meta: dict[str, Any]) -> Path:
    """Write ``meta`` as ``<task_dir>/robot.json`` (sorted keys, stable text) and return the path."""
    path = Path(task_dir) / METADATA_FILE
    path.write_text(json.dumps(check_metadata(meta), indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return path


def load_metadata(path: str | Path, task: str | None = None) -> dict[str, Any]:
    """Read a metadata file: ``path`` is the file, a task folder, or a dataset folder plus ``task``.

    Raises:
        FileNotFoundError: no metadata file there.
        ValueError: it is not valid JSON or lacks an entry (the message names it).
    """
    path = Path(path)
    if path.is_dir():
        path = path / task / METADATA_FILE if task is not None and (path / task).is_dir() else path / METADATA_FILE
    if not path.is_file():
        raise FileNotFoundError(f"no {METADATA_FILE} at {path.parent}")
    check_file(path, MAX_JSON_BYTES, METADATA_FILE)
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: not a readable JSON file ({err})") from None
    return check_metadata(meta, str(path))


def camera_from_metadata(meta: dict[str, Any]):
    """The camera the dataset's images were taken with."""
    return Kinect2Camera.from_metadata(meta["camera"])


def arm_from_metadata(meta: dict[str, Any]):
    """The arm (torso lift) the dataset's trajectories were recorded with."""
    return PR2Arm(torso_height=float(meta["torso_lift_m"]))


def effort_limits(meta: dict[str, Any]) -> list[float]:
    """(7,) effort limits (N m) in channel order."""
    return [float(j["effort_limit_nm"]) for j in meta["joints"]]


def imported_metadata(raw_dir: str | Path) -> dict[str, Any] | None:
    """The metadata an importer writes for a raw recordings folder, or None when it brings none.

    A raw folder may hold its own ``robot.json`` (same format, written by hand or by
    :func:`robot_metadata`); it is validated and marked ``source: imported``. Without one, the
    importer writes no file and readers fall back to the simulated recordings' camera and arm.

    Raises:
        ValueError: the file is there but unreadable or incomplete (the message names what).
    """
    path = Path(raw_dir) / METADATA_FILE
    if not path.is_file():
        return None
    meta = load_metadata(path)
    return {**meta, "source": "imported"}
