"""LeRobot v3.0 out and in: ``weaklfd data export --format lerobot`` and ``data import --format lerobot``,
on a small simulated build (one train demonstration per label), plus the ``--format rosbag`` wiring."""

from __future__ import annotations

import json
import shutil
import sys

import datasets
import numpy as np
import pandas as pd
import pytest

import huggingface_hub
from datamodules.build import build_dataset
from datamodules.datamodule import load_local
from datamodules.lerobot import EPISODES_FILE, IMAGE_KEY, INFO_PATH, export_lerobot
from weaklfd.cli import main
from weaklfd.errors import DatasetError
from weaklfd.metrics.segmentation import object_centroid
from weaklfd.schema import JOINT_NAMES, task_schema


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    datasets.disable_progress_bars()
    return build_dataset(tmp_path_factory.mktemp("lerobot") / "lfd", seed=0, tasks=("dabbing",), demos_per_label=1, reference_per_label=0,
                         progress=False)


@pytest.fixture(scope="module")
def exported(source):
    out = source.parent / "ldir"
    assert main(["data", "export", str(source), "--format", "lerobot", "--out", str(out)]) == 0
    return out


def _rows(folder):
    return {split: ds.with_format("numpy")[:] for split, ds in load_local(folder, "dabbing").items()}


def _copy(exported, tmp_path):
    return shutil.copytree(exported, tmp_path / "copy")


def test_export_writes_lerobot_v3(source, exported):
    info = json.loads((exported / INFO_PATH).read_text())
    assert (info["codebase_version"], info["fps"], info["robot_type"]) == ("v3.0", 10, "pr2")
    assert info["features"]["observation.state"] == {"dtype": "float32", "shape": [7], "names": list(JOINT_NAMES)}
    assert info["features"]["observation.effort"]["shape"] == [7]
    assert info["features"][IMAGE_KEY]["dtype"] == "image" and info["features"][IMAGE_KEY]["shape"] == [128, 128, 3]
    src = _rows(source)
    n_train, n_test = len(src["train"]["demo_id"]), len(src["test"]["demo_id"])
    assert info["splits"] == {"train": f"0:{n_train}", "test": f"{n_train}:{n_train + n_test}"}
    lengths = np.concatenate([src["train"]["length"], src["test"]["length"]])
    assert info["total_episodes"] == n_train + n_test and info["total_frames"] == lengths.sum()  # no padding frames

    frames = pd.read_parquet(exported / "data/chunk-000/file-000.parquet")
    assert len(frames) == lengths.sum()
    assert (frames["index"].to_numpy() == np.arange(len(frames))).all()
    first = frames[frames["episode_index"] == 0]
    assert (first["frame_index"].to_numpy() == np.arange(lengths[0])).all()
    np.testing.assert_allclose(first["timestamp"].to_numpy(), np.arange(lengths[0]) / 10, atol=1e-6)
    np.testing.assert_array_equal(np.stack(first["observation.state"]), src["train"]["joint_positions"][0, : lengths[0]])

    episodes = pd.read_parquet(exported / EPISODES_FILE)
    labels = task_schema("dabbing").labels
    words = [labels[i] for i in np.concatenate([src["train"]["label"], src["test"]["label"]])]
    assert episodes["weak_label"].tolist() == words
    assert [list(t) for t in episodes["tasks"]] == [[f"dabbing {w}"] for w in words]
    assert episodes["split"].tolist() == ["train"] * n_train + ["test"] * n_test
    assert (episodes["length"].to_numpy() == lengths).all()
    tasks = pd.read_parquet(exported / "meta/tasks.parquet")
    assert sorted(tasks.index) == sorted(f"dabbing {w}" for w in set(words))
    stats = json.loads((exported / "meta/stats.json").read_text())
    assert set(stats["observation.state"]) >= {"min", "max", "mean", "std", "count", "q01", "q99"}
    assert np.asarray(stats[IMAGE_KEY]["mean"]).shape == (3, 1, 1)
    assert "SIMULATED" in (exported / "README.md").read_text()


