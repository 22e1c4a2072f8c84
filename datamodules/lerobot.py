"""LeRobot datasets out of weak-label-lfd folders (``weaklfd data export --format lerobot``), and the format both ways.

The LeRobot side is LeRobot's dataset format ``v3.0`` (``CODEBASE_VERSION`` of lerobot 0.4.x, the
format its ``LeRobotDataset`` reads; v2.1 datasets must be converted by LeRobot's own script
before it loads them). One exported task is one LeRobot dataset::

    LDIR/meta/info.json                               codebase_version, fps 10, robot_type pr2, features, splits
    LDIR/meta/stats.json                              per feature: min, max, mean, std, count, q01 .. q99
    LDIR/meta/tasks.parquet                           task string -> task_index (pandas index = the string)
    LDIR/meta/episodes/chunk-000/file-000.parquet     one row per episode: length, tasks, frame ranges,
                                                      weak_label, weak_group, split, demo_id, scene_id
    LDIR/data/chunk-000/file-000.parquet              one row per frame, one row group per episode
    LDIR/meta/robot.json                              weaklfd's robot metadata, when the source has one
    LDIR/README.md                                    a short card (what was exported, from which source)

A frame holds ``observation.state`` (the 7 joint positions, rad), ``observation.effort`` (the 7
joint efforts, N m), ``observation.images.scene`` and LeRobot's ``timestamp``, ``frame_index``,
``episode_index``, ``index`` and ``task_index``. Only the ``length`` true steps of a demonstration
become frames, never the padding. A weak-label-lfd demonstration has one scene image (the first
camera frame), so the camera is an *image* feature (PNG bytes in the parquet file, no video), the
same image in every frame of the episode. The weak label is the episode's task string
(``"dabbing soft"``) and, explicitly, the ``weak_label`` column of ``meta/episodes``; train episodes
come first and ``info.json``'s ``splits`` give both ranges (``{"train": "0:8", "test": "8:14"}``).

LeRobot itself is not needed, and not used: lerobot 0.4.4 pins ``torch<2.11``, ``datasets<5``,
``huggingface-hub<0.36`` and ``opencv-python-headless<4.13``; ``pip install --dry-run
lerobot==0.4.4`` beside weaklfd would replace torch 2.13 (CPU) by 2.10 (CUDA), datasets 5 by 4.8,
huggingface_hub 2 by 0.35, numpy 2.4 by 2.2 and OpenCV 5 by 4.12, so it is no optional extra of this
project. The documented layout is written and read with datasets, pyarrow and pandas; lerobot
0.4.4's own ``LeRobotDataset`` opens an export (episodes, frames, fps, splits, stats, task strings;
checked with its torchvision/accelerate imports stubbed out, since it cannot be installed here).

Import (:mod:`datamodules.lerobot_import`) reads such a dataset back into a weak-label-lfd folder.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import datasets
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from datamodules.build import encode_png
from datamodules.staging import check_replaceable, staged_folder
from datamodules.validate import validate_dataset_dir
from weaklfd.errors import DatasetError
from weaklfd.schema import IMAGE_SIZE, JOINT_NAMES, N_JOINTS, TASKS, TaskSchema, task_schema

CODEBASE_VERSION = "v3.0"
FPS = 10  # weak-label-lfd trajectories are sampled at 10 Hz
ROBOT_TYPE = "pr2"
CAMERA = "scene"
STATE, EFFORT, IMAGE_KEY = "observation.state", "observation.effort", f"observation.images.{CAMERA}"
INFO_PATH, STATS_PATH, TASKS_PATH = "meta/info.json", "meta/stats.json", "meta/tasks.parquet"
EPISODES_FILE = "meta/episodes/chunk-000/file-000.parquet"
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
ROBOT_FILE = "meta/robot.json"  # the weaklfd robot metadata, when the source folder has one (LeRobot ignores it)
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)  # the quantiles LeRobot's stats carry
INDEX_FEATURES = ("timestamp", "frame_index", "episode_index", "index", "task_index")
REPO_ID = re.compile(r"^[A-Za-z0-9][\w.-]*/[\w.-]+$")


def lerobot_features() -> dict[str, dict[str, Any]]:
    """The ``features`` of ``meta/info.json``: dtype, shape and names of every per-frame column."""
    scalar = {"shape": [1], "names": None}
    return {
        STATE: {"dtype": "float32", "shape": [N_JOINTS], "names": list(JOINT_NAMES)},
        EFFORT: {"dtype": "float32", "shape": [N_JOINTS], "names": list(JOINT_NAMES)},
        IMAGE_KEY: {"dtype": "image", "shape": [IMAGE_SIZE, IMAGE_SIZE, 3], "names": ["height", "width", "channels"]},
        "timestamp": {"dtype": "float32", **scalar},
        "frame_index": {"dtype": "int64", **scalar},
        "episode_index": {"dtype": "int64", **scalar},
        "index": {"dtype": "int64", **scalar},
        "task_index": {"dtype": "int64", **scalar},
    }


def _hf_features() -> datasets.Features:
    """The Hugging Face features LeRobot derives from ``lerobot_features`` (get_hf_features_from_features)."""
    out: dict[str, Any] = {}
    for key, ft in lerobot_features().items():
        if ft["dtype"] == "image":
            out[key] = datasets.Image()
        elif ft["shape"] == [1]:
            out[key] = datasets.Value(ft["dtype"])
        else:
            out[key] = datasets.List(datasets.Value(ft["dtype"]), length=ft["shape"][0])
    return datasets.Features(out)


def task_string(task: str, word: str) -> str:
    """The LeRobot task string of a demonstration with weak label ``word`` (``"dabbing soft"``)."""
    return f"{task} {word}"


def _vector_stats(x: np.ndarray) -> dict[str, list]:
    """(N, C) -> LeRobot's per-channel statistics (float64 lists; count is the number of frames)."""
    x = x.astype(np.float64)
    out = {k: fn(x, axis=0).tolist() for k, fn in (("min", np.min), ("max", np.max), ("mean", np.mean), ("std", np.std))}
    out["count"] = [int(len(x))]
    for q in QUANTILES:
        out[f"q{int(round(q * 100)):02d}"] = np.quantile(x, q, axis=0).tolist()
    return out


