"""The shipped benchmarks run end to end and report consistent numbers (tiny sizes); their counts are checked."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch


def test_bench_eval_counts_and_fk(dataset_dir):
    from weaklfd.bench import bench_eval

    r = bench_eval(str(dataset_dir), num=2, fk_batch=2400)
    assert r["trajectories"] == 5 * 2 * 10 and r["seconds"] > 0
    assert r["fk_poses"] == 2400 and r["fk_max_abs_diff"] < 1e-9
    assert r["fk_poses_per_s"]["weaklfd"] > 0 and r["fk_poses_per_s"]["pytorch_kinematics"] > 0
    assert 0.0 <= r["mean_accuracy"] <= 1.0


def test_profile_parts_add_up(dataset_dir):
    from weaklfd.bench import profile_train_step

    r = profile_train_step(str(dataset_dir), steps=3, warmup=1)
    per = r["per_step"]
    parts = per["data"] + per["losses"] + per["backward"] + per["optimizer"]
    assert abs(parts - per["step"]) < 0.25 * per["step"]  # zero_grad and timer calls are the rest
    assert sum(r["forward"].values()) <= per["losses"] * 1.05
    assert r["parameters"]["trajectory_encoder"] > 1_000_000  # the 4800-wide FC
    assert r["ops"] and all(ms >= 0 for _, ms, _ in r["ops"])


def test_speedups_compares_the_two_layouts_on_the_same_losses(dataset_dir):
    from weaklfd.bench import bench_speedups, reference_layout
    from weaklfd.module import WeakLabelModule

    module = WeakLabelModule()
    opt = module.configure_optimizers()
    assert opt.param_groups[0]["fused"] is True
    reference_layout(module)
    assert module.configure_optimizers().param_groups[0]["fused"] is False
    assert module.net.image_encoder.convs[0].weight.is_contiguous()
    assert WeakLabelModule().net.image_encoder.memory_format is torch.channels_last  # the instance's switch only

    r = bench_speedups(str(dataset_dir), steps=3, warmup=1, repeats=1)
    assert set(r["cpu_s"]) == {"reference", "project"} and all(v > 0 for v in r["cpu_s"].values())
    assert r["loss_max_rel_diff"] < 1e-4  # four steps: rounding has not yet drifted


RECIPE = str(Path(__file__).resolve().parents[2] / "recipes" / "vae_weak.yaml")


@pytest.mark.parametrize("argv", [
    ["bench", "train", "--steps", "0"], ["bench", "train", "--steps", "-1"], ["bench", "train", "--warmup", "-1"],
    ["bench", "train", "--repeats", "0"], ["bench", "speedups", "--steps", "10001"], ["bench", "profile", "--steps", "x"],
    ["bench", "eval", "--num", "0"], ["bench", "build", "--repeats", "101"], ["bench", "load", "--num", "100001"],
    ["bench", "load", "--repeats", "0"], ["bench", "load", "--threads", "0"],
])
def test_bench_counts_out_of_range_are_one_line(argv, capsys):
    from weaklfd.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    flag = next(a for a in argv if a.startswith("--"))
    assert len(err) == 1 and err[0].startswith(f"weaklfd: error: argument {flag}: must be an integer from "), err


def test_every_bench_option_says_its_default(capsys):
    from weaklfd.cli import build_parser

    bench = next(a for a in build_parser()._subparsers._group_actions[0].choices.items() if a[0] == "bench")[1]
    for name, sub in bench._subparsers._group_actions[0].choices.items():
        for action in sub._actions:
            if action.option_strings and action.dest != "help":
                assert action.help and "default" in action.help, (name, action.dest)


def test_mode_environments():
    from weaklfd.bench import mode_env

    ours, default = mode_env("weaklfd", threads=1), mode_env("default")
    assert ours["OMP_WAIT_POLICY"] == "PASSIVE" and ours["OMP_NUM_THREADS"] == ours["MKL_NUM_THREADS"] == "1"
    assert "OMP_WAIT_POLICY" not in default and "OMP_NUM_THREADS" not in default and default["WEAKLFD_THREADS"] == "off"
    with pytest.raises(ValueError):
        mode_env("spin")


def test_load_probe_times_each_work_alone_and_beside_the_load(dataset_dir):
    from weaklfd.bench import load_probe

    r = load_probe(str(dataset_dir), RECIPE, steps=2, warmup=1, num=1, load_threads=1)
    for work in ("fit", "eval"):
        for case in ("alone", "beside"):
            assert r["runs"][work][case]["wall_s"] > 0 and r["runs"][work][case]["cpu_s"] > 0, (work, case)
    assert r["threads"] == torch.get_num_threads()


@pytest.mark.slow
def test_bench_load_end_to_end(dataset_dir, tmp_path):
    """Both modes in their own interpreters (each imports Lightning: about a minute here)."""
    import json

    from weaklfd.cli import main

    out = tmp_path / "load.json"
    assert main(["bench", "load", "--data", str(dataset_dir), "--recipe", RECIPE, "--steps", "2", "--warmup", "1",
                 "--num", "1", "--repeats", "1", "--threads", "1", "--load-threads", "1", "--out", str(out)]) == 0
    r = json.loads(out.read_text())
    assert set(r["modes"]) == {"weaklfd", "default"} and r["uptime"]["before"]
    assert r["modes"]["weaklfd"]["wait_policy"] == "PASSIVE" and r["modes"]["weaklfd"]["threads"] == 1
    assert r["modes"]["default"]["wait_policy"] is None
    for mode in r["modes"].values():
        assert mode["fit"]["ratio"] > 0 and mode["eval"]["ratio"] > 0


def test_bench_load_without_its_recipe_is_one_line(tmp_path, capsys):
    from weaklfd.cli import main

    assert main(["bench", "load", "--recipe", str(tmp_path / "none.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"weaklfd: error: no recipe at {tmp_path / 'none.yaml'} (run from the repository root or pass --recipe)"]
