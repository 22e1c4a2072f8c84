"""Package real PR2 recordings into a weak-label-lfd dataset folder (``weaklfd data import``).

Raw layout, one folder per demonstration (see ``datamodules/RAW_LAYOUT.md``)::

    RAW_DIR/<demo_name>/frame.png         first camera frame, 128x128 RGB (PNG)
    RAW_DIR/<demo_name>/trajectory.csv    header: <joint>_position x7 then <joint>_effort x7
                                          (JOINT_NAMES order), one row per time step
      or RAW_DIR/<demo_name>/trajectory.npz  arrays joint_positions (T, 7) rad, joint_efforts (T, 7) N m
    RAW_DIR/<demo_name>/label.txt         one label word of the task's vocabulary (e.g. "soft")
    RAW_DIR/<demo_name>/split.txt         optional: "train" (default) or "test"
    RAW_DIR/<demo_name>/scene.txt         optional: integer scene id (default: the demo's index)

Demonstrations are taken in folder-name order (hidden folders and loose files are ignored); the
index in that order is the ``demo_id``. Trajectories longer than 240 steps are an error, shorter ones
are padded with each channel's last value. ``object_px`` comes from the colour-segmentation heuristic
(red cube; red then blue cup). Real data has no simulator ground truth, so the ``sim_*`` factor
columns are NaN and the ``sim_label_*`` columns -1 (ClassLabel's missing value). Every demonstration
is read and validated before anything is written, and the folder appears atomically.
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from datamodules.build import check_target, write_folder
from datamodules.staging import staged_folder
from datamodules.validate import validate_columns, validate_dataset_dir
from weaklfd.errors import DatasetError
from weaklfd.limits import MAX_RAW_BYTES, check_file, check_image_header
from weaklfd.metrics.segmentation import object_centroid
from weaklfd.robot.metadata import imported_metadata
from weaklfd.schema import IMAGE_SIZE, JOINT_NAMES, N_JOINTS, SIM_PREFIX, T_STEPS, TaskSchema, task_schema

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
CSV_HEADER = tuple(f"{j}_position" for j in JOINT_NAMES) + tuple(f"{j}_effort" for j in JOINT_NAMES)
LocateFn = Callable[[np.ndarray, str], np.ndarray]


def _default_locate() -> LocateFn:
    return object_centroid


def read_frame(path: Path) -> np.ndarray:
    """frame.png -> (128, 128, 3) uint8 RGB; DatasetError for anything else."""
    if not path.is_file():
        raise DatasetError(f"{path}: missing (the first camera frame, {IMAGE_SIZE}x{IMAGE_SIZE} RGB PNG)")
    check_image_header(path, "frame")  # bounded size and pixel count before decoding
    with path.open("rb") as f:
        magic = f.read(len(PNG_MAGIC))
    if magic != PNG_MAGIC:  # OpenCV reads a JPEG (lossy) whatever its name: refuse what is not a PNG
        kind = "a JPEG" if magic[:3] == b"\xff\xd8\xff" else "not a PNG"
        raise DatasetError(f"{path}: is {kind} file; the first frame must be a lossless PNG")
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise DatasetError(f"{path}: not a readable image")
    channels = image.shape[2] if image.ndim == 3 else 1
    if image.dtype != np.uint8 or channels != 3 or image.shape[:2] != (IMAGE_SIZE, IMAGE_SIZE):
        raise DatasetError(
            f"{path}: image is {image.shape[1]}x{image.shape[0]} with {channels} {image.dtype} channel(s),"
            f" expected {IMAGE_SIZE}x{IMAGE_SIZE} RGB uint8"
        )
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def read_trajectory(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """trajectory.csv or trajectory.npz -> (T, 7) positions (rad) and (T, 7) efforts (N m)."""
    csv, npz = folder / "trajectory.csv", folder / "trajectory.npz"
    if csv.is_file() == npz.is_file():
        what = "both trajectory.csv and trajectory.npz" if csv.is_file() else "no trajectory.csv or trajectory.npz"
        raise DatasetError(f"{folder}: {what}; give exactly one")
    check_file(csv if csv.is_file() else npz, MAX_RAW_BYTES, "trajectory file")
    if csv.is_file():
        try:
            with csv.open(encoding="utf-8-sig") as f:
                header = tuple(h.strip() for h in f.readline().strip().split(","))
        except UnicodeDecodeError as err:
            raise DatasetError(f"{csv}: not UTF-8 text ({err.reason} at byte {err.start})") from None
        if header != CSV_HEADER:
            missing = [h for h in CSV_HEADER if h not in header]
            why = f"missing {missing[0]!r}" if missing else "columns out of order or extra"
            raise DatasetError(f"{csv}: header does not match <joint>_position x7 then <joint>_effort x7 ({why})")
        try:
            data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64)
        except (ValueError, UnicodeDecodeError) as err:
            raise DatasetError(f"{csv}: {' '.join(str(err).split())}") from None
        if data.size == 0:
            raise DatasetError(f"{csv}: no time steps")
        return data[:, :N_JOINTS], data[:, N_JOINTS:]
    try:
        with np.load(npz, allow_pickle=False) as arrays:
            positions, efforts = arrays["joint_positions"], arrays["joint_efforts"]
    except KeyError as err:
        raise DatasetError(f"{npz}: missing array {err}; expected joint_positions and joint_efforts") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise DatasetError(f"{npz}: not a readable .npz ({' '.join(str(err).split())})") from None
    for name, arr in (("joint_positions", positions), ("joint_efforts", efforts)):
        if arr.dtype.kind not in "fiu":
            raise DatasetError(f"{npz}: {name} holds {arr.dtype} values, expected numbers")
        if arr.ndim != 2 or arr.shape[1] != N_JOINTS or arr.shape[0] == 0:
            raise DatasetError(f"{npz}: {name} has shape {arr.shape}, expected (T, {N_JOINTS})")
    if positions.shape != efforts.shape:
        raise DatasetError(f"{npz}: joint_positions {positions.shape} and joint_efforts {efforts.shape} differ in length")
    return positions.astype(np.float64), efforts.astype(np.float64)


def pad(x: np.ndarray, steps: int = T_STEPS) -> np.ndarray:
    """(L, C) -> (steps, C) float32, repeating each channel's last value (paper: pad to the longest)."""
    return np.concatenate([x, np.repeat(x[-1:], steps - len(x), axis=0)]).astype(np.float32)


