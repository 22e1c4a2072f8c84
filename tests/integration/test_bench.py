"""The shipped benchmarks run end to end and report consistent numbers (tiny sizes)."""

from __future__ import annotations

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
