"""Label accuracy, misclassified-landmark MAE and the heuristic labeler.

The metrics are checked against naive Python loops; the labeler against the simulator's ground
truth (one real ``simulate`` per task, module-scoped: ~15 s together).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from weaklfd.metrics import (
    HeuristicLabeler,
    LabelAccuracy,
    MisclassifiedLandmarkMAE,
    label_accuracy,
    misclassified_landmark_mae,
)
from weaklfd.schema import DABBING, POURING, SIM_PREFIX, TaskSchema
from weaklfd.sim.dabbing import DabbingConfig

SCHEMAS = [DABBING, POURING]


def random_batch(schema: TaskSchema, n: int, seed: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Random (error (B,), pred (B, G), target (B, G) with about a third -1)."""
    g = torch.Generator().manual_seed(seed)
    G = len(schema.groups)
    pred = torch.randint(0, 2, (n, G), generator=g)
    target = torch.randint(-1, 2, (n, G), generator=g)
    error = torch.rand(n, generator=g)
    return error, pred, target


def naive_accuracy(pred, target, schema: TaskSchema) -> list[float]:
    hits = {w: [] for w in schema.labels}
    for b in range(len(pred)):
        for j, group in enumerate(schema.groups):
            t = int(target[b, j])
            if t >= 0:
                hits[group.labels[t]].append(int(pred[b, j]) == t)
    return [sum(v) / len(v) if v else math.nan for v in hits.values()]


def naive_mae(error, pred, target, schema: TaskSchema) -> list[float]:
    errs = {w: [] for g in schema.groups if g.modality == "spatial" for w in g.labels}
    for b in range(len(pred)):
        for j, group in enumerate(schema.groups):
            t = int(target[b, j])
            if group.modality == "spatial" and t >= 0 and int(pred[b, j]) != t:
                errs[group.labels[t]].append(float(error[b]))
    return [sum(v) / len(v) if v else math.nan for v in errs.values()]


def close(actual: torch.Tensor, expected: list[float]) -> None:
    torch.testing.assert_close(actual, torch.tensor(expected, dtype=actual.dtype), equal_nan=True)


# ------------------------------------------------------------------------------------- metrics
@pytest.mark.parametrize("schema", SCHEMAS, ids=lambda s: s.task)
def test_label_accuracy_matches_naive_reference(schema):
    error, pred, target = random_batch(schema, 300, seed=1)
    expected = naive_accuracy(pred, target, schema)
    close(label_accuracy(pred, target, schema), expected)

    metric = LabelAccuracy(schema)
    for chunk in torch.arange(300).split(70):  # several updates == one big call
        metric.update(pred[chunk], target[chunk])
    close(metric.compute(), expected)
    assert list(metric.as_dict(metric.compute())) == list(schema.labels)

    metric.reset()
    metric.update(pred[:10], target[:10])
    close(metric.compute(), naive_accuracy(pred[:10], target[:10], schema))


@pytest.mark.parametrize("schema", SCHEMAS, ids=lambda s: s.task)
def test_misclassified_mae_matches_naive_reference(schema):
    error, pred, target = random_batch(schema, 300, seed=2)
    expected = naive_mae(error, pred, target, schema)
    close(misclassified_landmark_mae(error, pred, target, schema), expected)

    metric = MisclassifiedLandmarkMAE(schema)
    for chunk in torch.arange(300).split(70):
        metric.update(error[chunk], pred[chunk], target[chunk])
    close(metric.compute(), expected)
    spatial = [w for g in schema.groups if g.modality == "spatial" for w in g.labels]
    assert list(metric.as_dict(metric.compute())) == spatial

    metric.reset()
    metric.update(error[:10], pred[:10], target[:10])
    close(metric.compute(), naive_mae(error[:10], pred[:10], target[:10], schema))


def test_unspecified_targets_are_ignored():
    error, pred, target = random_batch(DABBING, 200, seed=3)
    flipped = torch.where(target < 0, 1 - pred, pred)  # change the predictions nobody asked about
    torch.testing.assert_close(label_accuracy(flipped, target, DABBING), label_accuracy(pred, target, DABBING),
                               equal_nan=True)
    torch.testing.assert_close(misclassified_landmark_mae(error, flipped, target, DABBING),
                               misclassified_landmark_mae(error, pred, target, DABBING), equal_nan=True)
    none = torch.full_like(target, -1)
    assert label_accuracy(pred, none, DABBING).isnan().all()


def test_unseen_labels_are_nan():
    pred = torch.tensor([[0, 0, 1, 0, 0], [0, 1, 0, 0, 0]])
    target = torch.tensor([[0, -1, 1, -1, -1], [-1, 1, -1, -1, -1]])  # left, hard, behind
    acc = LabelAccuracy(DABBING)
    acc.update(pred, target)
    values = acc.as_dict(acc.compute())
    assert values["left"] == 1.0 and values["hard"] == 1.0 and values["behind"] == 1.0
    assert all(math.isnan(v) for k, v in values.items() if k not in ("left", "hard", "behind"))
    # nothing misclassified: every spatial label is NaN
    assert misclassified_landmark_mae(torch.tensor([0.1, 0.2]), pred, target, DABBING).isnan().all()


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match="shape"):
        label_accuracy(torch.zeros(4, 5, dtype=torch.long), torch.zeros(4, 3, dtype=torch.long), DABBING)
    with pytest.raises(ValueError, match=r"\(B, 5\)"):
        label_accuracy(torch.zeros(4, 3, dtype=torch.long), torch.zeros(4, 3, dtype=torch.long), DABBING)
    with pytest.raises(ValueError, match="-1..1"):
        label_accuracy(torch.zeros(1, 5, dtype=torch.long), torch.full((1, 5), 2), DABBING)
    with pytest.raises(ValueError, match="error"):
        misclassified_landmark_mae(torch.zeros(3), torch.zeros(4, 5), torch.zeros(4, 5), DABBING)


