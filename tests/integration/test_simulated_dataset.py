"""The real simulated dataset: loads offline, is self-consistent under the paper's heuristics."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from weaklfd.schema import JOINT_NAMES, T_STEPS, task_schema

TASKS = ("dabbing", "pouring")


def _load(dataset_dir, task, split):
    import datasets

    return datasets.load_dataset(str(dataset_dir), task, split=split).with_format("numpy")[:]  # column -> array


def test_load_dataset_from_a_separate_process(dataset_dir):
    code = (
        "import datasets, json\n"
        "out = {}\n"
        "for name in ('dabbing', 'pouring', None):\n"
        "    d = datasets.load_dataset('weak-label-lfd', name) if name else datasets.load_dataset('weak-label-lfd')\n"
        "    out[str(name)] = {s: d[s].num_rows for s in d}\n"
        "print(json.dumps(out))\n"
    )
    env = {**os.environ, "HF_DATASETS_OFFLINE": "1", "HF_HUB_OFFLINE": "1", "HF_HOME": str(dataset_dir.parent / "hf")}
    run = subprocess.run([sys.executable, "-c", code], cwd=dataset_dir.parent, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
    rows = json.loads(run.stdout.strip().splitlines()[-1])
    assert rows["dabbing"] == {"train": 100, "test": 50}
    assert rows["pouring"] == {"train": 120, "test": 24}
    assert rows["None"] == rows["dabbing"]  # dabbing is the default config


# heuristic agreement with the demonstrator's intent measured on the seed-0 realistic build (train and
# test together); the test allows MARGIN either way, so a change to the simulator that moves it shows
REALISTIC_AGREEMENT = {
    "dabbing": {"lateral": 1.000, "depth": 0.987, "force": 0.927, "duration": 0.973, "speed": 0.947},
    "pouring": {"cup": 1.000, "side": 1.000, "amount": 0.979},
}
MARGIN = 0.04


def _agreement(dataset_dir, task) -> dict[str, float]:
    """Share of rows (train and test) whose heuristic class equals the simulator's true label, per group."""
    from weaklfd.metrics.demonstrators import demonstrator_agreement

    out = demonstrator_agreement(dataset_dir, task)
    for label, v in out["labels"].items():
        assert v["rows"] > 0, f"no {label} demonstration in {task}"
    return {name: v["share"] for name, v in out["groups"].items()}


def test_data_agreement_reports_labels_and_compositions_of_the_realistic_build(dataset_dir, tmp_path, capsys):
    from weaklfd.cli import main

    out = tmp_path / "agreement.json"
    assert main(["data", "agreement", str(dataset_dir), "--task", "dabbing", "--json", str(out)]) == 0
    got = json.loads(out.read_text())
    assert got["rows"] == 150 and "composition hard long fast" in capsys.readouterr().out
    schema = task_schema("dabbing")
    for j, group in enumerate(schema.groups):  # a group's share is its labels' shares weighted by their rows
        labels = [got["labels"][w] for w in group.labels]
        assert sum(v["rows"] for v in labels) == 150
        assert got["groups"][group.name]["share"] == pytest.approx(sum(v["share"] * v["rows"] for v in labels) / 150)
    compositions = got["compositions"]
    assert len(compositions) == 8 and sum(v["rows"] for v in compositions.values()) == 150
    assert got["labels"]["hard"]["share"] < 0.95  # the realistic demonstrators press "hard" below the threshold now and then
    assert min(v["share"] for v in compositions.values()) < got["labels"]["hard"]["share"]


def test_data_agreement_refuses_a_missing_folder(tmp_path, capsys):
    from weaklfd.cli import main

    assert main(["data", "agreement", str(tmp_path / "nothing")]) == 2
    assert "no such dataset folder" in capsys.readouterr().err


@pytest.fixture(scope="module")
def clean_dataset_dir(tmp_path_factory):
    """Both tasks with tidy demonstrators (``--variability clean``), seed 0."""
    from datamodules.build import build_dataset

    return build_dataset(tmp_path_factory.mktemp("clean") / "weak-label-lfd", seed=0, progress=False, variability="clean",
                         reference_per_label=0)


@pytest.mark.slow  # a second full build (~40 s); tests/unit/test_label_accuracy.py checks clean train rows by default
@pytest.mark.parametrize("task", TASKS)
def test_heuristics_agree_with_every_clean_demonstration(clean_dataset_dir, task):
    agreement = _agreement(clean_dataset_dir, task)
    assert all(a == 1.0 for a in agreement.values()), agreement


@pytest.mark.parametrize("task", TASKS)
def test_heuristics_disagree_with_realistic_demonstrators_as_measured(dataset_dir, task):
    """Realistic demonstrators come close to the thresholds: the heuristics miss their intent now and then."""
    agreement = _agreement(dataset_dir, task)
    print(f"{task} realistic agreement: " + ", ".join(f"{k} {v:.3f}" for k, v in agreement.items()))
    for group, measured in REALISTIC_AGREEMENT[task].items():
        assert abs(agreement[group] - measured) <= MARGIN, f"{task} {group}: {agreement[group]:.3f} vs {measured}"
    assert min(agreement.values()) < 1.0  # not every group is tidy


