"""How often the heuristics agree with the demonstrators: the score of a model that copied them exactly.

A simulated demonstration carries its demonstrator's intent for every concept group
(``sim_label_<group>``); an imported recording carries only its weak label, which is then the
intent of its own group (the others unknown, ``-1``, and left out). Judging the demonstrations themselves with the heuristics gives, per group,
per label, per composition of the composed groups and per composition of a spatial label with them
(``composition_spatial``, dabbing's "left hard long fast"), the share whose heuristic classes are the
intended ones. A model that generated exactly the demonstrators' trajectories would score these shares in
:mod:`weaklfd.evaluation`, so they are its reference: ``weaklfd evaluate`` reports every generated label
and composition beside them, and the ratio model / demonstrators (the clean build's shares are all 1; the
realistic build's are not). It is a reference, not a bound: a model that generates the typical demonstration
of a label can beat it.

The reference of a simulated build comes from a larger simulation of the same demonstrators
(:data:`weaklfd.schema.REFERENCE_PER_LABEL` per label, :mod:`weaklfd.sim.reference`), written by ``weaklfd data build`` as
``<task>/agreement.json``, so that a composition is not judged on the 5-15 rows a paper-sized build holds of it;
:func:`load_reference` falls back to the dataset's own rows where that file is absent (imported recordings).

Example:
    >>> out = demonstrator_agreement("weak-label-lfd", "dabbing")  # doctest: +SKIP
    >>> out["labels"]["hard"]["share"], out["compositions"]["hard long fast"]["rows"]  # doctest: +SKIP
    (0.93, 19)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from datamodules.datamodule import load_local
from weaklfd.errors import DatasetError
from weaklfd.limits import read_json_file
from weaklfd.metrics import HeuristicLabeler
from weaklfd.metrics.agreement import agreement, composition_name, compositions
from weaklfd.metrics.heuristics import heuristic_geometry
from weaklfd.robot.metadata import load_metadata
from weaklfd.schema import METADATA_FILE, REFERENCE_FILE, SIM_PREFIX, TaskSchema, task_schema


def demonstrator_agreement(path: str | Path, task: str, splits: tuple[str, ...] = ("train", "test")) -> dict:
    """Heuristic classes of a dataset folder's demonstrations against their demonstrators' intent.

    Args:
        path: local dataset folder (``weaklfd data build`` or ``data import`` output with ``sim_label_*``).
        task: ``dabbing`` or ``pouring``.
        splits: the splits pooled.

    Returns:
        :func:`~weaklfd.metrics.agreement.agreement`'s dict, and ``source``: which rows were judged.
    """
    schema = task_schema(task)
    stats = json.loads((Path(path) / task / "stats.json").read_text())["joint_efforts"]
    has_metadata = (Path(path) / task / METADATA_FILE).is_file()  # imported recordings may have none: the defaults
    geometry = heuristic_geometry(load_metadata(path, task)) if has_metadata else {}  # the data's own camera and arm
    labeler = HeuristicLabeler(task, torch.tensor(stats["min"]), torch.tensor(stats["max"]), **geometry)
    truth, pred = [], []
    for split in splits:
        rows = load_local(path, task, split=split).with_format("numpy")[:]
        pred.append(labeler(torch.from_numpy(rows["joint_positions"]).double(), torch.from_numpy(rows["joint_efforts"]),
                            torch.from_numpy(rows["object_px"])).numpy())
        known = np.stack([rows[SIM_PREFIX + "label_" + g.name] for g in schema.groups], axis=1)  # -1: unknown
        word = [schema.labels[k] for k in rows["label"]]
        weak_group = np.array([schema.groups.index(schema.group_of(w)) for w in word])
        weak_label = np.array([schema.group_of(w).labels.index(w) for w in word])
        rows_ = np.arange(len(known))
        known[rows_, weak_group] = np.where(known[rows_, weak_group] < 0, weak_label, known[rows_, weak_group])
        truth.append(known)
    out = agreement(schema, np.concatenate(truth), np.concatenate(pred))
    return {"source": f"the dataset's own {' and '.join(splits)} rows", **out}


def load_reference(path: str | Path, task: str) -> dict:
    """The demonstrators' reference shares of a dataset folder: its build's ``<task>/agreement.json``
    (:mod:`weaklfd.sim.reference`) where there is one, else :func:`demonstrator_agreement` of its own rows."""
    file = Path(path) / task / REFERENCE_FILE
    if file.is_file():
        return check_reference(read_json_file(file, "the demonstrators' reference"), task_schema(task), file)
    return demonstrator_agreement(path, task)


def check_reference(reference, schema: TaskSchema, where) -> dict:
    """``reference`` if it is an agreement dict of ``schema``'s labels and compositions; DatasetError naming the
    first fault otherwise."""
    def fault(what: str):
        raise DatasetError(f"{where}: {what}; rebuild it with weaklfd data build")

    if not isinstance(reference, dict):
        fault("not a JSON object")
    expected = {"labels": list(schema.labels), "compositions": [composition_name(schema, g, c) for g, c in compositions(schema)]}
    for part, names in expected.items():
        entries = reference.get(part)
        if not isinstance(entries, dict) or set(entries) != set(names):
            fault(f"'{part}' should hold {', '.join(names)}")
    for part in ("labels", "compositions", "composition_spatial"):
        for name, entry in (reference.get(part) or {}).items():
            share = entry.get("share") if isinstance(entry, dict) else "missing"
            if share is not None and (isinstance(share, bool) or not isinstance(share, (int, float)) or not 0 <= share <= 1):
                fault(f"{part} {name!r}: share should be a number from 0 to 1 or null, got {share!r}")
    if "test_scenes" in reference:  # the same demonstrators in the build's test scenes (weaklfd.sim.reference)
        if "test_scenes" in (reference["test_scenes"] or {}):
            fault("'test_scenes' should not hold another 'test_scenes'")
        check_reference(reference["test_scenes"], schema, f"{where} (test_scenes)")
    return reference