def test_metric_properties():
    for cls in (LabelAccuracy, MisclassifiedLandmarkMAE):
        assert cls.is_differentiable is False and cls.full_state_update is False
    assert LabelAccuracy.higher_is_better is True and MisclassifiedLandmarkMAE.higher_is_better is False


# ------------------------------------------------------------------------------------- labeler
def _simulated(task: str) -> dict[str, torch.Tensor | dict]:
    from weaklfd.sim.demonstrations import simulate

    train = simulate(task, seed=0, variability="clean")["train"]  # tidy demonstrators: the heuristics agree
    return {
        "columns": train,
        "positions": torch.from_numpy(np.stack(train["joint_positions"])),
        "efforts": torch.from_numpy(np.stack(train["joint_efforts"])),
        "object_px": torch.from_numpy(np.stack(train["object_px"])),
    }


@pytest.fixture(scope="module")
def dabbing_demos():
    return _simulated("dabbing")


@pytest.fixture(scope="module")
def pouring_demos():
    return _simulated("pouring")


def _agreement(task: str, demos: dict, schema: TaskSchema) -> tuple[HeuristicLabeler, dict[str, float]]:
    efforts = demos["efforts"]
    labeler = HeuristicLabeler(task, efforts.amin(dim=(0, 1)), efforts.amax(dim=(0, 1)))
    pred = labeler(demos["positions"], efforts, demos["object_px"])
    assert pred.shape == (len(efforts), len(schema.groups)) and pred.dtype == torch.long
    agree = {}
    for j, group in enumerate(schema.groups):
        truth = torch.tensor(demos["columns"][SIM_PREFIX + "label_" + group.name])
        agree[group.name] = (pred[:, j] == truth).float().mean().item()
    return labeler, agree


def test_labeler_agrees_with_dabbing_ground_truth(dabbing_demos):
    labeler, agree = _agreement("dabbing", dabbing_demos, DABBING)
    assert all(a >= 0.99 for a in agree.values()), agree

    error = labeler.landmark_error(dabbing_demos["positions"], dabbing_demos["object_px"])
    assert error.shape == (len(error),) and bool((error > 0).all()) and error.mean() < 0.15
    # independent check: project the planned dab point (cube centre + the sampled offsets, on the
    # sponge at the table) and measure its distance to the cube pixel the same way
    cols = dabbing_demos["columns"]
    point = torch.tensor(np.stack(cols[SIM_PREFIX + "object_xyz"])[:, 0], dtype=torch.float64)
    point[:, 0] += torch.tensor(cols[SIM_PREFIX + "offset_depth_m"], dtype=torch.float64)
    point[:, 1] += torch.tensor(cols[SIM_PREFIX + "offset_lateral_m"], dtype=torch.float64)
    point[:, 2] = 0.70 + DabbingConfig().sponge_z  # the scenes' default table height
    uv = labeler.camera.project(point)[0]
    expected = ((uv - dabbing_demos["object_px"][:, 0].double()) / 128).norm(dim=-1)
    assert (error - expected).abs().max() < 0.02


def test_labeler_agrees_with_pouring_ground_truth(pouring_demos):
    labeler, agree = _agreement("pouring", pouring_demos, POURING)
    assert all(a >= 0.99 for a in agree.values()), agree
    with pytest.raises(ValueError, match="dabbing"):
        labeler.landmark_error(pouring_demos["positions"], pouring_demos["object_px"])


def test_a_one_step_tilt_is_not_a_pour(pouring_demos):
    """The pouring heuristics read the tilt the container holds, so a trajectory tipped over for a step or a few
    (fewer than ``hold_steps``) is judged by its pour, and one whose pour is such a spike pours nothing."""
    from weaklfd.metrics.heuristics import PouringThresholds

    labeler, _ = _agreement("pouring", pouring_demos, POURING)
    q, tau, px = pouring_demos["positions"][:8], pouring_demos["efforts"][:8], pouring_demos["object_px"][:8]
    judged = labeler(q, tau, px)
    tipped = q.clone()
    tipped[:, :PouringThresholds.hold_steps - 1, 6] += 2.5  # tipped over at the start, for fewer steps than a pour
    assert torch.equal(labeler(tipped, tau, px), judged)
    amount = labeler.schema.group_index("amount")
    still = q[:, :1].expand(-1, q.shape[1], -1).clone()  # never tilts: the held container stays upright
    spiked = still.clone()
    spiked[:, 100, 6] += 2.5  # one step tipped past 90 degrees
    assert bool((labeler(spiked, tau, px)[:, amount] == 1).all())  # partially: the spike is no full pour


def test_labeler_rejects_wrong_thresholds():
    from weaklfd.metrics.heuristics import PouringThresholds

    with pytest.raises(TypeError, match="DabbingThresholds"):
        HeuristicLabeler("dabbing", torch.zeros(7), torch.ones(7), thresholds=PouringThresholds())
    with pytest.raises(ValueError, match=r"\(7,\)"):
        HeuristicLabeler("dabbing", torch.zeros(14), torch.ones(14))
