"""The shares of intended labels the heuristics judge so: per group, label, composition and spatial composition.

The arithmetic behind :mod:`weaklfd.metrics.demonstrators` (a dataset's own rows) and :mod:`weaklfd.sim.reference`
(a build's reference simulation), and the names of the compositions the evaluation generates.
"""

from __future__ import annotations

import itertools

import numpy as np

from weaklfd.schema import COMPOSED_GROUPS, TaskSchema

SPATIAL = "spatial"


def _share(hits: np.ndarray) -> dict:
    return {"share": float(hits.mean()) if len(hits) else None, "rows": int(len(hits))}


def spatial_composed_groups(schema: TaskSchema) -> list[int]:
    """The spatial groups that are not among the task's composed groups (dabbing: lateral, depth; pouring: none,
    its cup is composed already): each of their labels is also composed with every composition."""
    composed = set(COMPOSED_GROUPS[schema.task])
    return [j for j, g in enumerate(schema.groups) if g.modality == SPATIAL and g.name not in composed]


def composition_name(schema: TaskSchema, groups: list[int], combo: tuple[int, ...]) -> str:
    """"w1 w2 w3": the labels of a composition, in ``groups`` order."""
    return " ".join(schema.groups[j].labels[k] for j, k in zip(groups, combo))


def compositions(schema: TaskSchema, spatial: bool = False) -> list[tuple[list[int], tuple[int, ...]]]:
    """Every composition as (group indices, label indices): one label of each composed group; with ``spatial``,
    one label of a spatial group (:func:`spatial_composed_groups`) in front of each of those."""
    composed = [schema.group_index(name) for name in COMPOSED_GROUPS[schema.task]]
    combos = list(itertools.product(*(range(len(schema.groups[j].labels)) for j in composed)))
    if not spatial:
        return [(composed, combo) for combo in combos]
    return [([j, *composed], (l, *combo)) for j in spatial_composed_groups(schema)
            for l in range(len(schema.groups[j].labels)) for combo in combos]


def agreement(schema: TaskSchema, truth: np.ndarray, pred: np.ndarray) -> dict:
    """The shares of intended labels (``truth`` (N, G), -1 unknown) that the heuristics judged so (``pred`` (N, G)).

    Returns:
        ``{"rows", "groups": {group: {share, rows}}, "labels": {label: {share, rows}},
        "compositions": {"w1 w2 w3": {share, rows}}, "composition_spatial": {"s w1 w2 w3": {share, rows}}}``.
    """
    hit = truth == pred  # (N, G)
    out = {"rows": int(len(truth)), "groups": {}, "labels": {}, "compositions": {}, "composition_spatial": {}}
    for j, group in enumerate(schema.groups):
        out["groups"][group.name] = _share(hit[truth[:, j] >= 0, j])
        for k, word in enumerate(group.labels):
            out["labels"][word] = _share(hit[truth[:, j] == k, j])
    for key, spatial in (("compositions", False), ("composition_spatial", True)):
        for groups, combo in compositions(schema, spatial):
            mask = (truth[:, groups] == np.array(combo)).all(axis=1)
            out[key][composition_name(schema, groups, combo)] = _share(hit[mask][:, groups].all(axis=1))
    return out
