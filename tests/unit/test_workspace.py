"""Workspace scenes (a fixed grid over the whole workspace) and their metric."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from weaklfd.limits import MAX_DEMOS_PER_LABEL
from weaklfd.metrics.segmentation import object_centroids
from weaklfd.metrics.workspace import slope, workspace_scores
from weaklfd.schema import task_schema
from weaklfd.sim import workspace
from weaklfd.sim.workspace import WORKSPACE_ID_BASE, workspace_scenes

TASKS = ("dabbing", "pouring")


# ------------------------------------------------------------------------------- scenes
def _hidden(task: str, xy) -> bool:
    """Whether the thickened nominal start arms hide an object of this placement (the drop rule)."""
    from weaklfd.robot.kinematics import PR2Arm
    from weaklfd.sim.demonstrations import MAX_HIDDEN, _nominal_start_arms, default_camera
    from weaklfd.sim.scene import hidden_fraction

    scene = workspace._scene(task, xy)
    return any(hidden_fraction(scene, default_camera(), arm).max() > MAX_HIDDEN for arm in _nominal_start_arms(task, PR2Arm()))


@pytest.mark.parametrize("task", TASKS)
def test_at_least_30_scenes_of_the_task_with_readonly_arrays(task):
    scenes = workspace_scenes(task)
    n = len(task_schema(task).objects)
    assert len(scenes) >= 30
    for s in scenes:
        assert s.image.shape == (128, 128, 3) and s.image.dtype == np.uint8
        assert s.objects_xyz.shape == (n, 3) and s.object_px.shape == (n, 2)
        assert not s.image.flags.writeable  # shared through the cache
    scenes.pop()  # the caller's list is its own
    assert len(workspace_scenes(task)) == len(scenes) + 1


@pytest.mark.parametrize("task", TASKS)
def test_a_grid_point_is_dropped_exactly_when_the_start_arm_hides_an_object(task):
    placements = workspace.dabbing_placements() if task == "dabbing" else workspace.pouring_placements()
    kept = {s.scene_id - WORKSPACE_ID_BASE for s in workspace_scenes(task)}
    assert kept == {k for k, xy in placements if not _hidden(task, xy)}
    by_id = {s.scene_id - WORKSPACE_ID_BASE: s for s in workspace_scenes(task)}
    for k, xy in placements:
        if k in by_id:
            np.testing.assert_allclose(by_id[k].objects_xyz[:, :2], xy)


def test_dabbing_grid_reaches_the_corners_the_arm_leaves_visible():
    from weaklfd.sim.demonstrations import DABBING_SCENE

    xyz = {tuple(np.round(s.objects_xyz[0, :2], 9)) for s in workspace_scenes("dabbing")}
    corners = [(x, y) for x in DABBING_SCENE["x_range"] for y in DABBING_SCENE["y_range"]]
    present = [c for c in corners if tuple(np.round(c, 9)) in xyz]
    assert len(present) >= 3
    for c in set(corners) - set(present):
        assert _hidden("dabbing", [c])  # dropped only for the documented reason
    xs, ys = sorted({p[0] for p in xyz}), sorted({p[1] for p in xyz})
    assert len(xs) == len(ys) == 6 and (xs[0], xs[-1]) == tuple(DABBING_SCENE["x_range"])
    assert (ys[0], ys[-1]) == tuple(DABBING_SCENE["y_range"])


def test_pouring_cups_are_apart_in_both_orders_over_the_x_range():
    from weaklfd.sim.demonstrations import POURING_SCENE

    scenes = workspace_scenes("pouring")
    xy = np.stack([s.objects_xyz[:, :2] for s in scenes])  # (S, cup, 2): red, blue
    assert (np.hypot(*(xy[:, 0] - xy[:, 1]).T) >= POURING_SCENE["min_separation"] - 1e-12).all()
    red_left = xy[:, 0, 1] > xy[:, 1, 1]
    assert 0 < red_left.sum() < len(scenes)  # both orders of the cups
    assert abs(int(red_left.sum()) * 2 - len(scenes)) <= 2  # about as often
    x_lo, x_hi = POURING_SCENE["x_range"]
    y_lo, y_hi = POURING_SCENE["y_range"]
    assert xy[..., 0].min() == pytest.approx(x_lo) and xy[..., 0].max() == pytest.approx(x_hi)
    assert xy[..., 1].max() == pytest.approx(y_hi)
    # the y minimum itself is under the sideways arm: the lowest cup stands one grid step above it
    assert xy[..., 1].min() == pytest.approx(y_lo + (y_hi - y_lo) / (workspace.POURING_GRID_Y - 1))
    for (x_red, x_blue) in [(x_lo, x_lo), (x_hi, x_hi), (x_lo, x_hi), (x_hi, x_lo)]:
        assert ((xy[:, 0, 0] == x_red) & (xy[:, 1, 0] == x_blue)).any()


@pytest.mark.parametrize("task", TASKS)
def test_the_same_call_gives_the_same_bytes_cached_or_not(task):
    first = [(s.scene_id, s.image.tobytes(), s.objects_xyz.tobytes(), s.object_px.tobytes()) for s in workspace_scenes(task)]
    again = [(s.scene_id, s.image.tobytes(), s.objects_xyz.tobytes(), s.object_px.tobytes()) for s in workspace_scenes(task)]
    workspace_scenes.cache_clear()
    fresh = workspace_scenes(task)
    assert first == again == [(s.scene_id, s.image.tobytes(), s.objects_xyz.tobytes(), s.object_px.tobytes()) for s in fresh]
    other = workspace_scenes(task, seed=1)  # another seed: other textures, the same placements
    assert [s.scene_id for s in other] == [s.scene_id for s in fresh]
    assert all(a.image.tobytes() != b.image.tobytes() for a, b in zip(other, fresh))
    assert all(a.objects_xyz.tobytes() == b.objects_xyz.tobytes() for a, b in zip(other, fresh))


@pytest.mark.parametrize("task", TASKS)
def test_ids_are_distinct_and_above_every_dataset_scene_id(task):
    schema = task_schema(task)
    largest_dataset_id = schema.num_train + schema.test_scenes + MAX_DEMOS_PER_LABEL * len(schema.labels)
    ids = [s.scene_id for s in workspace_scenes(task)]
    assert len(set(ids)) == len(ids) and min(ids) >= WORKSPACE_ID_BASE > largest_dataset_id
    assert ids == sorted(ids)


@pytest.mark.parametrize("task", TASKS)
def test_the_image_shows_each_object_where_object_px_says(task):
    objects = task_schema(task).objects
    for s in workspace_scenes(task):
        err = np.linalg.norm(object_centroids(s.image, objects) - s.object_px, axis=1)
        assert err.max() < 2.0, (s.scene_id, err)
    px = np.concatenate([s.object_px for s in workspace_scenes(task)])
    assert np.ptp(px[:, 0]) > 30 and np.ptp(px[:, 1]) > 10  # spread over the image, not a few pixels


def test_bad_task_and_seed_are_refused():
    with pytest.raises(ValueError, match="unknown task"):
        workspace_scenes("wiping")
    with pytest.raises(ValueError, match="non-negative integer"):
        workspace_scenes("dabbing", seed=-1)


# ------------------------------------------------------------------------------- metric on a fake model
class FakeModule:
    """Puts the spatial point of every draw at ``offset`` px from the asked label's landmark (``follows``),
    or at one fixed pixel; in scene k, the first ``round(hit[k] * num)`` draws are judged the asked label."""

    def __init__(self, task: str, scenes, hit: list[float], follows: bool = True, offset=(-6.0, 2.0)):
        self.schema, self.scenes, self.hit, self.follows, self.offset = task_schema(task), scenes, hit, follows, offset
        self.calls = []

    def generate(self, image, spec, num, seed=0, **draws):
        from weaklfd.metrics.points import landmark_of

        (j, l), = spec.items()
        k = next(i for i, s in enumerate(self.scenes) if torch.equal(image, torch.tensor(s.image).permute(2, 0, 1).float() / 255))
        self.calls.append((k, j, l, seed, draws))
        raw = (image.permute(1, 2, 0) * 255).round().byte().numpy()
        mark = object_centroids(raw, self.schema.objects)[landmark_of(self.schema, l)]
        positions = torch.zeros(num, 4, 7)
        positions[:, 0, :2] = torch.tensor(mark + self.offset if self.follows else [50.0, 70.0])
        positions[:, 0, 2], positions[:, 0, 3] = j, l
        positions[: round(self.hit[k] * num), 0, 4] = 1  # judged as asked
        return {"positions": positions, "efforts": torch.zeros(num, 4, 7)}


def fake_labeler(positions, efforts, landmarks):
    """(num, G): the asked label where flagged, another one elsewhere."""
    pred = torch.zeros(len(positions), 5, dtype=torch.long)
    for row, (j, l, hit) in enumerate(positions[:, 0, 2:5].long().tolist()):
        pred[row, j] = l if hit else 1 - l
    return pred


@pytest.fixture
def fake_points(monkeypatch):
    import weaklfd.metrics.points

    monkeypatch.setattr(weaklfd.metrics.points, "spatial_points", lambda labeler, positions: positions[:, 0, :2].double())


@pytest.mark.parametrize("task", TASKS)
def test_accuracy_share_and_worst_scene_of_a_fake_model(task, fake_points):
    from weaklfd.metrics.points import _seed

    scenes = workspace_scenes(task)[:4]
    module = FakeModule(task, scenes, hit=[1.0, 0.5, 0.75, 0.25])
    ticks = []
    r = workspace_scores(module, fake_labeler, scenes, num=4, seed=3, progress=ticks.append, spread=0.5)
    spatial_labels = [w for g in module.schema.groups if g.modality == "spatial" for w in g.labels]
    assert set(r["spatial"]) == set(r["slope_per_label"]) == set(spatial_labels)
    assert r["scenes"] == 4 and r["num"] == 4 and r["scene_ids"] == [s.scene_id for s in scenes]
    for entry in r["spatial"].values():
        assert entry["acc_per_scene"] == [1.0, 0.5, 0.75, 0.25]
        assert entry["acc_mean"] == pytest.approx(0.625) and entry["share_on_side"] == pytest.approx(10 / 16)
        assert entry["acc_std"] == pytest.approx(np.std([1.0, 0.5, 0.75, 0.25]))
        assert entry["worst_scene"] == 0.25 and entry["worst_scene_id"] == scenes[3].scene_id
    assert ticks == [4] * (4 * len(spatial_labels))
    assert {(k, j, l): seed for k, j, l, seed, _ in module.calls} == {
        (k, j, l): _seed(3, 900001, k, j, l) for k, j, l, *_ in module.calls}
    assert all(d == {"spread": 0.5} for *_, d in module.calls)


@pytest.mark.parametrize("task", TASKS)
def test_slope_is_one_for_a_point_that_follows_the_object_and_zero_for_a_fixed_one(task, fake_points):
    scenes = workspace_scenes(task)[::3]
    hit = [1.0] * len(scenes)
    follows = workspace_scores(FakeModule(task, scenes, hit), fake_labeler, scenes, num=2, seed=0)
    fixed = workspace_scores(FakeModule(task, scenes, hit, follows=False), fake_labeler, scenes, num=2, seed=0)
    for axis in "uv":
        assert follows["slope"][axis] == pytest.approx(1.0) and fixed["slope"][axis] == pytest.approx(0.0, abs=1e-12)
        assert all(s[axis] == pytest.approx(1.0) for s in follows["slope_per_label"].values())


def test_the_metric_doctests_pass():
    import doctest

    import weaklfd.metrics.workspace

    result = doctest.testmod(weaklfd.metrics.workspace)
    assert result.attempted >= 2 and result.failed == 0


def test_slope_reference_and_undefined():
    x = np.array([3.0, 8.0, 1.0, 5.0])
    assert slope(x, 2 * x + 1) == pytest.approx(np.polyfit(x, 2 * x + 1, 1)[0])
    assert math.isnan(slope(np.full(3, 4.0), np.arange(3.0)))


def test_bad_arguments_are_refused(fake_points):
    from weaklfd.evaluation import EvaluationError

    scenes = workspace_scenes("dabbing")[:2]
    module = FakeModule("dabbing", scenes, [1.0, 1.0])
    with pytest.raises(EvaluationError, match="positive integer"):
        workspace_scores(module, fake_labeler, scenes, num=0, seed=0)
    with pytest.raises(EvaluationError, match="non-negative"):
        workspace_scores(module, fake_labeler, scenes, num=2, seed=-1)
    with pytest.raises(EvaluationError, match="not dabbing scenes"):
        workspace_scores(module, fake_labeler, workspace_scenes("pouring")[:2], num=2, seed=0)
    with pytest.raises(EvaluationError, match="no workspace scenes"):
        workspace_scores(module, fake_labeler, [], num=2, seed=0)


# ------------------------------------------------------------------------------- metric on a trained model
def test_a_smoke_trained_model_gets_finite_in_range_scores(smoke_ckpt):
    from weaklfd.evaluation import _model_and_source, make_labeler

    module = _model_and_source(smoke_ckpt, None)[0]
    scenes = workspace_scenes(module.schema.task)[:3]
    r = workspace_scores(module, make_labeler(module), scenes, num=2, seed=0)
    assert r["scenes"] == 3 and r["num"] == 2 and r["scene_ids"] == [s.scene_id for s in scenes]
    assert set(r["spatial"]) == {"left", "right", "front", "behind"}
    for entry in r["spatial"].values():
        assert len(entry["acc_per_scene"]) == 3 and entry["worst_scene_id"] in r["scene_ids"]
        values = [entry[key] for key in ("acc_mean", "acc_std", "share_on_side", "worst_scene")] + entry["acc_per_scene"]
        assert all(isinstance(v, float) and 0.0 <= v <= 1.0 for v in values)
        assert entry["worst_scene"] <= entry["acc_mean"] and entry["acc_std"] <= 0.5
    slopes = [r["slope"][a] for a in "uv"] + [s[a] for s in r["slope_per_label"].values() for a in "uv"]
    assert all(isinstance(v, float) and math.isfinite(v) for v in slopes)
