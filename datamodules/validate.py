"""Checks that rows and dataset folders match a task's schema, before anything trusts them.

Every check raises :class:`~weaklfd.errors.DatasetError` with one line naming the file (or the
source of in-memory columns), the row and the problem. Encoded images are checked whole: chunk
checksums (``verify``) and a full decode, so corrupt bytes inside a PNG body are caught here rather
than when training decodes them.
"""

from __future__ import annotations

import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import datasets
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import yaml
from PIL import Image as PILImage

from weaklfd.errors import DatasetError
from weaklfd.limits import MAX_JSON_BYTES, check_file
from weaklfd.robot.metadata import load_metadata
from weaklfd.schema import IMAGE_SIZE, JOINT_NAMES, METADATA_FILE, N_JOINTS, SIM_PREFIX, T_STEPS, TaskSchema, task_schema

JOINT_COLUMNS = ("joint_positions", "joint_efforts")
STATS_FILE = "stats.json"
CARD_FILE = "README.md"


def _shape(shape: Sequence[int]) -> str:
    return "x".join(str(n) for n in shape) if len(shape) else "a scalar"


def _storage(column: pa.ChunkedArray) -> pa.ChunkedArray:
    """Plain nested lists under datasets' Array2D extension type, which cannot convert ragged rows."""
    if isinstance(column.type, pa.ExtensionType):
        return pa.chunked_array([chunk.storage for chunk in column.chunks], type=column.type.storage_type)
    return column


def _as_columns(data: Any) -> dict[str, list]:
    """In-memory columns, a ``datasets.Dataset`` or a pyarrow Table -> ``{column: row values}``."""
    if isinstance(data, datasets.Dataset):
        data = data.flatten_indices() if data._indices is not None else data
        data = data.data.table  # the Arrow table: images stay encoded {bytes, path} structs
    if isinstance(data, pa.Table):
        return {name: _storage(data.column(name)).to_pylist() for name in data.column_names}
    if isinstance(data, Mapping):
        return {name: list(values) for name, values in data.items()}
    raise DatasetError(f"cannot validate a {type(data).__name__}; expected columns, a Dataset or an Arrow table")