def test_round_trip_through_the_cli(source, exported, tmp_path, capsys):
    back = tmp_path / "back"
    assert main(["data", "import", str(exported), "--format", "lerobot", "--task", "dabbing", "--out", str(back)]) == 0
    assert f"imported {back}" in capsys.readouterr().out.replace("\n", "")
    src, got = _rows(source), _rows(back)
    for split in ("train", "test"):
        a, b = src[split], got[split]
        for name in ("joint_positions", "joint_efforts"):
            assert b[name].dtype == np.float32
            np.testing.assert_array_equal(a[name], b[name])
        for name in ("length", "label", "group", "image", "demo_id", "scene_id"):
            np.testing.assert_array_equal(a[name], b[name])
        centre = np.stack([object_centroid(im, "red") for im in b["image"]])  # (N, 2): segmented, not simulated
        np.testing.assert_allclose(b["object_px"][:, 0], centre, rtol=1e-6)
        assert np.isnan(b["sim_peak_force_n"]).all() and (b["sim_label_force"] == -1).all()


def test_labels_csv_replaces_the_weak_labels(exported, tmp_path):
    n = json.loads((exported / INFO_PATH).read_text())["total_episodes"]
    csv = tmp_path / "labels.csv"
    csv.write_text("recording,label,split\n" + "".join(f"{e},hard,{'train' if e < 3 else 'test'}\n" for e in range(n)))
    back = tmp_path / "back"
    assert main(["data", "import", str(exported), "--format", "lerobot", "--task", "dabbing", "--labels", str(csv),
                 "--out", str(back)]) == 0
    got = _rows(back)
    assert len(got["train"]["demo_id"]) == 3 and len(got["test"]["demo_id"]) == n - 3
    hard = task_schema("dabbing").labels.index("hard")
    assert (got["train"]["label"] == hard).all() and (got["test"]["label"] == hard).all()


def _info(folder, **changes):
    info = json.loads((folder / INFO_PATH).read_text())
    for key, value in changes.items():
        if value is None:
            info["features"].pop(key)
        else:
            info[key] = value
    (folder / INFO_PATH).write_text(json.dumps(info))


def _episodes(folder, column, value):
    episodes = pd.read_parquet(folder / EPISODES_FILE)
    episodes[column] = [value] + episodes[column].tolist()[1:]
    episodes.to_parquet(folder / EPISODES_FILE, index=False)