def _text(path: Path, default: str | None = None) -> str:
    if not path.is_file():
        if default is None:
            raise DatasetError(f"{path}: missing")
        return default
    try:
        return path.read_text(encoding="utf-8").strip()
    except UnicodeDecodeError as err:
        raise DatasetError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})") from None


def read_demo(folder: Path, index: int, schema: TaskSchema, locate_fn: LocateFn) -> tuple[str, dict]:
    """One raw demonstration folder -> (split, row of the task's schema)."""
    image = read_frame(folder / "frame.png")
    positions, efforts = read_trajectory(folder)
    if len(positions) > T_STEPS:
        raise DatasetError(f"{folder}: trajectory has {len(positions)} steps, more than {T_STEPS}")
    if not (np.isfinite(positions).all() and np.isfinite(efforts).all()):
        raise DatasetError(f"{folder}: trajectory holds NaN or inf values")
    word = _text(folder / "label.txt")
    try:
        schema.group_of(word)
    except ValueError as err:
        raise DatasetError(f"{folder / 'label.txt'}: {err}") from None
    split = _text(folder / "split.txt", "train")
    if split not in ("train", "test"):
        raise DatasetError(f"{folder / 'split.txt'}: split {split!r}, expected train or test")
    scene = _text(folder / "scene.txt", str(index))
    try:
        scene_id = int(scene)
    except ValueError:
        raise DatasetError(f"{folder / 'scene.txt'}: {scene!r} is not an integer scene id") from None
    return split, recording_row(index, scene_id, image, positions, efforts, word, schema, locate_fn, folder / "frame.png")


