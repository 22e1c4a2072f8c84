"""A LeRobot dataset into a weak-label-lfd folder (``weaklfd data import SOURCE --format lerobot``).

Reads the ``v3.0`` layout :mod:`datamodules.lerobot` writes (and LeRobot's own datasets with an image
camera): a local folder, or a Hub dataset repo id fetched with ``huggingface_hub.snapshot_download``.
The result is a one-config weak-label-lfd folder packaged like :mod:`datamodules.importer`:
``object_px`` from the colour segmentation of the image, padding to 240 steps with each channel's last
value, ``sim_*`` columns NaN and ``sim_label_*`` -1, everything read and validated before the folder
appears atomically. Labels come from the episodes' ``weak_label`` (else the last word of their task
string), or from a ``recording,label[,split]`` CSV whose recording is the episode index.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from datamodules.importer import LocateFn, import_target, recording_row, write_imported
from datamodules.lerobot import CODEBASE_VERSION, EFFORT, FPS, IMAGE_KEY, INFO_PATH, REPO_ID, STATE, TASKS_PATH
from weaklfd.errors import DatasetError
from weaklfd.robot.metadata import imported_metadata
from weaklfd.schema import IMAGE_SIZE, N_JOINTS, T_STEPS, TaskSchema



def _resolve_source(source: str | Path) -> Path:
    """A local LeRobot folder as is; a Hub dataset repo id (``user/name``) downloaded; else one clear error."""
    path = Path(source)
    if path.is_dir():
        return path
    text = str(source)
    if path.exists() or not REPO_ID.match(text):
        raise DatasetError(f"{text}: no such LeRobot dataset folder (nor a Hub repo id user/name)")
    try:
        from huggingface_hub import snapshot_download

        return Path(snapshot_download(repo_id=text, repo_type="dataset"))
    except Exception as err:  # offline, unknown repo, no access: one line, whatever the cause
        reason = " ".join(str(err).split())[:200] or type(err).__name__
        raise DatasetError(f"{text}: not a local folder, and the Hub dataset could not be downloaded ({reason})") from None


def _read_info(root: Path) -> dict[str, Any]:
    path = root / INFO_PATH
    if not path.is_file():
        raise DatasetError(f"{root}: no {INFO_PATH}; not a LeRobot dataset")
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise DatasetError(f"{path}: not JSON ({' '.join(str(err).split())})") from None
    if not isinstance(info, dict) or not isinstance(info.get("features"), dict):
        raise DatasetError(f"{path}: no features mapping")
    version = info.get("codebase_version")
    if version != CODEBASE_VERSION:
        raise DatasetError(f"{path}: codebase_version {version!r}; only LeRobot {CODEBASE_VERSION} datasets are read "
                           "(convert older ones with LeRobot's conversion script)")
    if info.get("fps") != FPS:
        raise DatasetError(f"{path}: fps {info.get('fps')!r}; weak-label-lfd trajectories are sampled at {FPS} Hz")
    features = info["features"]
    for key, want in ((STATE, [N_JOINTS]), (EFFORT, [N_JOINTS])):
        if key not in features:
            raise DatasetError(f"{path}: no feature {key!r} (the {N_JOINTS} joint {'positions' if key == STATE else 'efforts'})")
        if list(features[key].get("shape", [])) != want:
            raise DatasetError(f"{path}: feature {key!r} has shape {features[key].get('shape')}, expected {want}")
    cameras = [k for k, ft in features.items() if k.startswith("observation.images.") and isinstance(ft, dict)]
    if not cameras:
        raise DatasetError(f"{path}: no observation.images.* feature (the scene image)")
    camera = IMAGE_KEY if IMAGE_KEY in cameras else cameras[0]
    if features[camera].get("dtype") != "image":
        raise DatasetError(f"{path}: {camera} is stored as {features[camera].get('dtype')!r}; only image features are read "
                           "(a video-encoded camera is not)")
    info["_camera"] = camera
    return info


def _read_parquets(root: Path, folder: str, columns: list[str] | None = None, first_frames: bool = False) -> pd.DataFrame:
    """The rows of ``<root>/<folder>/chunk-*/file-*.parquet`` (only ``columns``; only frame 0 of each
    episode with ``first_frames``, filtered while reading so the repeated images are never all in memory)."""
    files = sorted((root / folder).glob("chunk-*/file-*.parquet"))
    if not files:
        raise DatasetError(f"{root}: no {folder}/chunk-*/file-*.parquet files")
    parts = []
    try:
        for f in files:
            names = pq.read_schema(f).names
            missing = [c for c in columns or () if c not in names]
            if missing:
                raise DatasetError(f"{f}: no column {missing[0]!r}")
            filters = [("frame_index", "=", 0)] if first_frames else None
            parts.append(pq.read_table(f, columns=columns, filters=filters).to_pandas())
    except (OSError, ValueError, KeyError, pa.ArrowException) as err:  # pyarrow's errors derive from these
        raise DatasetError(f"{root / folder}: unreadable parquet ({' '.join(str(err).split())[:200]})") from None
    return pd.concat(parts, ignore_index=True)


def read_label_csv(path: str | Path) -> dict[int, tuple[str, str | None]]:
    """``recording,label[,split]`` rows (recording = the LeRobot episode index) -> {episode: (label, split)}."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: no such labels file")
    out: dict[int, tuple[str, str | None]] = {}
    try:
        with path.open(encoding="utf-8-sig", newline="") as f:
            for n, row in enumerate(csv.reader(f), start=1):
                cells = [c.strip() for c in row]
                if not cells or not any(cells) or (n == 1 and cells[0].lower() == "recording"):
                    continue  # blank line or header
                if len(cells) not in (2, 3):
                    raise DatasetError(f"{path}:{n}: expected recording,label[,split], got {len(cells)} fields")
                try:
                    episode = int(cells[0])
                except ValueError:
                    raise DatasetError(f"{path}:{n}: recording {cells[0]!r} is not an episode index") from None
                if episode in out:
                    raise DatasetError(f"{path}:{n}: episode {episode} labelled twice")
                out[episode] = (cells[1], cells[2] if len(cells) == 3 and cells[2] else None)
    except UnicodeDecodeError as err:
        raise DatasetError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    return out


