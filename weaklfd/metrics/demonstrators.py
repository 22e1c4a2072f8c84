"""How often the heuristics agree with the demonstrators: the score of a model that copied them exactly.

A simulated demonstration carries its demonstrator's intent for every concept group
(``sim_label_<group>``); an imported recording carries only its weak label, which is then the
intent of its own group (the others unknown, ``-1``, and left out). Judging the demonstrations themselves with the heuristics gives, per group,
per label and per composition of the composed groups, the share whose heuristic class is the intended
one. A model that generated exactly the demonstrators' trajectories would score these shares in
:mod:`weaklfd.evaluation`, so they bound what a generated label can reach on that data (the clean
build's are all 1; the realistic build's are not). It is a reference, not a bound: a model that
generates the typical demonstration of a label can beat it.

Example:
    >>> out = demonstrator_agreement("weak-label-lfd", "dabbing")  # doctest: +SKIP
    >>> out["labels"]["hard"]["share"], out["compositions"]["hard long fast"]["rows"]  # doctest: +SKIP
    (0.93, 19)
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import torch

from datamodules.datamodule import load_local
from weaklfd.metrics import HeuristicLabeler
from weaklfd.metrics.heuristics import heuristic_geometry
from weaklfd.robot.metadata import load_metadata
from weaklfd.schema import COMPOSED_GROUPS, METADATA_FILE, SIM_PREFIX, task_schema


def _share(hits: np.ndarray) -> dict:
    return {"share": float(hits.mean()) if len(hits) else None, "rows": int(len(hits))}


def demonstrator_agreement(path: str | Path, task: str, splits: tuple[str, ...] = ("train", "test")) -> dict:
    """Heuristic classes of a dataset folder's demonstrations against their demonstrators' intent.

    Args:
        path: local dataset folder (``weaklfd data build`` or ``data import`` output with ``sim_label_*``).
        task: ``dabbing`` or ``pouring``.
        splits: the splits pooled.

    Returns:
        ``{"rows", "groups": {group: {share, rows}}, "labels": {label: {share, rows}},
        "compositions": {"w1 w2 w3": {share, rows}}}``: ``share`` is the fraction of the demonstrations
        intended as that label (all labels of the composition) that the heuristics judge so.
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
    truth, pred = np.concatenate(truth), np.concatenate(pred)
    hit = truth == pred  # (N, G)
    out = {"rows": int(len(truth)), "groups": {}, "labels": {}, "compositions": {}}
    for j, group in enumerate(schema.groups):
        out["groups"][group.name] = _share(hit[truth[:, j] >= 0, j])
        for k, word in enumerate(group.labels):
            out["labels"][word] = _share(hit[truth[:, j] == k, j])
    composed = [schema.group_index(name) for name in COMPOSED_GROUPS[task]]
    for combo in itertools.product(*(range(len(schema.groups[j].labels)) for j in composed)):
        mask = (truth[:, composed] == np.array(combo)).all(axis=1)
        name = " ".join(schema.groups[j].labels[k] for j, k in zip(composed, combo))
        out["compositions"][name] = _share(hit[mask][:, composed].all(axis=1))
    return out