def _image_stats(images: np.ndarray, counts: np.ndarray) -> dict[str, list]:
    """(E, H, W, 3) uint8 scene images, each shown ``counts[e]`` frames -> per-channel stats in [0, 1], shape (3, 1, 1)."""
    px = images.astype(np.float64).reshape(len(images), -1, 3) / 255.0  # (E, H*W, 3)
    weights = np.repeat(counts.astype(np.float64), px.shape[1])
    flat = px.reshape(-1, 3)
    mean = np.average(flat, axis=0, weights=weights)
    std = np.sqrt(np.average((flat - mean) ** 2, axis=0, weights=weights))
    order = np.argsort(flat, axis=0)
    stats = {"min": flat.min(axis=0), "max": flat.max(axis=0), "mean": mean, "std": std}
    for q in QUANTILES:  # weighted quantile per channel: the first value whose cumulative weight reaches q
        stats[f"q{int(round(q * 100)):02d}"] = np.array([
            flat[order[np.searchsorted(np.cumsum(weights[order[:, c]]) / weights.sum(), q), c], c] for c in range(3)
        ])
    out = {k: v.reshape(3, 1, 1).tolist() for k, v in stats.items()}
    out["count"] = [int(counts.sum())]
    return out


def _card(task: str, source: str, n_train: int, n_test: int, frames: int) -> str:
    simulated = source == "simulated"
    origin = ("SIMULATED demonstrations from weaklfd's PR2 simulator (no real robot recorded them)" if simulated
              else "demonstrations imported into weaklfd from recordings")
    return (
        "---\nlicense: mit\ntags:\n- LeRobot\n- weaklfd\n" + ("- simulated\n" if simulated else "") + "---\n\n"
        f"# weak-label-lfd {task} (LeRobot {CODEBASE_VERSION})\n\n"
        f"{origin}, exported by `weaklfd data export --format lerobot`. {n_train} train and {n_test} test episodes, "
        f"{frames} frames at {FPS} Hz (only each demonstration's true steps, no padding).\n\n"
        "Each frame: `observation.state` (7 PR2 right-arm joint positions, rad), `observation.effort` (7 joint "
        f"efforts, N m), `{IMAGE_KEY}` (the demonstration's single 128x128 scene image, repeated in every frame). "
        "Each episode carries one weak label: its task string and the `weak_label` column of `meta/episodes`; "
        "`split` says train or test.\n"
    )