def _decode_image(value: Any, where: str) -> np.ndarray:
    data = value.get("bytes") if isinstance(value, Mapping) else None
    if not data:
        raise DatasetError(f"{where}: the image holds no embedded bytes")
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None or image.dtype != np.uint8 or image.ndim != 3 or image.shape != (IMAGE_SIZE, IMAGE_SIZE, 3):
        shape = None if image is None else image.shape
        raise DatasetError(f"{where}: image of shape {shape}, expected {IMAGE_SIZE}x{IMAGE_SIZE} RGB uint8")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


EPISODE_EXTRAS = ("tasks", "weak_label", "split", "demo_id", "scene_id")  # optional meta/episodes columns read


def _has(root: Path, column: str) -> bool:
    files = sorted((root / "meta/episodes").glob("chunk-*/file-*.parquet"))
    try:
        return bool(files) and column in pq.read_schema(files[0]).names
    except (OSError, ValueError, pa.ArrowException):
        return False  # _read_parquets names the unreadable file


def _split_of(episode: int, info: Mapping[str, Any]) -> str | None:
    for name, span in (info.get("splits") or {}).items():
        try:
            lo, hi = (int(v) for v in str(span).split(":"))
        except ValueError:
            continue
        if lo <= episode < hi and name in ("train", "test"):
            return name
    return None


def _episode_row(index: int, episode: int, frames: pd.DataFrame, image_value: Any, meta: Mapping[str, Any], word: str,
                 schema: TaskSchema, locate_fn: LocateFn, where: str) -> dict[str, Any]:
    """One episode's frames -> a row of the task's schema (as datamodules.importer builds it)."""
    frames = frames.sort_values("frame_index")
    length = len(frames)
    if length == 0 or length > T_STEPS:
        raise DatasetError(f"{where}: episode {episode} has {length} frames; expected 1 .. {T_STEPS}")
    positions = np.stack(frames[STATE].to_numpy()).astype(np.float32)  # (L, J)
    efforts = np.stack(frames[EFFORT].to_numpy()).astype(np.float32)  # (L, J)
    if not (np.isfinite(positions).all() and np.isfinite(efforts).all()):
        raise DatasetError(f"{where}: episode {episode} holds NaN or inf joint values")
    try:
        schema.group_of(word)  # a word of the task's vocabulary
    except ValueError as err:
        raise DatasetError(f"{where}: episode {episode}: {err}") from None
    image = _decode_image(image_value, f"{where}: episode {episode}")
    return recording_row(int(meta.get("demo_id", index)), int(meta.get("scene_id", episode)), image, positions, efforts, word,
                         schema, locate_fn, f"{where}: episode {episode}'s image")