def recording_row(
    index: int, scene_id: int, image: np.ndarray, positions: np.ndarray, efforts: np.ndarray, word: str,
    schema: TaskSchema, locate_fn: LocateFn, image_source: str | Path,
) -> dict:
    """One checked recording -> a row of the task's schema (objects segmented, padded, no simulator truth).

    Args:
        index: the ``demo_id``.
        scene_id: the ``scene_id``.
        image: (128, 128, 3) uint8 RGB first frame.
        positions: (L, 7) rad, 1 <= L <= 240, finite.
        efforts: (L, 7) N m.
        word: a label of the task's vocabulary.
        schema: the task's schema.
        locate_fn: ``(image, colour) -> (u, v)`` object segmentation.
        image_source: where the image came from, for the error when an object is not found.
    """
    centres = []
    for name in schema.objects:
        try:
            centres.append(np.asarray(locate_fn(image, name.split("_")[0]), dtype=np.float32))
        except ValueError as err:
            raise DatasetError(f"{image_source}: cannot find the {name} ({err})") from None
    row = {
        "demo_id": index, "scene_id": scene_id, "image": image,
        "joint_positions": pad(positions), "joint_efforts": pad(efforts), "length": len(positions),
        "group": schema.group_index(schema.group_of(word).name), "label": schema.labels.index(word),
        "object_px": np.stack(centres),
        SIM_PREFIX + "object_xyz": np.full((len(schema.objects), 3), np.nan, np.float32),
    }
    row.update({SIM_PREFIX + f.name: float("nan") for f in schema.factors})
    row.update({SIM_PREFIX + "label_" + g.name: -1 for g in schema.groups})
    return row


def import_target(task: str, out_dir: str | Path, overwrite: bool) -> tuple[TaskSchema, Path]:
    """The task's schema and the output folder of an import, both checked before any recording is read."""
    try:
        schema = task_schema(task)
    except ValueError as err:
        raise DatasetError(str(err)) from None
    out = Path(out_dir)
    check_target(out, overwrite)
    return schema, out


def write_imported(
    splits: dict[str, dict[str, list]], task: str, out: Path, overwrite: bool, meta: dict | None, where: str
) -> Path:
    """Validate the collected splits and write them as a dataset folder, atomically.

    Args:
        splits: ``train`` / ``test`` -> column name -> values (rows from :func:`recording_row`).
        task: the config written.
        out: the dataset folder to create.
        overwrite: replace an existing ``out`` (only after the new folder is complete).
        meta: the ``robot.json`` content, or None for no file.
        where: names the recordings in validation errors.
    """
    schema = task_schema(task)
    for split, columns in splits.items():
        if columns["demo_id"]:
            validate_columns(columns, schema, where=f"{where} ({split})")
    with staged_folder(out, lambda target: check_target(target, overwrite)) as tmp:
        write_folder(tmp, {task: splits}, source="imported", seed=None, metadata_by_task={task: meta} if meta else None)
        validate_dataset_dir(tmp)
    return out


def import_recordings(
    raw_dir: str | Path,
    task: str,
    out_dir: str | Path,
    overwrite: bool = False,
    locate_fn: LocateFn | None = None,
) -> Path:
    """Read, check and package a folder of raw recordings as a one-config dataset folder.

    Args:
        raw_dir: folder of demonstration folders (layout in the module docstring).
        task: the config to write (dabbing or pouring); label words must be of its vocabulary.
        out_dir: the dataset folder to create.
        overwrite: replace an existing ``out_dir`` (only after the new folder is complete).
        locate_fn: ``(image, colour) -> (u, v)``; weaklfd.metrics.segmentation.object_centroid if None.

    Returns:
        The folder written.

    Raises:
        DatasetError: naming the demonstration folder and the problem; nothing is written then.
    """
    schema, out = import_target(task, out_dir, overwrite)
    raw = Path(raw_dir)
    if not raw.is_dir():
        raise DatasetError(f"{raw}: no such folder of raw recordings")
    folders = sorted(p for p in raw.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not folders:
        raise DatasetError(f"{raw}: holds no demonstration folders")
    locate_fn = locate_fn or _default_locate()
    splits: dict[str, dict[str, list]] = {s: {name: [] for name in schema.features()} for s in ("train", "test")}
    for index, folder in enumerate(folders):
        split, row = read_demo(folder, index, schema, locate_fn)
        for name, value in row.items():
            splits[split][name].append(value)
    if not splits["train"]["demo_id"]:
        raise DatasetError(f"{raw}: no train demonstrations (every split.txt says test)")
    try:
        meta = imported_metadata(raw)  # RAW_DIR/robot.json, optional
    except ValueError as err:
        raise DatasetError(str(err)) from None
    return write_imported(splits, task, out, overwrite, meta, str(raw))