def _source_kind(data_dir: Path) -> str:
    from datamodules.validate import CARD_FILE, read_card_metadata

    try:
        tags = read_card_metadata(data_dir / CARD_FILE).get("tags", [])
    except (DatasetError, OSError):
        return "imported"
    return "simulated" if "simulated" in [str(t).lower() for t in (tags or [])] else "imported"


def _export_entry(relative: Path) -> bool:
    """Whether a path inside a LeRobot folder is one that an export writes."""
    text = relative.as_posix()
    return (text in ("README.md", "meta", "data", "meta/episodes", INFO_PATH, STATS_PATH, TASKS_PATH, ROBOT_FILE)
            or re.fullmatch(r"(meta/episodes|data)/chunk-\d{3}(/file-\d{3}\.parquet)?", text) is not None)


def _check_lerobot_target(out: Path, overwrite: bool) -> None:
    """Like check_target, for a LeRobot folder: replace only a folder an export wrote."""
    check_replaceable(out, overwrite, f"a LeRobot dataset (no {INFO_PATH})", lambda folder: (folder / INFO_PATH).is_file(),
                      _export_entry, "export")


def export_lerobot(data_dir: str | Path, out_dir: str | Path, task: str | None = None, overwrite: bool = False) -> Path:
    """Write one task of a weak-label-lfd folder as a LeRobot (v3.0) dataset.

    Args:
        data_dir: a weak-label-lfd dataset folder (validated first).
        out_dir: the LeRobot dataset folder to create.
        task: the config to export; None: the folder's only config (an error if it has both).
        overwrite: replace an existing export in ``out_dir`` once the new one is complete.

    Returns:
        The folder written.

    Raises:
        DatasetError: an invalid source, an ambiguous task or a refused target; nothing is written then.
    """
    from datamodules.datamodule import load_local

    data, out = Path(data_dir), Path(out_dir)
    if task is None:
        present = [t for t in TASKS if (data / t).is_dir()]
        if len(present) != 1:
            found = ", ".join(present) or "none"
            raise DatasetError(f"{data}: holds configs {found}; choose one with --task")
        task = present[0]
    try:
        schema = task_schema(task)
    except ValueError as err:
        raise DatasetError(str(err)) from None
    validate_dataset_dir(data, task)
    _check_lerobot_target(out, overwrite)
    splits = load_local(data, task)
    with staged_folder(out, lambda target: _check_lerobot_target(target, overwrite)) as tmp:
        info = _write_lerobot(tmp, splits, schema)
        robot = data / task / "robot.json"
        if robot.is_file():
            (tmp / ROBOT_FILE).write_bytes(robot.read_bytes())
        n_test = len(splits["test"]) if "test" in splits else 0
        card = _card(task, _source_kind(data), len(splits["train"]), n_test, info["total_frames"])
        (tmp / "README.md").write_text(card, encoding="utf-8")
    return out


