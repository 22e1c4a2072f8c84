"""`weaklfd evaluate --out`: metrics.json in its documented shape, strict JSON, one-line errors."""

from __future__ import annotations

import json

import pytest
import torch

from weaklfd.cli import main
from weaklfd.conditioning import DEFAULT_EMPHASIS

LABELS = {"left", "right", "front", "behind", "soft", "hard", "short", "long", "slow", "fast"}


def _strict_load(path):
    def refuse(name):
        raise ValueError(f"non-standard constant {name}")

    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.fixture(scope="module")
def metrics(smoke_ckpt, dataset_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    assert main(["evaluate", "--ckpt", str(smoke_ckpt), "--data", str(dataset_dir), "--out", str(out), "--num", "3", "--quiet"]) == 0
    return _strict_load(out / "metrics.json"), out


def test_metrics_json_has_its_documented_shape(metrics, dataset_dir):
    m, _ = metrics
    assert {"task", "model", "single", "composition", "disentanglement", "reconstruction_mse", "num", "scenes", "seed"} <= set(m)
    assert m["task"] == "dabbing" and m["num"] == 3 and m["scenes"] == 5 and m["seed"] == 0
    assert {"variant", "recipe", "epoch", "checkpoint_sha256"} <= set(m["model"])
    assert m["model"]["variant"] == "vae_weak" and m["model"]["epoch"] == 2 and len(m["model"]["checkpoint_sha256"]) == 64
    from weaklfd.provenance import sha256_file

    shas = m["data"]["sha256"]  # the exact data: each of the task's files by its hash
    assert m["data"]["path"] == str(dataset_dir) and "test-00000-of-00001.parquet" in shas and "stats.json" in shas
    assert shas["test-00000-of-00001.parquet"] == sha256_file(dataset_dir / "dabbing" / "test-00000-of-00001.parquet")
    assert m["environment"]["torch"] == torch.__version__ and m["environment"]["cpu_capability"]
    from importlib.metadata import version

    assert m["environment"]["packages"]["pyarrow"] == version("pyarrow")  # what wrote and read the parquet bytes
    assert set(m["single"]) == LABELS
    for label, r in m["single"].items():
        assert {"acc_mean", "acc_std", "mae"} <= set(r)
        assert 0.0 <= r["acc_mean"] <= 1.0 and r["acc_std"] >= 0.0 and len(r["acc_per_scene"]) == 5
        if label in ("soft", "hard", "short", "long", "slow", "fast"):
            assert r["mae"] is None  # MAE only for spatial labels
        elif r["acc_mean"] < 1.0:
            assert r["mae"] is not None and r["mae"] > 0
    assert len(m["composition"]) == 8 and "hard long fast" in m["composition"]
    assert all({"acc_mean", "acc_std"} <= set(v) for v in m["composition"].values())
    d = m["disentanglement"]
    assert {"mig", "sap", "dci_disentanglement", "dci_completeness", "dci_informativeness", "axis_purity"} <= set(d)
    assert set(d["axis_purity"]) == {"lateral", "depth", "force", "duration", "speed"}
    assert m["reconstruction_mse"] > 0
    assert m["spread"] == 1.0 and all(r["variety"] > 0 for r in m["single"].values())
    assert m["emphasis"] == DEFAULT_EMPHASIS != 1.0 and m["completes_how_groups"]  # the default draws


def test_every_label_and_composition_stands_beside_the_demonstrators(metrics, dataset_dir):
    m, _ = metrics
    reference = json.loads((dataset_dir / "dabbing" / "agreement.json").read_text())
    assert m["demonstrators"]["source"] == reference["source"] and m["demonstrators"]["per_label"] == 10
    spatial = m["composition_spatial"]
    assert len(spatial) == 32 and "left hard long fast" in spatial and "behind soft short slow" in spatial
    parts = [(m["single"], "labels"), (m["composition"], "compositions"), (spatial, "composition_spatial")]
    parts += [(entries, "compositions") for entries in m["composition_by_sampler"].values()]
    for entries, part in parts:
        for name, r in entries.items():
            share = reference[part][name]["share"]
            assert r["demonstrators"] == share
            assert r["ratio"] == (None if not share else pytest.approx(r["acc_mean"] / share))
            assert len(r["acc_per_scene"]) == 5
            share = reference["test_scenes"][part][name]["share"]  # the same demonstrators in the test scenes
            assert r["demonstrators_scenes"] == share
            assert r["ratio_scenes"] == (None if not share else pytest.approx(r["acc_mean"] / share))
    assert m["demonstrators"]["test_scenes"]["source"] == reference["test_scenes"]["source"]


def test_workspace_scores_cover_the_workspace_scenes(metrics):
    m, _ = metrics
    w = m["workspace"]
    assert w["scenes"] == len(w["scene_ids"]) >= 30 and w["num"] == 3
    assert set(w["spatial"]) == {"left", "right", "front", "behind"} and set(w["slope"]) == {"u", "v"}
    for r in w["spatial"].values():
        assert len(r["acc_per_scene"]) == w["scenes"] and r["worst_scene"] == min(r["acc_per_scene"])
        assert r["share_on_side"] == pytest.approx(r["acc_mean"]) and r["worst_scene_id"] in w["scene_ids"]


def test_spread_zero_draws_every_label_s_typical_trajectory(smoke_ckpt, dataset_dir):
    from weaklfd.evaluation import evaluate_model

    from weaklfd.pretrained import load_model

    m = evaluate_model(smoke_ckpt, dataset_dir, num=3, spread=0.0)
    assert m["spread"] == 0.0
    # every draw is the mean of its completed specification: one trajectory per combination of the how labels left out
    net, image = load_model(smoke_ckpt).net, torch.rand(3, 128, 128)
    for spec, combinations in (({0: 1}, 8), ({3: 1}, 4), ({0: 1, 2: 1, 3: 0, 4: 1}, 1)):
        c = net.generate(image, spec, n=200, seed=0, spread=0.0)["c"]
        assert 1 <= len(torch.unique(c, dim=0)) <= combinations
        assert len(torch.unique(net.generate(image, spec, n=20, seed=0, spread=0.0, complete=False)["c"], dim=0)) == 1


def test_mean_is_the_mean_over_scenes(metrics):
    m, _ = metrics
    for r in m["single"].values():
        scenes = torch.tensor(r["acc_per_scene"], dtype=torch.float64)
        assert r["acc_mean"] == pytest.approx(float(scenes.mean()))
        assert r["acc_std"] == pytest.approx(float(scenes.std(correction=0)))


def test_evaluation_is_reproducible(metrics, smoke_ckpt, dataset_dir):
    from weaklfd.evaluation import evaluate_model, strict

    m, _ = metrics
    again = strict(evaluate_model(smoke_ckpt, dataset_dir, num=3))
    assert again["single"] == m["single"] and again["composition"] == m["composition"]


BAD_SETTINGS = [("--num", v, "--num must be an integer from 1 to 10000") for v in ("0", "-3", "abc", "1.5", "10001")]
BAD_SETTINGS += [(flag, v, f"{flag} must be a") for flag in ("--spread", "--emphasis") for v in ("-1", "abc", "nan")]


@pytest.mark.parametrize("flag,value,message", BAD_SETTINGS)
def test_bad_setting_is_one_line_and_nothing_written(flag, value, message, smoke_ckpt, dataset_dir, tmp_path, capsys):
    out = tmp_path / "eval"
    code = main(["evaluate", "--ckpt", str(smoke_ckpt), "--data", str(dataset_dir), "--out", str(out), flag, value])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"weaklfd: error: {message}")
    assert not out.exists()


def test_missing_checkpoint_is_one_line(tmp_path, dataset_dir, capsys):
    assert main(["evaluate", "--ckpt", str(tmp_path / "nope.ckpt"), "--data", str(dataset_dir), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("weaklfd: error:")
    assert not (tmp_path / "o").exists()


def test_strict_json_has_no_nan(tmp_path):
    from weaklfd.evaluation import read_metrics, write_json

    path = write_json(tmp_path / "m.json", {"a": float("nan"), "b": [1.0, float("inf")], "c": {"d": 2}})
    assert _strict_load(path) == {"a": None, "b": [1.0, None], "c": {"d": 2}}
    (tmp_path / "bad.json").write_text('{"a": NaN}')
    with pytest.raises(ValueError, match="NaN"):
        read_metrics(tmp_path / "bad.json")


def test_write_is_atomic_on_failure(tmp_path):
    from weaklfd.evaluation import write_atomic

    target = tmp_path / "metrics.json"
    target.write_text("old")

    def fail(tmp):
        tmp.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_atomic(target, fail)
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]  # no temporary left behind
