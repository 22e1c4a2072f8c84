"""The demonstrators' reference of a simulated build: a larger simulation of the same demonstrators, judged.

``weaklfd data build`` writes it as ``<task>/agreement.json``: the shares of
:func:`weaklfd.metrics.agreement.agreement` over :data:`~weaklfd.schema.REFERENCE_PER_LABEL`
train demonstrations per label, simulated with the build's variability and co-occurrence from a seed of their
own (:func:`reference_seed`, so none of them is a training demonstration), and judged by the heuristics with the
build's effort ranges (the ranges a model trained on the build judges its generated trajectories with). A
composition is then judged on 30-90 demonstrations instead of the 5-15 a paper-sized build holds of it. No image
is rendered: simulating and judging 500 dabbing demonstrations takes about 25 s on one core.

Beside it, under ``test_scenes``, :func:`scene_reference_agreement`: the same demonstrators in the build's own
held-out test scenes, where a model is judged.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from weaklfd.metrics import HeuristicLabeler
from weaklfd.metrics.agreement import agreement
from weaklfd.schema import REFERENCE_PER_LABEL, REFERENCE_SCENE_DEMOS, SIM_PREFIX, task_schema


def reference_seed(seed: int) -> int:
    """The reference simulation's seed for a build's ``seed``: a stream no build seed's training rows come from."""
    return int(np.random.SeedSequence([int(seed), 0x5EF]).generate_state(1)[0])


def reference_agreement(
    task: str, effort_min, effort_max, seed: int = 0, variability: str = "realistic", cooccurrence: str = "random",
    per_label: int = REFERENCE_PER_LABEL, on_progress=None,
) -> dict:
    """:func:`~weaklfd.metrics.agreement.agreement` of a fresh simulation of ``per_label`` demonstrations per label.

    Args:
        task: ``dabbing`` or ``pouring``.
        effort_min, effort_max: (7,) the build's effort ranges (its ``stats.json``), which normalise the efforts
            the force, duration and speed heuristics read.
        seed: the build's simulator seed (the reference's own is :func:`reference_seed` of it).
        variability, cooccurrence: the build's demonstrators.
        per_label: demonstrations per label.
        on_progress: called with the number of demonstrations simulated since its last call.

    Returns:
        the agreement dict, with ``source``, ``per_label``, ``seed``, ``variability`` and ``cooccurrence``.
    """
    from weaklfd.sim.demonstrations import simulate

    schema = task_schema(task)
    own = reference_seed(seed)
    rows = simulate(task, own, variability=variability, demos_per_label=per_label, cooccurrence=cooccurrence, images=False,
                    on_progress=on_progress)["train"]
    return {
        "source": f"a simulation of the same demonstrators, {per_label} per label (seed {own})",
        "per_label": per_label, "seed": own, "variability": variability, "cooccurrence": cooccurrence,
        **_judged(schema, rows, effort_min, effort_max),
    }


def scene_reference_agreement(
    task: str, effort_min, effort_max, seed: int = 0, variability: str = "realistic", demos: int = REFERENCE_SCENE_DEMOS,
    on_progress=None,
) -> dict:
    """:func:`~weaklfd.metrics.agreement.agreement` of the same demonstrators in the build's own held-out test
    scenes (:func:`~weaklfd.sim.demonstrations.simulate_in_test_scenes`): about ``demos`` demonstrations, as many
    of every combination of all groups' labels in every test scene. The reference of a model judged in those
    scenes: the efforts the heuristics read depend on where the arm presses, and the test scenes are not the
    whole workspace (dabbing's five hold the cube in its front half, where a hard press loads the upper-arm
    roll less). Arguments as :func:`reference_agreement`.

    Returns:
        the agreement dict, with ``source``, ``scenes``, ``per_cell``, ``variability``.
    """
    from weaklfd.sim.demonstrations import simulate_in_test_scenes

    schema = task_schema(task)
    per_cell = scene_reference_size(schema, demos) // _cells(schema)
    rows = simulate_in_test_scenes(task, seed, per_cell, variability, on_progress=on_progress)
    return {
        "source": f"the same demonstrators in the {schema.test_scenes} test scenes, {per_cell} of every label combination in each",
        "scenes": schema.test_scenes, "per_cell": per_cell, "variability": variability,
        **_judged(schema, rows, effort_min, effort_max),
    }


def _cells(schema) -> int:
    return schema.test_scenes * math.prod(len(g.labels) for g in schema.groups)


def scene_reference_size(schema, demos: int = REFERENCE_SCENE_DEMOS) -> int:
    """How many demonstrations :func:`scene_reference_agreement` simulates for about ``demos``: the same number
    of every label combination in every test scene, at least one."""
    return max(1, math.ceil(demos / _cells(schema))) * _cells(schema)


def _judged(schema, rows: dict, effort_min, effort_max) -> dict:
    """The heuristics' agreement with the simulated rows' true labels, the efforts normalised by the build's ranges."""
    labeler = HeuristicLabeler(schema.task, torch.as_tensor(np.asarray(effort_min, dtype=np.float64)),
                               torch.as_tensor(np.asarray(effort_max, dtype=np.float64)))
    positions = torch.from_numpy(np.stack(rows["joint_positions"])).double()
    efforts = torch.from_numpy(np.stack(rows["joint_efforts"])).float()
    pred = labeler(positions, efforts, torch.from_numpy(np.stack(rows["object_px"]))).numpy()
    truth = np.stack([np.asarray(rows[SIM_PREFIX + "label_" + g.name]) for g in schema.groups], axis=1)
    return agreement(schema, truth, pred)