def _write_lerobot(folder: Path, splits: Mapping[str, datasets.Dataset], schema: TaskSchema) -> dict[str, Any]:
    """Write data/, meta/episodes, meta/tasks, meta/stats and meta/info of one task into ``folder``; returns info."""
    episodes: dict[str, list] = {k: [] for k in (
        "episode_index", "tasks", "length", "data/chunk_index", "data/file_index", "dataset_from_index",
        "dataset_to_index", "meta/episodes/chunk_index", "meta/episodes/file_index",
        "weak_label", "weak_group", "split", "demo_id", "scene_id")}
    task_strings: list[str] = []
    states, efforts, images, split_ranges = [], [], [], {}
    index_columns: dict[str, list] = {k: [] for k in INDEX_FEATURES}
    data_file = folder / DATA_PATH.format(chunk_index=0, file_index=0)
    data_file.parent.mkdir(parents=True)
    arrow_schema = _hf_features().arrow_schema  # carries the datasets features as schema metadata
    total = 0
    # one row group per episode: its repeated scene image is dictionary-encoded once, not stored length times
    with pq.ParquetWriter(data_file, arrow_schema, dictionary_pagesize_limit=1 << 28) as writer:
        for split in ("train", "test"):
            if split not in splits:
                continue
            first = len(episodes["episode_index"])
            for row in splits[split].with_format("numpy"):
                e, length = len(episodes["episode_index"]), int(row["length"])
                word = schema.labels[int(row["label"])]
                text = task_string(schema.task, word)
                if text not in task_strings:
                    task_strings.append(text)
                image = np.asarray(row["image"], dtype=np.uint8)
                cols = {
                    STATE: np.asarray(row["joint_positions"], np.float32)[:length],  # (L, J), the padding dropped
                    EFFORT: np.asarray(row["joint_efforts"], np.float32)[:length],  # (L, J)
                    "timestamp": (np.arange(length) / FPS).astype(np.float32),
                    "frame_index": np.arange(length, dtype=np.int64),
                    "episode_index": np.full(length, e, np.int64),
                    "index": np.arange(total, total + length, dtype=np.int64),
                    "task_index": np.full(length, task_strings.index(text), np.int64),
                }
                table = pa.Table.from_pydict({
                    STATE: cols[STATE].tolist(), EFFORT: cols[EFFORT].tolist(),
                    IMAGE_KEY: [encode_png(image)] * length,
                    **{k: cols[k] for k in INDEX_FEATURES},
                }, schema=arrow_schema)
                writer.write_table(table, row_group_size=length)
                for key, value in (("episode_index", e), ("tasks", [text]), ("length", length), ("data/chunk_index", 0),
                                   ("data/file_index", 0), ("dataset_from_index", total),
                                   ("dataset_to_index", total + length), ("meta/episodes/chunk_index", 0),
                                   ("meta/episodes/file_index", 0), ("weak_label", word),
                                   ("weak_group", schema.group_of(word).name), ("split", split),
                                   ("demo_id", int(row["demo_id"])), ("scene_id", int(row["scene_id"]))):
                    episodes[key].append(value)
                states.append(cols[STATE])
                efforts.append(cols[EFFORT])
                images.append(image)
                for k in INDEX_FEATURES:
                    index_columns[k].append(cols[k])
                total += length
            split_ranges[split] = f"{first}:{len(episodes['episode_index'])}"
    lengths = np.asarray(episodes["length"])
    stats = {
        STATE: _vector_stats(np.concatenate(states)), EFFORT: _vector_stats(np.concatenate(efforts)),
        IMAGE_KEY: _image_stats(np.stack(images), lengths),
        **{k: _vector_stats(np.concatenate(v).astype(np.float64)[:, None]) for k, v in index_columns.items()},
    }
    (folder / EPISODES_FILE).parent.mkdir(parents=True)
    pd.DataFrame(episodes).to_parquet(folder / EPISODES_FILE, index=False)
    # LeRobot keeps its tasks as a DataFrame indexed by the task string, with a task_index column
    pd.DataFrame({"task_index": range(len(task_strings))}, index=task_strings).to_parquet(folder / TASKS_PATH)
    info = {
        "codebase_version": CODEBASE_VERSION, "robot_type": ROBOT_TYPE,
        "total_episodes": len(lengths), "total_frames": total, "total_tasks": len(task_strings),
        "chunks_size": 1000, "data_files_size_in_mb": 100, "video_files_size_in_mb": 200,
        "fps": FPS, "splits": split_ranges, "data_path": DATA_PATH, "video_path": None,
        "features": lerobot_features(),
    }
    (folder / INFO_PATH).write_text(json.dumps(info, indent=4) + "\n", encoding="utf-8")
    (folder / STATS_PATH).write_text(json.dumps(stats, indent=4) + "\n", encoding="utf-8")
    return info
