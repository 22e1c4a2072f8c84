"""build_dataset: layout, offline loading, determinism, atomicity and the card."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import yaml
from fakes import build_fake, fake_simulate

from datamodules.build import build_dataset
from datamodules.validate import read_card_metadata
from weaklfd.errors import DatasetError
from weaklfd.schema import JOINT_NAMES, task_schema

FILES = ("train-00000-of-00001.parquet", "test-00000-of-00001.parquet", "stats.json", "robot.json")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("built")
    return build_fake(root / "weak-label-lfd", seed=0)


def _files(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_folder_layout(built):
    expected = {"README.md"} | {f"{task}/{name}" for task in ("dabbing", "pouring") for name in FILES}
    assert set(_files(built)) == expected
    assert not list(built.parent.glob("*.tmp-*"))


def test_load_dataset_offline_in_a_separate_process(built, tmp_path):
    code = textwrap.dedent(
        """
        import json
        from datasets import load_dataset
        out = {}
        for name in ("dabbing", "pouring", None):
            d = load_dataset("weak-label-lfd", name) if name else load_dataset("weak-label-lfd")
            row = d["train"].with_format("numpy")[0]
            out[str(name)] = {s: len(d[s]) for s in d} | {
                "labels": d["train"].features["label"].names,
                "shape": list(row["joint_positions"].shape), "image": list(row["image"].shape),
            }
        print(json.dumps(out))
        """
    )
    env = dict(os.environ, HF_DATASETS_OFFLINE="1", HF_HUB_OFFLINE="1", HF_HOME=str(tmp_path / "hf"))
    result = subprocess.run([sys.executable, "-c", code], cwd=built.parent, env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    out = json.loads(result.stdout.strip().splitlines()[-1])
    dabbing, pouring = task_schema("dabbing"), task_schema("pouring")
    assert out["dabbing"]["train"] == 2 * len(dabbing.labels) and out["dabbing"]["test"] == len(dabbing.labels)
    assert out["pouring"]["labels"] == list(pouring.labels)
    assert out["None"] == out["dabbing"]  # no config name -> the default, dabbing
    assert out["dabbing"]["shape"] == [240, 7] and out["pouring"]["image"] == [128, 128, 3]


def test_same_seed_gives_byte_identical_files_and_another_seed_differs(built, tmp_path):
    again = build_fake(tmp_path / "again" / "weak-label-lfd", seed=0)
    other = build_fake(tmp_path / "other" / "weak-label-lfd", seed=1)
    assert _files(again) == _files(built)
    files, other_files = _files(built), _files(other)
    assert files["dabbing/train-00000-of-00001.parquet"] != other_files["dabbing/train-00000-of-00001.parquet"]
    assert files["pouring/stats.json"] != other_files["pouring/stats.json"]


def test_stats_are_per_channel_over_train(built):
    stats = json.loads((built / "dabbing" / "stats.json").read_text())
    train = fake_simulate("dabbing", 0)["train"]
    efforts = np.stack(train["joint_efforts"]).astype(np.float64).reshape(-1, 7)
    np.testing.assert_allclose(stats["joint_efforts"]["max"], efforts.max(0), rtol=1e-8)
    np.testing.assert_allclose(stats["joint_efforts"]["std"], efforts.std(0), rtol=1e-8)
    assert stats["channels"]["joint_positions"] == list(JOINT_NAMES)
    assert stats["units"] == {"joint_positions": "rad", "joint_efforts": "N m"}
    assert stats["computed_over"] == "train split, all 240 padded steps"


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_failure_midway_leaves_no_folder(tmp_path, error):
    def failing(task, seed, on_progress=None):
        if task == "pouring":  # dabbing is done by then
            on_progress(3)
            raise error("simulator crashed")
        return fake_simulate(task, seed, on_progress)

    with pytest.raises(error):
        build_dataset(tmp_path / "weak-label-lfd", simulate_fn=failing, progress=True)
    assert list(tmp_path.iterdir()) == []


def test_simulator_bug_is_rejected_before_writing(tmp_path):
    def buggy(task, seed, on_progress=None):
        splits = fake_simulate(task, seed, on_progress)
        splits["train"]["joint_positions"][3] = np.zeros((239, 7), np.float32)
        return splits

    with pytest.raises(DatasetError, match=r"simulated dabbing/train, row 3 .*joint_positions has shape 239x7"):
        build_dataset(tmp_path / "out", simulate_fn=buggy, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_existing_folder_needs_overwrite(built, tmp_path):
    out = build_fake(tmp_path / "weak-label-lfd", seed=1, tasks=("pouring",))
    with pytest.raises(DatasetError, match="exists; pass --overwrite"):
        build_fake(out, seed=0)
    assert set(_files(out)) == {"README.md"} | {f"pouring/{n}" for n in FILES}
    build_fake(out, seed=0, overwrite=True)
    assert _files(out) == _files(built)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["weak-label-lfd"]


def test_overwrite_refuses_a_folder_that_is_not_a_dataset(tmp_path):
    (tmp_path / "precious").mkdir()
    (tmp_path / "precious" / "notes.txt").write_text("keep me")
    with pytest.raises(DatasetError, match="not a dataset folder"):
        build_fake(tmp_path / "precious", overwrite=True)
    assert (tmp_path / "precious" / "notes.txt").read_text() == "keep me"


def test_unknown_task_is_a_dataset_error(tmp_path):
    with pytest.raises(DatasetError, match="unknown task 'wiping'"):
        build_fake(tmp_path / "out", tasks=("wiping",))


def test_card_metadata_and_prose(built):
    meta = read_card_metadata(built / "README.md")
    assert meta == yaml.safe_load((built / "README.md").read_text().split("---")[1])
    configs = {c["config_name"]: c for c in meta["configs"]}
    assert configs["dabbing"]["default"] is True and "default" not in configs["pouring"]
    assert configs["pouring"]["data_files"] == [
        {"split": "train", "path": "pouring/train-*.parquet"},
        {"split": "test", "path": "pouring/test-*.parquet"},
    ]
    infos = {i["config_name"]: i for i in meta["dataset_info"]}
    names = [f["name"] for f in infos["pouring"]["features"]]
    assert names == list(task_schema("pouring").features())
    assert {s["name"]: s["num_examples"] for s in infos["dabbing"]["splits"]} == {"train": 20, "test": 10}
    assert meta["license"] == "mit" and meta["task_categories"] == ["robotics"]
    assert {"learning-from-demonstration", "weak-supervision", "pr2", "simulated"} <= set(meta["tags"])
    prose = (built / "README.md").read_text()
    assert "**This data is SIMULATED.**" in prose and "https://sites.google.com/view/weak-label-lfd" in prose
    assert "a trajectory is long when its efforts stay within 0.2 of their maximum for more than 50 steps" in " ".join(
        line.lstrip("> ") for line in prose.splitlines()
    )
    assert "simulator ground truth, NOT for training" in prose and "@inproceedings{hristov2021learning" in prose
    assert "`short` (6)" in prose and "| c4 |" in prose


def test_demos_per_label_must_be_a_bounded_integer_and_needs_the_default_simulator(tmp_path):
    for bad in (0, -3, 2.5, True, 501, 10**9):
        with pytest.raises(DatasetError, match="must be an integer from 1 to 500"):
            build_dataset(tmp_path / "d", demos_per_label=bad, progress=False)
    with pytest.raises(DatasetError, match="default simulator"):
        build_dataset(tmp_path / "d", demos_per_label=2, simulate_fn=lambda task, seed, on_progress=None: {}, progress=False)
    assert not (tmp_path / "d").exists()


def test_an_unknown_cooccurrence_or_one_for_a_custom_simulator_is_refused(tmp_path):
    with pytest.raises(DatasetError, match="unknown cooccurrence 'even'; choices are: random, balanced"):
        build_dataset(tmp_path / "d", cooccurrence="even", progress=False)
    with pytest.raises(DatasetError, match="default simulator"):
        build_dataset(tmp_path / "d", cooccurrence="balanced", simulate_fn=lambda task, seed, on_progress=None: {}, progress=False)
    assert not (tmp_path / "d").exists()
