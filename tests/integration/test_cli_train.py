"""The training/generation CLI as a user runs it: resume, generate, and one-line errors."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import torch

from conftest import RECIPES, fit
from weaklfd.cli import main


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("weaklfd: error:"), err
    return err[0]


def test_unknown_class_in_a_recipe_is_one_line(tmp_path, dataset_dir, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((RECIPES / "smoke.yaml").read_text().replace("weaklfd.nn.GaussianKL", "weaklfd.nn.NoSuchPrior"))
    capsys.readouterr()
    assert fit(bad, dataset_dir, tmp_path) == 2
    assert "NoSuchPrior" in _one_error_line(capsys)


def test_corrupt_and_other_task_checkpoints_are_one_line(tmp_path, dataset_dir, smoke_ckpt, capsys):
    corrupt = tmp_path / "corrupt.ckpt"
    corrupt.write_bytes(b"not a checkpoint" * 10)
    capsys.readouterr()
    args = ["test", "--config", str(RECIPES / "smoke.yaml"), "--data.path", str(dataset_dir)]
    assert main(args + ["--ckpt_path", str(corrupt)]) == 2
    assert "corrupt" in _one_error_line(capsys)
    # the smoke model is a dabbing model: a pouring run refuses it
    assert main(args + ["--data.task", "pouring", "--ckpt_path", str(smoke_ckpt)]) == 2
    assert "dabbing model, not pouring" in _one_error_line(capsys)


def test_resume_from_last_continues_exactly(tmp_path, dataset_dir):
    extra = ["--trainer.limit_train_batches", "3", "--trainer.limit_val_batches", "1"]
    straight, resumed = tmp_path / "straight", tmp_path / "resumed"
    assert fit(RECIPES / "smoke.yaml", dataset_dir, straight, *extra) == 0
    # the same run stopped after one epoch, then resumed from its last checkpoint
    once = extra
    assert fit(RECIPES / "smoke.yaml", dataset_dir, resumed, *once, "--trainer.max_epochs", "1") == 0
    last = resumed / "smoke/version_0/checkpoints/last.ckpt"
    assert fit(RECIPES / "smoke.yaml", dataset_dir, resumed, *once, "--ckpt_path", str(last)) == 0
    a = torch.load(straight / "smoke/version_0/checkpoints/last.ckpt", weights_only=True)
    b = torch.load(resumed / "smoke/version_1/checkpoints/last.ckpt", weights_only=True)
    assert a["global_step"] == b["global_step"] == 6
    differ = [k for k, v in a["state_dict"].items() if not torch.equal(v, b["state_dict"][k])]
    assert not differ, differ


@pytest.fixture()
def scene_png(tmp_path, dataset_dir):
    import datasets

    image = datasets.load_dataset(str(dataset_dir), "dabbing", split="test").with_format("numpy")[0]["image"]
    path = tmp_path / "scene.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path


def test_generate_writes_npz_json_and_png(tmp_path, smoke_ckpt, scene_png, capsys):
    out = tmp_path / "gen"
    args = ["generate", "--ckpt", str(smoke_ckpt), "--image", str(scene_png), "--num", "3", "--out", str(out)]
    assert main(args + ["--spec", "press hard and slowly left of the cube"]) == 0
    npz = np.load(out / "trajectories.npz")
    assert npz["positions"].shape == (3, 240, 7) and npz["efforts"].shape == (3, 240, 7)
    record = json.loads((out / "trajectories.json").read_text())
    assert record["labels"] == {"lateral": "left", "force": "hard", "speed": "slow"}
    assert len(record["trajectories"]) == 3 and len(record["trajectories"][0]["points"]) == 240
    assert record["joint_names"][1] == "r_shoulder_lift_joint"
    assert cv2.imread(str(out / "trajectories.png")).shape == (600, 1600, 3)
    judged = record["heuristics"]  # the heuristics' verdict, in the record and on the console
    assert judged["of"] == 3 and len(judged["mismatches"]) == 3
    assert judged["matched"] == sum(note == "" for note in judged["mismatches"])
    assert f"heuristics: {judged['matched']}/3 match the specification" in capsys.readouterr().out


def test_verdict_line_counts_each_mismatch():
    from weaklfd.generation import verdict_line

    verdicts = [(True, ""), (False, "force=soft"), (False, "force=soft, speed=fast")]
    assert verdict_line(verdicts) == "heuristics: 1/3 match the specification; judged otherwise: force=soft 2, speed=fast 1"
    assert verdict_line([(True, "")] * 2) == "heuristics: 2/2 match the specification"


@pytest.mark.parametrize(
    "spec, image_kind, expected",
    [
        ("press hard", "wrong_size", "expected 128x128"),
        ("press hard", "not_image", "not an image"),
        ("press gently wobbly", "ok", "unknown word 'wobbly'"),
        ("soft hard", "ok", "both force labels"),
    ],
)
def test_generate_bad_input_is_one_line_and_writes_nothing(tmp_path, smoke_ckpt, scene_png, capsys, spec, image_kind, expected):
    image = scene_png
    if image_kind == "wrong_size":
        image = tmp_path / "big.png"
        cv2.imwrite(str(image), np.zeros((64, 96, 3), np.uint8))
    elif image_kind == "not_image":
        image = tmp_path / "notes.png"
        image.write_text("hello")
    out = tmp_path / "gen"
    capsys.readouterr()
    assert main(["generate", "--ckpt", str(smoke_ckpt), "--image", str(image), "--spec", spec, "--out", str(out)]) == 2
    assert expected in _one_error_line(capsys)
    assert not out.exists()


@pytest.mark.slow
def test_ddp_on_two_cpu_processes(tmp_path, dataset_dir):
    extra = ["--trainer.strategy", "ddp", "--trainer.devices", "2", "--trainer.max_epochs", "1",
             "--trainer.logger.init_args.save_dir", str(tmp_path)]
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-m", "weaklfd.cli", "fit", "--config", str(RECIPES / "smoke.yaml"),
         "--data.path", str(dataset_dir), *extra],
        capture_output=True, text=True, timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert list(tmp_path.glob("smoke/version_0/checkpoints/last.ckpt"))


def test_evaluate_scores_every_label_and_composition(smoke_ckpt, dataset_dir):
    from weaklfd.evaluation import evaluate_model

    result = evaluate_model(smoke_ckpt, dataset_dir, num=2)
    assert result["scenes"] == 5
    assert set(result["single"]) == {"left", "right", "front", "behind", "soft", "hard", "short", "long", "slow", "fast"}
    assert all(0.0 <= v["acc_mean"] <= 1.0 for v in result["single"].values())
    assert len(result["composition"]) == 8


def test_bench_train_times_both_loops(dataset_dir):
    from weaklfd.bench import bench_train

    r = bench_train(str(dataset_dir), steps=2, warmup=1, repeats=1)
    assert r["lightning_s"] > 0 and r["plain_s"] > 0 and r["ratio"] == r["lightning_s"] / r["plain_s"]


@pytest.mark.parametrize("flag,value", [("--trainer.logger.init_args.name", "../outside"), ("--trainer.logger.init_args.version", "a/b"),
                                        ("--run_name", "runs/../../x"), ("--trainer.logger.init_args.version", "..")])
def test_a_run_name_that_leaves_save_dir_is_one_line(tmp_path, dataset_dir, capsys, flag, value):
    capsys.readouterr()
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path / "runs", flag, value) == 2
    line = _one_error_line(capsys)
    assert flag in line and "single folder name" in line
    assert not any(tmp_path.rglob("*"))  # nothing written, inside save_dir or out of it


@pytest.mark.parametrize("key,value", [("epoch", "1"), ("global_step", "12"), ("epoch", 1.5), ("global_step", -3)])
def test_a_checkpoint_whose_progress_is_not_an_integer_is_refused(tmp_path, dataset_dir, smoke_ckpt, capsys, key, value):
    from weaklfd.checkpoint import read_checkpoint

    ckpt = torch.load(smoke_ckpt, weights_only=True)
    ckpt[key] = value
    bad = tmp_path / "bad.ckpt"
    torch.save(ckpt, bad)
    with pytest.raises(ValueError, match=f"its {key} is {value!r}, not a non-negative integer"):
        read_checkpoint(bad)
    capsys.readouterr()
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, "--ckpt_path", str(bad)) == 2  # a resume
    assert f"its {key} is" in _one_error_line(capsys)