@pytest.mark.parametrize("task", TASKS)
def test_every_effort_is_within_its_urdf_limit(dataset_dir, task):
    from weaklfd.robot.kinematics import PR2Arm
    from weaklfd.robot.metadata import effort_limits, load_metadata

    limits = np.array(effort_limits(load_metadata(dataset_dir, task)))
    assert limits.tolist() == PR2Arm().effort_limits.tolist()  # the file carries the URDF's limits
    ratio = np.zeros(len(JOINT_NAMES))
    for split in ("train", "test"):
        efforts = _load(dataset_dir, task, split)["joint_efforts"]  # every row, every step
        ratio = np.maximum(ratio, np.abs(efforts).max(axis=(0, 1)) / limits)
    print(f"{task} largest |effort| / limit: " + ", ".join(f"{n} {r:.3f}" for n, r in zip(JOINT_NAMES, ratio)))
    assert (ratio <= 1.0).all(), dict(zip(JOINT_NAMES, ratio.round(3)))


@pytest.mark.parametrize("task", TASKS)
def test_joint_speeds_are_within_the_velocity_limits_at_the_sampling_rate(dataset_dir, task):
    from weaklfd.robot.metadata import load_metadata

    meta = load_metadata(dataset_dir, task)
    limits = np.array([j["velocity_limit_rad_s"] for j in meta["joints"]])
    for split in ("train", "test"):
        ds = _load(dataset_dir, task, split)
        speed = np.abs(np.diff(ds["joint_positions"], axis=1)).max(axis=(0, 1)) * meta["sampling_rate_hz"]
        assert (speed < limits).all(), dict(zip(JOINT_NAMES, (speed / limits).round(3)))


@pytest.mark.parametrize("task", TASKS)
def test_segmentation_finds_every_object_in_every_first_frame(dataset_dir, task):
    """The arm is in the first frame, yet the colour centroid stays near the projected object centre."""
    from weaklfd.metrics.segmentation import centroid_errors

    colors = ("red",) if task == "dabbing" else ("red", "blue")
    errors = np.concatenate(
        [centroid_errors(ds["image"], ds["object_px"], colors) for ds in (_load(dataset_dir, task, s) for s in ("train", "test"))]
    )
    print(f"{task} centroid error over {errors.size} objects: median {np.median(errors):.2f} px, max {errors.max():.2f} px")
    assert not np.isnan(errors).any()
    assert np.median(errors) < 0.8 and errors.max() < 3.5


def test_the_metadata_file_and_the_card_say_how_the_data_was_recorded(dataset_dir):
    from datamodules.validate import CARD_FILE, read_card_metadata
    from weaklfd.robot.camera import Kinect2Camera
    from weaklfd.robot.metadata import camera_from_metadata, load_metadata

    card = read_card_metadata(dataset_dir / CARD_FILE)
    assert card["fps"] == 10 and card["robot_type"] == "pr2"
    for task in TASKS:
        meta = load_metadata(dataset_dir, task)
        assert meta["sampling_rate_hz"] == 10.0 and meta["torso_lift_m"] == 0.3 and meta["variability"] == "realistic"
        cam = camera_from_metadata(meta)
        assert cam.fx == cam.fy  # square pixels
        ds = _load(dataset_dir, task, "test")
        # the stored object pixels are the metadata camera's projections of the stored 3D centres
        uv = cam.project(torch.from_numpy(ds["sim_object_xyz"]).double())[0].numpy()
        assert np.abs(uv - ds["object_px"]).max() < 1e-3
        assert torch.allclose(cam.pose, Kinect2Camera().pose)


def test_workspaces_are_wide_and_the_cups_come_in_both_orders(dataset_dir):
    cube = np.concatenate([_load(dataset_dir, "dabbing", s)["sim_object_xyz"][:, 0] for s in ("train", "test")])
    assert np.ptp(cube[:, 0]) >= 0.18 and np.ptp(cube[:, 1]) >= 0.20  # drawn over 20 x 24 cm
    cups = np.concatenate([_load(dataset_dir, "pouring", s)["sim_object_xyz"] for s in ("train", "test")])
    assert np.ptp(cups[..., 1]) >= 0.30
    red_left = float((cups[:, 0, 1] > cups[:, 1, 1]).mean())
    assert 0.35 <= red_left <= 0.65, red_left