BAD = {
    "no-info": (lambda d: (d / INFO_PATH).unlink(), "no meta/info.json; not a LeRobot dataset"),
    "wrong-fps": (lambda d: _info(d, fps=30), "fps 30; weak-label-lfd trajectories are sampled at 10 Hz"),
    "old-version": (lambda d: _info(d, codebase_version="v2.1"), "codebase_version 'v2.1'"),
    "no-effort": (lambda d: _info(d, **{"observation.effort": None}), "no feature 'observation.effort'"),
    "no-camera": (lambda d: _info(d, **{IMAGE_KEY: None}), "no observation.images.* feature"),
    "unknown-label": (lambda d: _episodes(d, "weak_label", "sideways"), "episode 0: unknown dabbing label 'sideways'"),
    "bad-split": (lambda d: _episodes(d, "split", "validation"), "episode 0 has split 'validation'"),
    "no-data": (lambda d: shutil.rmtree(d / "data"), "no data/chunk-*/file-*.parquet files"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_lerobot_dataset_is_one_line_and_writes_nothing(exported, tmp_path, capsys, case):
    spoil, needle = BAD[case]
    folder = _copy(exported, tmp_path)
    spoil(folder)
    out = tmp_path / "o"
    assert main(["data", "import", str(folder), "--format", "lerobot", "--task", "dabbing", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("weaklfd: error: ") and err.count("\n") == 1 and needle in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy"]  # no output, no staging folder


def test_a_label_csv_outside_the_vocabulary_is_refused(exported, tmp_path, capsys):
    csv = tmp_path / "labels.csv"
    csv.write_text("0,sideways\n")
    argv = ["data", "import", str(exported), "--format", "lerobot", "--task", "dabbing", "--labels", str(csv),
            "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "unknown dabbing label 'sideways'" in capsys.readouterr().err
    csv.write_text("0,soft\n")
    assert main(argv) == 2
    assert "no label for episode 1" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["labels.csv"]


def test_a_hub_id_that_cannot_be_downloaded_is_one_line(tmp_path, capsys, monkeypatch):
    def offline(**kwargs):
        raise OSError("We have no connection\nto the Hub")

    monkeypatch.setattr(huggingface_hub, "snapshot_download", offline)  # never the network in tests
    assert main(["data", "import", "someone/lerobot-set", "--format", "lerobot", "--task", "dabbing",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err == ("weaklfd: error: someone/lerobot-set: not a local folder, and the Hub dataset could not be "
                   "downloaded (We have no connection to the Hub)\n")
    assert main(["data", "import", str(tmp_path / "nowhere" / "x" / "y"), "--format", "lerobot", "--task", "dabbing",
                 "--out", str(tmp_path / "o")]) == 2
    assert "no such LeRobot dataset folder" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_export_refuses_to_replace_what_is_not_an_export(source, exported, tmp_path, capsys):
    out = tmp_path / "ldir"
    argv = ["data", "export", str(source), "--format", "lerobot", "--task", "dabbing", "--out", str(out)]
    assert main(argv) == 0
    capsys.readouterr()
    assert main(argv) == 2
    assert capsys.readouterr().err == f"weaklfd: error: {out} exists; pass --overwrite to replace it\n"
    (out / "notes.txt").write_text("mine")
    assert main([*argv, "--overwrite"]) == 2
    assert "holds notes.txt, which no export writes" in capsys.readouterr().err
    (out / "notes.txt").unlink()
    assert main([*argv, "--overwrite"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ldir"]
    with pytest.raises(DatasetError, match="no such folder|missing|not a dataset|README"):
        export_lerobot(tmp_path / "missing", tmp_path / "x")


def test_rosbag_needs_labels_and_its_importer(tmp_path, capsys, monkeypatch):
    base = ["data", "import", str(tmp_path), "--format", "rosbag", "--task", "dabbing", "--out", str(tmp_path / "o")]
    assert main(base) == 2
    assert "--format rosbag needs --labels CSV" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "datamodules.rosbag_import", None)  # as if the module were not installed
    assert main([*base, "--labels", str(tmp_path / "l.csv")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("weaklfd: error: ROS bag import is not available") and err.count("\n") == 1


def test_rosbag_options_are_passed_through(tmp_path, capsys, monkeypatch):
    import types

    seen = {}

    def fake(source, task, labels, out_dir, **kwargs):
        seen.update(source=source, task=task, labels=labels, out=out_dir, **kwargs)
        raise DatasetError("stopped here")

    monkeypatch.setitem(sys.modules, "datamodules.rosbag_import", types.SimpleNamespace(import_rosbags=fake))
    argv = ["data", "import", str(tmp_path), "--format", "rosbag", "--task", "pouring", "--labels", "l.csv",
            "--out", str(tmp_path / "o"), "--image-topic", "/kinect/rgb", "--camera-info-topic", "/kinect/info"]
    assert main(argv) == 2 and "stopped here" in capsys.readouterr().err
    assert seen["joint_topic"] == "/joint_states" and seen["image_topic"] == "/kinect/rgb"
    assert seen["camera_info_topic"] == "/kinect/info" and seen["overwrite"] is False and seen["task"] == "pouring"


def test_topics_are_refused_outside_rosbag(tmp_path, capsys):
    argv = ["data", "import", str(tmp_path), "--task", "dabbing", "--out", str(tmp_path / "o"), "--image-topic", "/x"]
    assert main(argv) == 2
    assert "--image-topic is read with --format rosbag only" in capsys.readouterr().err


def test_labels_and_splits_from_the_task_strings_and_info_alone(source, exported, tmp_path):
    folder = _copy(exported, tmp_path)
    episodes = pd.read_parquet(folder / EPISODES_FILE).drop(columns=["weak_label", "split", "demo_id", "scene_id"])
    episodes.to_parquet(folder / EPISODES_FILE, index=False)  # what another LeRobot writer would leave
    back = tmp_path / "back"
    assert main(["data", "import", str(folder), "--format", "lerobot", "--task", "dabbing", "--out", str(back)]) == 0
    src, got = _rows(source), _rows(back)
    for split in ("train", "test"):
        np.testing.assert_array_equal(src[split]["label"], got[split]["label"])
        np.testing.assert_array_equal(src[split]["joint_efforts"], got[split]["joint_efforts"])
    assert got["test"]["scene_id"][0] == len(src["train"]["demo_id"])  # the episode index stands in


def test_lerobot_s_own_reader_opens_an_export(exported):
    """Runs where LeRobot is installed; lerobot 0.4.4 pins torch<2.11 and datasets<5, so it cannot be installed
    beside this project (datamodules/lerobot.py), and here the test is skipped."""
    lerobot_dataset = pytest.importorskip("lerobot.datasets.lerobot_dataset")
    ds = lerobot_dataset.LeRobotDataset("local/weak-label-lfd", root=exported)
    info = json.loads((exported / INFO_PATH).read_text())
    assert ds.num_episodes == info["total_episodes"] and ds.num_frames == info["total_frames"] and ds.fps == 10
    frame = ds[0]
    assert tuple(frame["observation.state"].shape) == (7,) and frame["task"].startswith("dabbing ")