def import_lerobot(
    source: str | Path,
    task: str,
    out_dir: str | Path,
    labels: str | Path | None = None,
    overwrite: bool = False,
    locate_fn: LocateFn | None = None,
) -> Path:
    """Read a LeRobot (v3.0) dataset and package it as a one-config weak-label-lfd folder.

    Args:
        source: a local LeRobot dataset folder, or a Hub dataset repo id (downloaded first).
        task: the config to write (dabbing or pouring); labels must be of its vocabulary.
        out_dir: the dataset folder to create.
        labels: a ``recording,label[,split]`` CSV (recording = episode index) that labels every episode;
            None: each episode's ``weak_label`` (else the last word of its task string), split from
            ``meta/episodes`` or ``info.json``'s ``splits`` (train where neither says).
        overwrite: replace an existing ``out_dir`` (only after the new folder is complete).
        locate_fn: ``(image, colour) -> (u, v)``; weaklfd.metrics.segmentation.object_centroid if None.

    Returns:
        The folder written.

    Raises:
        DatasetError: naming the file or episode and the problem; nothing is written then.
    """
    schema, out = import_target(task, out_dir, overwrite)
    csv_labels = read_label_csv(labels) if labels is not None else None
    root = _resolve_source(source)
    info = _read_info(root)
    camera = info["_camera"]
    frames = _read_parquets(root, "data", [STATE, EFFORT, "episode_index", "frame_index", "task_index"])
    firsts = _read_parquets(root, "data", [camera, "episode_index"], first_frames=True)
    images = dict(zip(firsts["episode_index"].astype(int), firsts[camera]))  # episode -> its first frame's image
    episodes = _read_parquets(root, "meta/episodes", ["episode_index"] + [c for c in EPISODE_EXTRAS if _has(root, c)])
    tasks = pd.read_parquet(root / TASKS_PATH) if (root / TASKS_PATH).is_file() else None
    locate_fn = locate_fn or _default_locate()
    by_episode = dict(tuple(frames.groupby("episode_index", sort=True)))
    splits: dict[str, dict[str, list]] = {s: {name: [] for name in schema.features()} for s in ("train", "test")}
    where = str(root)
    for index, meta in enumerate(episodes.sort_values("episode_index").to_dict("records")):
        episode = int(meta["episode_index"])
        if csv_labels is not None:
            if episode not in csv_labels:
                raise DatasetError(f"{labels}: no label for episode {episode}")
            word, split = csv_labels[episode]
        else:
            word, split = meta.get("weak_label"), meta.get("split")
            if not isinstance(word, str) or not word:
                texts = list(meta.get("tasks") if meta.get("tasks") is not None else [])
                if not texts and tasks is not None and episode in by_episode:
                    first = int(by_episode[episode]["task_index"].iloc[0])
                    texts = [t for t, i in zip(tasks.index, tasks["task_index"]) if int(i) == first]
                if not texts:
                    raise DatasetError(f"{where}: episode {episode} has no weak_label and no task string; give --labels")
                word = str(texts[0]).split()[-1]
        split = split if isinstance(split, str) and split else (_split_of(episode, info) or "train")
        if split not in ("train", "test"):
            raise DatasetError(f"{where}: episode {episode} has split {split!r}, expected train or test")
        if episode not in by_episode:
            raise DatasetError(f"{where}: episode {episode} has no frames in data/")
        if episode not in images:
            raise DatasetError(f"{where}: episode {episode} has no frame 0 (its scene image)")
        row = _episode_row(index, episode, by_episode[episode], images[episode], meta, word, schema, locate_fn, where)
        for name, value in row.items():
            splits[split][name].append(value)
    if csv_labels is not None and (extra := sorted(set(csv_labels) - {int(e) for e in episodes["episode_index"]})):
        raise DatasetError(f"{labels}: episode {extra[0]} is not in {where}")
    if not splits["train"]["demo_id"]:
        raise DatasetError(f"{where}: no train episodes")
    try:
        meta = imported_metadata(root / "meta")  # meta/robot.json, when a weaklfd export wrote one
    except ValueError as err:
        raise DatasetError(str(err)) from None
    return write_imported(splits, task, out, overwrite, meta, where)


def _default_locate() -> LocateFn:
    from weaklfd.metrics.segmentation import object_centroid

    return object_centroid