@pytest.mark.parametrize("task", TASKS)
def test_weak_labels_one_per_demonstration_and_balanced(dataset_dir, task):
    schema = task_schema(task)
    ds = _load(dataset_dir, task, "train")
    counts = np.bincount(ds["label"], minlength=len(schema.labels))
    assert (counts == schema.demos_per_label).all()
    for label, group in zip(ds["label"], ds["group"]):  # the group is the label's group
        assert schema.groups[group] is schema.group_of(schema.labels[label])
        # the weak label is the ground truth of its group
    truth = np.stack([ds["sim_label_" + g.name] for g in schema.groups], axis=1)
    flat = [schema.groups[g].labels.index(schema.labels[l]) for l, g in zip(ds["label"], ds["group"])]
    assert (truth[np.arange(len(flat)), ds["group"]] == flat).all()


@pytest.mark.parametrize("task", TASKS)
def test_padding_repeats_the_last_value_and_length_is_kept(dataset_dir, task):
    ds = _load(dataset_dir, task, "train")
    assert ds["joint_positions"].shape[1:] == (T_STEPS, len(JOINT_NAMES))
    assert ds["length"].max() <= T_STEPS and ds["length"].min() > 50
    for pos, eff, n in zip(ds["joint_positions"], ds["joint_efforts"], ds["length"]):
        assert (pos[n:] == pos[n - 1]).all() and (eff[n:] == eff[n - 1]).all()


@pytest.mark.parametrize("task", TASKS)
def test_test_scenes_are_held_out(dataset_dir, task):
    train, test = _load(dataset_dir, task, "train"), _load(dataset_dir, task, "test")
    schema = task_schema(task)
    assert not set(train["scene_id"]) & set(test["scene_id"])
    assert len(set(test["scene_id"])) == schema.test_scenes
    train_xyz = train["sim_object_xyz"].reshape(len(train["scene_id"]), -1)
    for xyz in np.unique(test["sim_object_xyz"].reshape(len(test["scene_id"]), -1), axis=0):
        assert np.abs(train_xyz - xyz).max(axis=1).min() > 1e-4  # no train scene has the same objects


def test_more_or_fewer_train_demonstrations_keep_the_test_split(dataset_dir):
    from weaklfd.sim.demonstrations import simulate

    paper = {split: _load(dataset_dir, "dabbing", split) for split in ("train", "test")}
    fewer, more = simulate("dabbing", 0, demos_per_label=1), simulate("dabbing", 0, demos_per_label=11)
    for build in (fewer, more):
        for column in ("demo_id", "scene_id", "label", "joint_positions", "joint_efforts", "image"):
            assert np.array_equal(np.stack(build["test"][column]), paper["test"][column]), column
    assert len(fewer["train"]["demo_id"]) == 10 and len(more["train"]["demo_id"]) == 110
    # fewer: the first demonstration of each label of the paper-sized build, unchanged
    rows = [list(paper["train"]["demo_id"]).index(i) for i in fewer["train"]["demo_id"]]
    assert np.array_equal(np.stack(fewer["train"]["joint_positions"]), paper["train"]["joint_positions"][rows])
    # more: the paper-sized build's 100, then 10 new ones in scenes of their own
    assert np.array_equal(np.stack(more["train"]["joint_positions"][:100]), paper["train"]["joint_positions"])
    new_scenes = set(more["train"]["scene_id"][100:])
    assert len(new_scenes) == 10 and not new_scenes & (set(paper["train"]["scene_id"]) | set(paper["test"]["scene_id"]))
    assert sorted(more["train"]["label"][100:]) == list(range(10))
    with pytest.raises(ValueError, match="must be an integer from 1 to 500"):
        simulate("dabbing", 0, demos_per_label=0)


def test_balanced_cooccurrence_changes_only_the_unlabelled_intents_of_the_train_split(dataset_dir):
    from weaklfd.sim.demonstrations import simulate

    paper = {split: _load(dataset_dir, "dabbing", split) for split in ("train", "test")}
    balanced = simulate("dabbing", 0, cooccurrence="balanced")
    for column in ("demo_id", "scene_id", "label", "joint_positions", "joint_efforts", "image"):
        assert np.array_equal(np.stack(balanced["test"][column]), paper["test"][column]), column
    for column in ("demo_id", "scene_id", "label", "sim_object_xyz"):
        assert np.array_equal(np.stack(balanced["train"][column]), paper["train"][column]), column
    schema, labels = task_schema("dabbing"), np.array(balanced["train"]["label"])
    truth = {g.name: np.array(balanced["train"]["sim_label_" + g.name]) for g in schema.groups}
    for k, label in enumerate(schema.labels):
        own = schema.group_of(label)
        assert (truth[own.name][labels == k] == own.labels.index(label)).all()
        for g in schema.groups:
            if g is not own:  # 10 demonstrations: each other label 5 times
                assert np.bincount(truth[g.name][labels == k], minlength=2).tolist() == [5, 5], (label, g.name)
    # the default build's are uneven (seed 0: 2 of the 10 `short` demonstrations are hard)
    short = paper["train"]["label"] == schema.labels.index("short")
    assert paper["train"]["sim_label_force"][short].sum() == 2
