"""Build the weak-label-lfd dataset folder from weaklfd's simulator, atomically.

The folder loads offline with ``datasets.load_dataset("weak-label-lfd", "dabbing")``::

    weak-label-lfd/README.md                          dataset card: configs, features, prose
    weak-label-lfd/<task>/train-00000-of-00001.parquet
    weak-label-lfd/<task>/test-00000-of-00001.parquet
    weak-label-lfd/<task>/stats.json                  per-channel min/max/mean/std over train
    weak-label-lfd/<task>/robot.json                  sampling rate, camera, joints (weaklfd.robot.metadata)
    weak-label-lfd/<task>/agreement.json              the demonstrators' reference shares (weaklfd.sim.reference)

Everything is written into ``<out>.tmp-<pid>`` and renamed into place only once complete and
validated, so an interrupted build leaves nothing behind. Command: ``weaklfd data build``.
"""

from __future__ import annotations

import functools
import inspect
import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import datasets
import numpy as np
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from datamodules.card import SplitSummary, render_card
from datamodules.staging import check_replaceable, staged_folder
from datamodules.validate import CARD_FILE, JOINT_COLUMNS, STATS_FILE, validate_columns, validate_dataset_dir
from weaklfd.errors import DatasetError, WeakLFDError
from weaklfd.limits import MAX_SCENE_REFERENCE
from weaklfd.robot.metadata import write_metadata
from weaklfd.schema import JOINT_NAMES, METADATA_FILE, REFERENCE_FILE, REFERENCE_PER_LABEL, REFERENCE_SCENE_DEMOS, T_STEPS, TASKS, VARIABILITIES, TaskSchema, task_schema
from weaklfd.sim.demonstrations import check_demos_per_label, recording_metadata
from weaklfd.sim.labels import check_cooccurrence

SPLITS = ("train", "test")
SimulateFn = Callable[..., Mapping[str, Mapping[str, Sequence]]]
Columns = Mapping[str, Sequence]