def _int(value: Any, name: str, at: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise DatasetError(f"{at}: {name} is {value!r}, expected an integer")
    return int(value)


def _array(value: Any, shape: tuple[int, ...], name: str, at: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):  # ragged nested lists, strings
        raise DatasetError(f"{at}: {name} is not a {_shape(shape)} numeric array") from None
    if arr.shape != shape:
        raise DatasetError(f"{at}: {name} has shape {_shape(arr.shape)}, expected {_shape(shape)}")
    return arr


def _image_size(value: Any, at: str) -> tuple[int, int, str]:
    """(width, height, mode) of an image given as an array, PIL image, bytes or {bytes, path}."""
    if isinstance(value, np.ndarray):
        if value.dtype != np.uint8:
            raise DatasetError(f"{at}: image has dtype {value.dtype}, expected uint8 RGB")
        if value.ndim not in (2, 3):
            return 0, 0, f"{value.ndim}-d array"
        channels = value.shape[2] if value.ndim == 3 else 1
        return value.shape[1], value.shape[0], "RGB" if channels == 3 else f"{channels}-channel"
    if isinstance(value, PILImage.Image):
        return value.width, value.height, value.mode
    if isinstance(value, Mapping):
        if value.get("bytes") is None:
            raise DatasetError(f"{at}: image has no embedded bytes (path {value.get('path')!r})")
        value = value["bytes"]
    if isinstance(value, (bytes, bytearray)):
        try:
            with PILImage.open(io.BytesIO(value)) as img:
                img.verify()  # chunk structure and CRCs
            with PILImage.open(io.BytesIO(value)) as img:
                img.load()  # the whole pixel stream decodes
                return img.width, img.height, img.mode
        except (OSError, SyntaxError, ValueError, PILImage.UnidentifiedImageError, PILImage.DecompressionBombError):
            raise DatasetError(f"{at}: image bytes are not a readable image (corrupt or truncated)") from None
    raise DatasetError(f"{at}: image is a {type(value).__name__}, expected a 128x128 RGB image")


def _class_index(value: Any, names: Sequence[str], name: str, at: str, allow_missing: bool = False) -> int:
    """A ClassLabel value (index or word) -> index; -1 only where ``allow_missing``."""
    if isinstance(value, str):
        if value not in names:
            raise DatasetError(f"{at}: unknown {name} {value!r}; expected one of {', '.join(names)}")
        return names.index(value)
    index = _int(value, name, at)
    if allow_missing and index == -1:
        return index
    if not 0 <= index < len(names):
        raise DatasetError(f"{at}: {name} index {index} is out of range 0..{len(names) - 1} ({', '.join(names)})")
    return index


def _check_row(row: Mapping[str, Any], schema: TaskSchema, at: str) -> None:
    for name in ("demo_id", "scene_id"):
        _int(row[name], name, at)
    length = _int(row["length"], "length", at)
    if not 1 <= length <= T_STEPS:
        raise DatasetError(f"{at}: length {length} is outside 1..{T_STEPS}")
    for name in JOINT_COLUMNS:
        arr = _array(row[name], (T_STEPS, N_JOINTS), name, at)
        if not np.isfinite(arr).all():
            bad = np.argwhere(~np.isfinite(arr))[0]
            raise DatasetError(f"{at}: {name} holds NaN or inf (first at step {bad[0]}, joint {bad[1]})")
    width, height, mode = _image_size(row["image"], at)
    if (width, height, mode) != (IMAGE_SIZE, IMAGE_SIZE, "RGB"):
        raise DatasetError(f"{at}: image is {width}x{height} {mode}, expected {IMAGE_SIZE}x{IMAGE_SIZE} RGB")
    label = _class_index(row["label"], schema.labels, "label", at)
    group_names = [g.name for g in schema.groups]
    group = _class_index(row["group"], group_names, "group", at)
    expected = schema.group_index(schema.group_of(schema.labels[label]).name)
    if group != expected:
        raise DatasetError(
            f"{at}: group {group_names[group]!r} is inconsistent with label {schema.labels[label]!r},"
            f" which belongs to group {group_names[expected]!r}"
        )
    n_objects = len(schema.objects)
    px = _array(row["object_px"], (n_objects, 2), "object_px", at)
    if not np.isfinite(px).all():
        raise DatasetError(f"{at}: object_px holds NaN or inf")
    _array(row[SIM_PREFIX + "object_xyz"], (n_objects, 3), SIM_PREFIX + "object_xyz", at)  # NaN = no ground truth
    for factor in schema.factors:
        value = row[SIM_PREFIX + factor.name]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise DatasetError(f"{at}: {SIM_PREFIX}{factor.name} is {value!r}, expected a number")
    for g in schema.groups:
        _class_index(row[SIM_PREFIX + "label_" + g.name], g.labels, SIM_PREFIX + "label_" + g.name, at, True)


def validate_columns(columns_or_dataset: Any, schema: TaskSchema, where: str = "columns") -> int:
    """Check every row of a split against ``schema``.

    Args:
        columns_or_dataset: ``{column: row values}`` (as the simulator returns them), a
            ``datasets.Dataset`` or a pyarrow Table read from a parquet file.
        schema: the task's schema.
        where: what the rows are, for the error message (a file path or ``simulated dabbing/train``).

    Returns:
        The number of rows.

    Raises:
        DatasetError: naming ``where``, the row and the first problem found.
    """
    columns = _as_columns(columns_or_dataset)
    expected = list(schema.features())
    for name in expected:
        if name not in columns:
            raise DatasetError(f"{where}: missing column {name!r}")
    for name in columns:
        if name not in expected:
            raise DatasetError(f"{where}: unexpected column {name!r} (not in the {schema.task} schema)")
    sizes = {len(values) for values in columns.values()}
    if len(sizes) != 1:
        raise DatasetError(f"{where}: columns have different numbers of rows ({', '.join(map(str, sorted(sizes)))})")
    (n_rows,) = sizes
    if n_rows == 0:
        raise DatasetError(f"{where}: has no rows")
    for i in range(n_rows):
        row = {name: columns[name][i] for name in expected}
        demo = row["demo_id"]
        at = f"{where}, row {i}" + (f" (demo_id {demo})" if isinstance(demo, (int, np.integer)) else "")
        _check_row(row, schema, at)
    return n_rows


def read_card_metadata(card: Path) -> dict:
    """The YAML front matter of a dataset card as a dict; DatasetError when absent or malformed."""
    check_file(card, MAX_JSON_BYTES, "dataset card")
    try:
        text = card.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise DatasetError(f"{card}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    lines = text.splitlines()
    if not lines or lines[0].strip() != "---" or "---" not in (line.strip() for line in lines[1:]):
        raise DatasetError(f"{card}: no YAML front matter (a block between '---' lines at the top)")
    end = 1 + [line.strip() for line in lines[1:]].index("---")
    try:
        meta = yaml.safe_load("\n".join(lines[1:end])) or {}
    except yaml.YAMLError as err:
        raise DatasetError(f"{card}: the YAML front matter does not parse ({' '.join(str(err).split())})") from None
    if not isinstance(meta, dict):
        raise DatasetError(f"{card}: the YAML front matter is not a mapping")
    return meta


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)


def _check_stats(path: Path) -> None:
    """stats.json: for each joint column, min/max/mean/std as 7 finite numbers, min <= max, std >= 0."""
    if not path.is_file():
        raise DatasetError(f"{path}: missing (per-channel normalisation stats over the train split)")
    check_file(path, MAX_JSON_BYTES, "stats file")
    try:
        stats = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise DatasetError(f"{path}: not valid JSON ({type(err).__name__}: {' '.join(str(err).split())})") from None
    except OSError as err:
        raise DatasetError(f"{path}: cannot be read ({' '.join(str(err).split())})") from None
    for name in JOINT_COLUMNS:
        entry = stats.get(name) if isinstance(stats, dict) else None
        if not isinstance(entry, dict):
            raise DatasetError(f"{path}: no {name} entry with min, max, mean and std")
        for key in ("min", "max", "mean", "std"):
            values = entry.get(key)
            if not isinstance(values, list) or len(values) != N_JOINTS:
                size = f"{len(values)} values" if isinstance(values, list) else ("missing" if values is None else repr(values)[:40])
                raise DatasetError(f"{path}: {name}.{key} is {size}, expected a list of {N_JOINTS} numbers")
            bad = [v for v in values if not _number(v)]
            if bad:  # json.loads reads NaN and Infinity too
                raise DatasetError(f"{path}: {name}.{key} holds {bad[0]!r}, expected finite numbers")
        if any(lo > hi for lo, hi in zip(entry["min"], entry["max"])):
            raise DatasetError(f"{path}: {name}.min is above {name}.max for some joint")
        if any(v < 0 for v in entry["std"]):
            raise DatasetError(f"{path}: {name}.std is negative for some joint")
        flat = [JOINT_NAMES[j] for j, (lo, hi) in enumerate(zip(entry["min"], entry["max"])) if not hi - lo > 1e-9]
        if flat:  # the trajectories are scaled by max - min: a zero range divides by zero
            raise DatasetError(f"{path}: {name} has a zero range (min == max) for {flat[0]}; a constant channel cannot be normalised")


def validate_dataset_dir(path: str | Path, task: str | None = None) -> None:
    """Check a dataset folder: card and configs, one set of parquet files per split, stats, every row.

    Args:
        path: the dataset folder (holding README.md and one sub-folder per config).
        task: check only this config's rows (its presence is still required); None checks all.

    Raises:
        DatasetError: naming the file (and row) and the first problem found.
    """
    root = Path(path)
    if not root.is_dir():
        raise DatasetError(f"{root}: no such dataset folder")
    card = root / CARD_FILE
    if not card.is_file():
        raise DatasetError(f"{card}: missing (the dataset card that declares the configs)")
    configs = read_card_metadata(card).get("configs")
    if not isinstance(configs, list) or not configs or not all(isinstance(c, dict) for c in configs):
        raise DatasetError(f"{card}: no `configs` list in the YAML front matter")
    names = [c.get("config_name") for c in configs]
    if task is not None and task not in names:
        raise DatasetError(f"{card}: no config {task!r} (configs: {', '.join(map(str, names))})")
    matched: set[Path] = set()
    to_check: list[tuple[Path, TaskSchema]] = []
    for config in configs:
        name = config.get("config_name")
        try:
            schema = task_schema(str(name))
        except ValueError as err:
            raise DatasetError(f"{card}: config {name!r}: {err}") from None
        data_files = config.get("data_files")
        if not isinstance(data_files, list) or not data_files:
            raise DatasetError(f"{card}: config {name!r} has no data_files")
        splits = {}
        for entry in data_files:
            if not isinstance(entry, dict) or "split" not in entry or "path" not in entry:
                raise DatasetError(f"{card}: config {name!r} has a data_files entry without split and path")
            patterns = entry["path"] if isinstance(entry["path"], list) else [entry["path"]]
            for pattern in patterns:
                parts = Path(str(pattern)).parts
                if not isinstance(pattern, str) or not parts or Path(pattern).is_absolute() or ".." in parts:
                    raise DatasetError(f"{card}: config {name!r}: data_files path {pattern!r} must be a relative path inside the dataset folder")
            files = sorted({f for pattern in patterns for f in root.glob(str(pattern)) if f.is_file()})
            outside = [f for f in files if not f.resolve().is_relative_to(root.resolve())]
            if outside:
                raise DatasetError(f"{outside[0]}: links out of the dataset folder {root}; refusing to read it")
            if not files:
                where = f"config {name!r}, split {entry['split']!r}"
                raise DatasetError(f"{root}: no file matches {', '.join(map(str, patterns))} ({where})")
            splits[entry["split"]] = files
        if "train" not in splits:
            raise DatasetError(f"{card}: config {name!r} has no train split")
        _check_stats(root / str(name) / STATS_FILE)
        if (root / str(name) / METADATA_FILE).exists():  # the camera and arm the rows were recorded with
            try:
                load_metadata(root / str(name) / METADATA_FILE)
            except ValueError as err:
                raise DatasetError(" ".join(str(err).split())) from None
        for files in splits.values():
            matched.update(files)
            if task is None or name == task:
                to_check.extend((f, schema) for f in files)
    extra = sorted(set(root.rglob("*.parquet")) - matched)
    if extra:
        raise DatasetError(f"{extra[0]}: unexpected parquet file, named by no config in {CARD_FILE}")
    for file, schema in to_check:
        try:
            table = pq.read_table(file)
        except (OSError, pa.ArrowException) as err:
            raise DatasetError(f"{file}: not a readable parquet file ({' '.join(str(err).split())})") from None
        _check_arrow_types(table.schema, schema, str(file))
        validate_columns(table, schema, where=str(file))


def _check_arrow_types(arrow_schema: pa.Schema, schema: TaskSchema, where: str) -> None:
    """Each column's stored Arrow type is the schema's (a drifted type fails later in load_dataset)."""
    expected = schema.features().arrow_schema
    for field in expected:
        if field.name in arrow_schema.names:
            got = arrow_schema.field(field.name).type
            if got != field.type:
                raise DatasetError(f"{where}: column {field.name!r} is stored as {got}, expected {field.type}")
