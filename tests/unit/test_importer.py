"""import_recordings: CSV and NPZ demonstrations import and load; bad raw input is one DatasetError."""

from __future__ import annotations

import math

import cv2
import datasets
import numpy as np
import pytest
from fakes import fake_image, fake_trajectory

from datamodules.importer import CSV_HEADER, import_recordings
from datamodules.validate import read_card_metadata, validate_dataset_dir
from weaklfd.cli import main
from weaklfd.errors import DatasetError


def write_demo(folder, label, kind="csv", length=150, split=None, scene=None, objects=("red_cube",), seed=0):
    """One raw demonstration folder; returns the object centres drawn in its frame."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True)
    image, centres = fake_image(rng, objects)
    cv2.imwrite(str(folder / "frame.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    positions, efforts = fake_trajectory(rng, min(length, 240))
    if length > 240:
        extra = length - 240
        positions, efforts = np.concatenate([positions, positions[:extra]]), np.concatenate([efforts, efforts[:extra]])
    positions, efforts = positions[:length], efforts[:length]
    if kind == "csv":
        np.savetxt(folder / "trajectory.csv", np.hstack([positions, efforts]), delimiter=",",
                   header=",".join(CSV_HEADER), comments="", fmt="%.9g")
    else:
        np.savez(folder / "trajectory.npz", joint_positions=positions, joint_efforts=efforts)
    (folder / "label.txt").write_text(label + "\n")
    if split:
        (folder / "split.txt").write_text(split)
    if scene is not None:
        (folder / "scene.txt").write_text(str(scene))
    return centres


@pytest.fixture
def raw(tmp_path):
    root = tmp_path / "raw"
    write_demo(root / "demo_a", "soft", "csv", length=150, seed=1)
    write_demo(root / "demo_b", "left", "npz", length=240, scene=7, seed=2)
    write_demo(root / "demo_c", "right", "csv", length=90, split="test", seed=3)
    return root


def test_csv_and_npz_demos_import_and_load(raw, tmp_path, monkeypatch):
    monkeypatch.setattr(datasets.config, "HF_DATASETS_CACHE", str(tmp_path / "cache"))
    out = import_recordings(raw, "dabbing", tmp_path / "real-lfd")
    validate_dataset_dir(out)
    splits = datasets.load_dataset(str(out), "dabbing")
    assert {s: len(splits[s]) for s in splits} == {"train": 2, "test": 1}
    train = splits["train"].with_format("numpy")
    assert list(train["demo_id"]) == [0, 1] and list(train["scene_id"]) == [0, 7]
    assert list(train["length"]) == [150, 240]
    first = train[0]
    np.testing.assert_array_equal(first["joint_positions"][150:], np.repeat(first["joint_positions"][149:150], 90, 0))
    assert splits["train"].features["label"].int2str(int(first["label"])) == "soft"
    _, centres = fake_image(np.random.default_rng(1), ("red_cube",))
    np.testing.assert_allclose(first["object_px"], centres, atol=0.5)
    assert math.isnan(first["sim_peak_force_n"]) and np.isnan(first["sim_object_xyz"]).all()
    assert first["sim_label_force"] == -1
    assert splits["test"][0]["demo_id"] == 2
    card = (out / "README.md").read_text()
    assert "**These are imported recordings**" in card and "SIMULATED" not in card
    assert not list(tmp_path.glob("real-lfd.tmp-*"))


def test_pouring_import_without_test_split_omits_it(tmp_path):
    write_demo(tmp_path / "raw" / "pour_1", "blue_cup", "npz", objects=("red_cup", "blue_cup"), seed=4)
    out = import_recordings(tmp_path / "raw", "pouring", tmp_path / "out")
    meta = read_card_metadata(out / "README.md")
    assert meta["configs"] == [
        {"config_name": "pouring", "data_files": [{"split": "train", "path": "pouring/train-*.parquet"}], "default": True}
    ]
    assert sorted(p.name for p in (out / "pouring").iterdir()) == ["stats.json", "train-00000-of-00001.parquet"]
    validate_dataset_dir(out)


def _unknown_label(d):
    (d / "label.txt").write_text("medium")


def _too_long(d):
    (d / "trajectory.csv").unlink()
    np.savez(d / "trajectory.npz", joint_positions=np.zeros((241, 7)), joint_efforts=np.zeros((241, 7)))


def _bad_header(d):
    lines = (d / "trajectory.csv").read_text().splitlines()
    (d / "trajectory.csv").write_text("\n".join([lines[0].replace("r_elbow_flex_joint_effort", "elbow")] + lines[1:]))


def _small_frame(d):
    cv2.imwrite(str(d / "frame.png"), np.zeros((64, 64, 3), np.uint8))


def _no_cube(d):
    cv2.imwrite(str(d / "frame.png"), np.full((128, 128, 3), 140, np.uint8))


def _both_trajectories(d):
    np.savez(d / "trajectory.npz", joint_positions=np.zeros((10, 7)), joint_efforts=np.zeros((10, 7)))


def _nan(d):
    lines = (d / "trajectory.csv").read_text().splitlines()
    lines[5] = ",".join(["nan"] + lines[5].split(",")[1:])
    (d / "trajectory.csv").write_text("\n".join(lines))


@pytest.mark.parametrize(
    "damage, match",
    [
        (_unknown_label, "label.txt: unknown dabbing label 'medium'"),
        (_too_long, "trajectory has 241 steps, more than 240"),
        (_bad_header, "header does not match"),
        (_small_frame, "frame.png: image is 64x64"),
        (_no_cube, "frame.png: cannot find the red_cube"),
        (_both_trajectories, "both trajectory.csv and trajectory.npz"),
        (_nan, "trajectory holds NaN or inf"),
    ],
)
def test_bad_raw_input_is_one_dataset_error_and_writes_nothing(raw, tmp_path, damage, match):
    damage(raw / "demo_c" if damage is not _too_long else raw / "demo_a")
    with pytest.raises(DatasetError, match=match) as info:
        import_recordings(raw, "dabbing", tmp_path / "out")
    assert "demo_" in str(info.value) and "\n" not in str(info.value)
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob("out.tmp-*"))


def test_import_through_the_cli(raw, tmp_path, capsys):
    out = tmp_path / "real-lfd"
    assert main(["data", "import", str(raw), "--task", "dabbing", "--out", str(out)]) == 0
    assert "imported" in capsys.readouterr().out
    assert main(["data", "import", str(raw), "--task", "dabbing", "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip() == f"weaklfd: error: {out} exists; pass --overwrite to replace it"
    _unknown_label(raw / "demo_a")
    assert main(["data", "import", str(raw), "--task", "dabbing", "--out", str(out), "--overwrite"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "demo_a" in err[0] and "unknown dabbing label 'medium'" in err[0]
    validate_dataset_dir(out)  # the previous folder is untouched


def test_agreement_of_imported_recordings_judges_only_their_weak_labels(raw, tmp_path, monkeypatch):
    from weaklfd.metrics.demonstrators import demonstrator_agreement

    monkeypatch.setattr(datasets.config, "HF_DATASETS_CACHE", str(tmp_path / "cache"))
    out = demonstrator_agreement(import_recordings(raw, "dabbing", tmp_path / "real-lfd"), "dabbing")
    assert out["rows"] == 3
    assert {g: v["rows"] for g, v in out["groups"].items()} == {"lateral": 2, "depth": 0, "force": 1, "duration": 0, "speed": 0}
    assert out["groups"]["depth"]["share"] is None
    assert (out["labels"]["soft"]["rows"], out["labels"]["left"]["rows"], out["labels"]["right"]["rows"]) == (1, 1, 1)
    assert all(v == {"share": None, "rows": 0} for v in out["compositions"].values())  # no recording knows all three


def test_a_raw_robot_json_travels_into_the_dataset_and_a_broken_one_is_refused(raw, tmp_path):
    import json

    from weaklfd.robot.camera import Kinect2Camera
    from weaklfd.robot.kinematics import PR2Arm
    from weaklfd.robot.metadata import load_metadata, robot_metadata

    assert not (import_recordings(raw, "dabbing", tmp_path / "plain") / "dabbing" / "robot.json").exists()
    meta = robot_metadata(Kinect2Camera(head_tilt=1.1), PR2Arm(), sampling_rate_hz=10.0, table_z_m=0.72)
    (raw / "robot.json").write_text(json.dumps(meta))
    out = import_recordings(raw, "dabbing", tmp_path / "with-camera")
    got = load_metadata(out, "dabbing")
    assert got["source"] == "imported" and got["table_z_m"] == 0.72 and got["camera"] == json.loads(json.dumps(meta["camera"]))
    (raw / "robot.json").write_text("{broken")
    with pytest.raises(DatasetError, match="robot.json"):
        import_recordings(raw, "dabbing", tmp_path / "broken")
    assert not (tmp_path / "broken").exists()