def encode_png(image: np.ndarray) -> dict[str, Any]:
    """(H, W, 3) uint8 RGB -> an Image-feature value holding deterministic PNG bytes."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2BGR))
    if not ok:
        raise DatasetError("OpenCV could not encode an image as PNG")
    return {"bytes": buf.tobytes(), "path": None}


def _sig(x: float) -> float:
    return float(f"{x:.9g}")  # 9 significant digits: exact enough for float32 data, stable text


def channel_stats(train: Columns) -> dict[str, Any]:
    """Per-channel min/max/mean/std (float64, population std) of the joint arrays of a train split."""
    stats: dict[str, Any] = {}
    for name in JOINT_COLUMNS:
        x = np.stack([np.asarray(v, dtype=np.float64) for v in train[name]]).reshape(-1, len(JOINT_NAMES))  # (N*T, J)
        stats[name] = {
            key: [_sig(v) for v in fn(x, axis=0)]
            for key, fn in (("min", np.min), ("max", np.max), ("mean", np.mean), ("std", np.std))
        }
    stats["channels"] = {name: list(JOINT_NAMES) for name in JOINT_COLUMNS}
    stats["units"] = {"joint_positions": "rad", "joint_efforts": "N m"}
    stats["computed_over"] = f"train split, all {T_STEPS} padded steps"
    return stats


def write_split(columns: Columns, schema: TaskSchema, path: Path) -> SplitSummary:
    """Encode one validated split and write it as a parquet file."""
    features = schema.features()
    cols = {name: list(columns[name]) for name in features}
    cols["image"] = [encode_png(im) if isinstance(im, np.ndarray) else im for im in cols["image"]]
    ds = datasets.Dataset.from_dict(cols, features=features)
    path.parent.mkdir(parents=True, exist_ok=True)
    quiet = not datasets.utils.are_progress_bars_disabled()
    if quiet:  # datasets' own tqdm bar would interleave with ours
        datasets.utils.disable_progress_bars()
    try:
        ds.to_parquet(str(path))
    finally:
        if quiet:
            datasets.utils.enable_progress_bars()
    return SplitSummary(num_examples=len(ds), num_bytes=int(ds.data.nbytes), file_bytes=path.stat().st_size)


def write_folder(
    folder: Path,
    splits_by_task: Mapping[str, Mapping[str, Columns]],
    source: str = "simulated",
    seed: int | None = 0,
    heuristic_thresholds: Mapping[str, Any] | None = None,
    metadata_by_task: Mapping[str, Mapping[str, Any]] | None = None,
    reference_by_task: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, dict[str, SplitSummary]]:
    """Write parquet files, stats, the robot metadata and the card of already validated splits into ``folder``.

    Args:
        folder: an empty (staging) folder.
        splits_by_task: task -> split -> columns; empty splits are left out (and out of the card).
        source: ``simulated`` or ``imported``, for the card.
        seed: the simulator seed, for the card.
        heuristic_thresholds: passed to :func:`datamodules.card.render_card`.
        metadata_by_task: task -> the ``robot.json`` content (:mod:`weaklfd.robot.metadata`), written
            beside ``stats.json``; a task without one gets no file.
        reference_by_task: task -> the demonstrators' reference shares (:mod:`weaklfd.sim.reference`),
            written as ``agreement.json``; a task without one gets no file.
    """
    metadata_by_task = metadata_by_task or {}
    reference_by_task = reference_by_task or {}
    summaries: dict[str, dict[str, SplitSummary]] = {}
    for task, splits in splits_by_task.items():
        schema = task_schema(task)
        summaries[task] = {}
        for split in SPLITS:
            if split in splits and len(splits[split]["demo_id"]) > 0:
                path = folder / task / f"{split}-00000-of-00001.parquet"
                summaries[task][split] = write_split(splits[split], schema, path)
        stats = channel_stats(splits["train"])
        (folder / task / STATS_FILE).write_text(json.dumps(stats, indent=2) + "\n", encoding="utf-8")
        if task in metadata_by_task:
            write_metadata(folder / task, dict(metadata_by_task[task]))
        if task in reference_by_task:
            text = json.dumps(reference_by_task[task], indent=2, allow_nan=False) + "\n"
            (folder / task / REFERENCE_FILE).write_text(text, encoding="utf-8")
    card = render_card(summaries, source=source, seed=seed, heuristic_thresholds=heuristic_thresholds,
                       metadata_by_task=metadata_by_task)
    (folder / CARD_FILE).write_text(card, encoding="utf-8")
    return summaries


def check_target(out_dir: Path, overwrite: bool) -> None:
    """DatasetError when ``out_dir`` may not be (re)placed by a new dataset folder: it exists without
    ``--overwrite``, or it holds anything a dataset build or import does not write (a user's files)."""
    check_replaceable(out_dir, overwrite, f"a dataset folder (no {CARD_FILE})", lambda folder: (folder / CARD_FILE).is_file(),
                      _dataset_entry, "dataset build")


def _dataset_entry(relative: Path) -> bool:
    """Whether a path inside a dataset folder is one that a build or import writes."""
    parts = relative.parts
    if len(parts) == 1:
        return parts[0] in (CARD_FILE, ".gitattributes") or parts[0] in TASKS
    return (len(parts) == 2 and parts[0] in TASKS
            and (parts[1] in (STATS_FILE, METADATA_FILE, REFERENCE_FILE) or parts[1].endswith(".parquet")))


def _default_simulate() -> SimulateFn:
    try:
        from weaklfd.sim import simulate
    except ImportError as err:
        raise WeakLFDError(f"the simulator is not available ({err})") from None
    return simulate


def simulate_task(
    task: str, seed: int, simulate_fn: SimulateFn, on_progress: Callable[[int], None] | None = None
) -> dict[str, Columns]:
    """Run the simulator for one task and validate what it returned."""
    schema = task_schema(task)
    splits = simulate_fn(task, seed, on_progress=on_progress)
    if not isinstance(splits, Mapping) or "train" not in splits or set(splits) - set(SPLITS):
        keys = ", ".join(map(str, splits)) if isinstance(splits, Mapping) else type(splits).__name__
        raise DatasetError(f"simulated {task}: expected splits train and test, got {keys}")
    for split, columns in splits.items():
        validate_columns(columns, schema, where=f"simulated {task}/{split}")
    return dict(splits)


def build_dataset(
    out_dir: str | Path = "weak-label-lfd",
    seed: int = 0,
    tasks: Sequence[str] = ("dabbing", "pouring"),
    overwrite: bool = False,
    simulate_fn: SimulateFn | None = None,
    progress: bool = True,
    heuristic_thresholds: Mapping[str, Any] | None = None,
    variability: str = "realistic",
    demos_per_label: int | None = None,
    cooccurrence: str = "random",
    reference_per_label: int = REFERENCE_PER_LABEL,
    reference_scene_demos: int = REFERENCE_SCENE_DEMOS,
) -> Path:
    """Simulate every task and write the dataset folder.

    Args:
        out_dir: the dataset folder to create.
        seed: simulator seed; the same seed gives byte-identical files.
        tasks: configs to build (dabbing, pouring).
        overwrite: replace an existing ``out_dir`` (only after the new folder is complete).
        simulate_fn: ``simulate(task, seed, on_progress=None)``; weaklfd.sim.simulate if None.
        progress: show a rich progress bar on stderr, one bar per config.
        heuristic_thresholds: thresholds listed in the card; the paper's values if None.
        variability: the simulated demonstrators, ``realistic`` (default) or ``clean``; passed to
            the default simulator (a given ``simulate_fn`` is called as is).
        demos_per_label: train demonstrations per label of every task (None: the paper's, 10 for
            dabbing and 20 for pouring); the test split is the same whatever the number. Recorded
            in ``robot.json`` and the card when given.
        cooccurrence: ``random`` (default) or ``balanced``: how the train demonstrations' unlabelled
            groups are drawn (weaklfd.sim.labels); default simulator only; recorded when balanced.
        reference_per_label: demonstrations per label of the demonstrators' reference simulation
            (``<task>/agreement.json``, :mod:`weaklfd.sim.reference`); 0 writes none. Default simulator only.
        reference_scene_demos: about how many demonstrations the reference in the build's own test scenes
            simulates (``test_scenes`` of agreement.json); 0: none. Written with the reference only.

    Returns:
        The folder written.

    Raises:
        DatasetError: ``out_dir`` exists without ``overwrite``, an unknown task, or the simulator
            returned rows that do not match the schema (nothing is written then).
    """
    out = Path(out_dir)
    tasks = list(dict.fromkeys(tasks))
    if not tasks:
        raise DatasetError("no task to build")
    for task in tasks:
        try:
            task_schema(task)
        except ValueError as err:
            raise DatasetError(str(err)) from None

    if variability not in VARIABILITIES:
        raise DatasetError(f"unknown variability {variability!r}; choices are: {', '.join(VARIABILITIES)}")
    if demos_per_label is not None:
        try:
            check_demos_per_label(demos_per_label)
        except ValueError as err:
            raise DatasetError(str(err)) from None

    try:
        check_cooccurrence(cooccurrence)
    except ValueError as err:
        raise DatasetError(str(err)) from None
    check_target(out, overwrite)  # fail before minutes of simulation
    if simulate_fn is None:
        simulate_fn = _default_simulate()
        params = inspect.signature(simulate_fn).parameters
        if "variability" in params or any(p.kind is p.VAR_KEYWORD for p in params.values()):  # a stand-in may not take it
            simulate_fn = functools.partial(simulate_fn, variability=variability)
            if demos_per_label is not None:
                simulate_fn = functools.partial(simulate_fn, demos_per_label=demos_per_label)
            if cooccurrence != "random":
                simulate_fn = functools.partial(simulate_fn, cooccurrence=cooccurrence)
    elif demos_per_label is not None or cooccurrence != "random":
        raise DatasetError("demos_per_label and cooccurrence are passed to the default simulator only; give them to your simulate_fn")
    else:
        reference_per_label = 0  # the reference is a simulation of the default simulator's demonstrators
    if reference_per_label:
        try:
            check_demos_per_label(reference_per_label)
        except ValueError as err:
            raise DatasetError(f"reference: {err}") from None
    n = reference_scene_demos
    if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= MAX_SCENE_REFERENCE:
        raise DatasetError(f"reference in the test scenes: demonstrations must be an integer from 0 to {MAX_SCENE_REFERENCE}, got {n!r}")

    metadata = {task: recording_metadata(task, variability, cooccurrence) for task in tasks}
    if demos_per_label is not None:
        for task in tasks:
            metadata[task]["demos_per_label"] = demos_per_label
    bar = Progress(
        TextColumn("{task.description:>17}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=Console(stderr=True), disable=not progress,
    )
    with staged_folder(out, lambda target: check_target(target, overwrite)) as tmp, bar:
        splits_by_task, references = {}, {}
        for task in tasks:
            schema = task_schema(task)
            train = schema.num_train if demos_per_label is None else demos_per_label * len(schema.labels)
            bar_id = bar.add_task(task, total=train + schema.test_scenes * len(schema.labels))
            splits_by_task[task] = simulate_task(task, seed, simulate_fn, lambda k, i=bar_id: bar.advance(i, k))
            if reference_per_label:
                from weaklfd.sim.reference import reference_agreement, scene_reference_agreement, scene_reference_size

                efforts = channel_stats(splits_by_task[task]["train"])["joint_efforts"]
                ref_id = bar.add_task(f"{task} reference", total=reference_per_label * len(schema.labels))
                references[task] = reference_agreement(task, efforts["min"], efforts["max"], seed, variability, cooccurrence,
                                                       reference_per_label, lambda k, i=ref_id: bar.advance(i, k))
                if reference_scene_demos:
                    scene_id = bar.add_task(f"{task} in test scenes", total=scene_reference_size(schema, reference_scene_demos))
                    references[task]["test_scenes"] = scene_reference_agreement(
                        task, efforts["min"], efforts["max"], seed, variability, reference_scene_demos,
                        lambda k, i=scene_id: bar.advance(i, k))
        write_folder(tmp, splits_by_task, source="simulated", seed=seed, heuristic_thresholds=heuristic_thresholds,
                     metadata_by_task=metadata, reference_by_task=references)
        validate_dataset_dir(tmp)
    return out
