"""Reliability of the training CLI: resume keeps the whole metrics history, a checkpoint swapped
after its check runs no code, a fit reports where its checkpoints are, one writer per run folder."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import torch

from conftest import RECIPES, fit
from weaklfd.checkpoint import read_checkpoint
from weaklfd.cli import main
from weaklfd.pretrained import load_model

SHORT = ["--trainer.limit_train_batches", "3", "--trainer.limit_val_batches", "1"]


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _rows_text(text):
    return list(csv.DictReader(io.StringIO(text)))


def test_resume_keeps_the_whole_metrics_history(tmp_path, dataset_dir):
    straight, resumed = tmp_path / "straight", tmp_path / "resumed"
    assert fit(RECIPES / "smoke.yaml", dataset_dir, straight, *SHORT) == 0
    fixed = ["--trainer.logger.init_args.version", "0"]  # resume into the same run folder
    assert fit(RECIPES / "smoke.yaml", dataset_dir, resumed, *SHORT, *fixed, "--trainer.max_epochs", "1") == 0
    assert fit(RECIPES / "smoke.yaml", dataset_dir, resumed, *SHORT, *fixed, "--ckpt_path", "last") == 0
    a = _rows(straight / "smoke/version_0/metrics.csv")
    b = _rows(resumed / "smoke/version_0/metrics.csv")
    assert sorted({r["epoch"] for r in b}) == ["0", "1"]  # epoch 0 was logged by the first process
    key = lambda r: (r["epoch"], r["step"], r.get("val/loss", ""), r.get("train/loss", ""))
    assert sorted(map(key, a)) == sorted(map(key, b))  # the same rows, the same values, no duplicates
    # into a new version folder too: the checkpoint's own run supplies the earlier rows
    last = resumed / "smoke/version_0/checkpoints/last.ckpt"
    assert fit(RECIPES / "smoke.yaml", dataset_dir, resumed, *SHORT, "--trainer.max_epochs", "3", "--ckpt_path", str(last)) == 0
    c = _rows(resumed / "smoke/version_1/metrics.csv")
    assert sorted({r["epoch"] for r in c}) == ["0", "1", "2"]
    # resuming a finished run trains nothing and keeps its history byte for byte, the run named or not
    for run, named in (("version_0", fixed), ("version_1", [])):
        before = (resumed / "smoke" / run / "metrics.csv").read_bytes()
        assert fit(RECIPES / "smoke.yaml", dataset_dir, resumed, *SHORT, *named, "--ckpt_path", "last") == 0
        assert (resumed / "smoke" / run / "metrics.csv").read_bytes() == before, run
    before_test = (resumed / "smoke/version_0/metrics.csv").read_text()
    # and a test into a run's folder adds its row after the fit's
    test = ["test", "--config", str(RECIPES / "smoke.yaml"), "--data.path", str(dataset_dir), "--trainer.limit_test_batches", "2",
            "--trainer.logger.init_args.save_dir", str(resumed), *fixed, "--ckpt_path", str(last)]
    assert main(test) == 0
    rows = _rows(resumed / "smoke/version_0/metrics.csv")
    earlier = _rows_text(before_test)
    assert [{k: r[k] for k in earlier[0]} for r in rows[:-1]] == earlier  # the fit's rows, and one more
    assert rows[-1]["test/loss"] and not any(r["test/loss"] for r in rows[:-1])


def test_ckpt_path_last_resumes_the_newest_run_in_its_folder(tmp_path, dataset_dir, capsys):
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, *SHORT, "--trainer.max_epochs", "1") == 0
    capsys.readouterr()
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, *SHORT, "--ckpt_path", "last") == 0  # no version named
    last = tmp_path / "smoke/version_0/checkpoints/last.ckpt"
    assert f"resuming {last} (--trainer.logger.init_args.version 0)" in capsys.readouterr().out
    assert not (tmp_path / "smoke/version_1").exists()  # not a fresh run in a new folder
    assert read_checkpoint(last)["epoch"] == 1
    assert sorted({r["epoch"] for r in _rows(tmp_path / "smoke/version_0/metrics.csv")}) == ["0", "1"]
    # no run to resume: refused in one line, nothing written
    empty = tmp_path / "elsewhere"
    assert fit(RECIPES / "smoke.yaml", dataset_dir, empty, *SHORT, "--ckpt_path", "last") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--ckpt_path last: no run folder under" in err[0] and not empty.exists()
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, *SHORT, "--trainer.logger.init_args.version", "5", "--ckpt_path", "last") == 2
    assert "there is no last checkpoint in" in capsys.readouterr().err and not (tmp_path / "smoke/version_5").exists()


def test_fit_prints_where_the_checkpoints_are_and_the_final_metrics(tmp_path, dataset_dir, capsys):
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, *SHORT, "--trainer.max_epochs", "1") == 0
    out = capsys.readouterr().out
    assert f"checkpoints: {tmp_path / 'smoke/version_0/checkpoints'}" in out and "last.ckpt" in out
    assert "final (epoch 0):" in out and "val/loss" in out and "train/loss" in out
    assert not (tmp_path / "smoke/version_0/.lock").exists()  # the run folder's lock goes with the run


def test_a_checkpoint_swapped_after_its_check_runs_no_code(tmp_path, smoke_ckpt, monkeypatch):
    marker = tmp_path / "payload-ran"

    class Evil:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    evil = tmp_path / "evil.ckpt"
    torch.save({"state_dict": {}, "hyper_parameters": {"task": "dabbing"}, "x": Evil()}, evil)
    link = tmp_path / "model.ckpt"
    link.symlink_to(smoke_ckpt)
    real_load = torch.load
    loads = []

    def load_then_flip(*args, **kwargs):  # the attacker flips the link right after the first read
        out = real_load(*args, **kwargs)
        loads.append(kwargs.get("weights_only"))
        if link.is_symlink() and os.readlink(link) != str(evil):
            link.unlink()
            link.symlink_to(evil)
        return out

    monkeypatch.setattr(torch, "load", load_then_flip)
    net = load_model(link).net
    assert not marker.exists() and loads == [True]  # one load, tensors only
    assert os.readlink(link) == str(evil)  # the swap did happen
    good = read_checkpoint(smoke_ckpt)["state_dict"]
    assert all(torch.equal(v, good[f"net.{k}"]) for k, v in net.state_dict().items())  # the checked bytes were used
    # and the flipped target itself is refused without running its payload
    monkeypatch.setattr(torch, "load", real_load)
    try:
        load_model(link)
    except ValueError as err:
        assert "corrupt or not a PyTorch checkpoint" in str(err)
    assert not marker.exists()


def test_checkpoints_are_written_atomically(tmp_path, monkeypatch):
    from weaklfd.commands.train import SafeCheckpointIO

    target = tmp_path / "checkpoints" / "last.ckpt"
    io_ = SafeCheckpointIO()
    io_.save_checkpoint({"a": torch.ones(2)}, target)
    before = target.read_bytes()

    def killed_mid_write(self, data):  # the process dies after the first bytes of the new file
        with open(self, "wb") as f:
            f.write(data[:10])
        raise KeyboardInterrupt

    monkeypatch.setattr(Path, "write_bytes", killed_mid_write)
    try:
        io_.save_checkpoint({"a": torch.zeros(2)}, target)
    except KeyboardInterrupt:
        pass
    assert target.read_bytes() == before and os.listdir(target.parent) == ["last.ckpt"]


def test_a_kill_while_a_checkpoint_is_serialised_keeps_the_old_file(tmp_path, monkeypatch):
    from weaklfd.commands.train import SafeCheckpointIO

    target = tmp_path / "checkpoints" / "last.ckpt"
    io_ = SafeCheckpointIO()
    io_.save_checkpoint({"a": torch.ones(2)}, target)
    before = target.read_bytes()

    def killed(*args, **kwargs):  # the process dies while the new bytes are being written
        raise KeyboardInterrupt

    monkeypatch.setattr(torch, "save", lambda obj, f, *a, **k: (f.write(b"partial"), killed()))
    try:
        io_.save_checkpoint({"a": torch.zeros(2)}, target)
    except KeyboardInterrupt:
        pass
    assert target.read_bytes() == before and os.listdir(target.parent) == ["last.ckpt"]


def test_an_adversarial_fit_resumes_with_its_optimiser_state_on_the_right_parameters(tmp_path, dataset_dir, capsys):
    # two optimisers; the discriminator's once came from a set, whose order changed between processes,
    # so the resumed Adam moments landed on tensors of other shapes and the first step crashed
    aae = ["--model.network.regularizer", "weaklfd.nn.AdversarialUniform", "--trainer.logger.init_args.version", "0"]
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, *SHORT, *aae, "--trainer.max_epochs", "1") == 0
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, *SHORT, *aae, "--ckpt_path", "last") == 0
    ckpt = read_checkpoint(tmp_path / "smoke/version_0/checkpoints/last.ckpt")
    assert ckpt["epoch"] == 1
    from weaklfd.module import WeakLabelModule

    module = WeakLabelModule(**{k: v for k, v in ckpt["hyper_parameters"].items() if not k.startswith("_")})
    module.load_state_dict(ckpt["state_dict"])
    groups = module.optimised_parameters()
    for params, saved in zip(groups, ckpt["optimizer_states"]):
        assert [tuple(saved["state"][i]["exp_avg"].shape) for i in range(len(params))] == [tuple(p.shape) for p in params]
    # a checkpoint written the old way (moments out of order) is refused in one line, not resumed
    state = ckpt["optimizer_states"][1]["state"]
    state[0], state[2] = state[2], state[0]
    shuffled = tmp_path / "shuffled.ckpt"
    torch.save(ckpt, shuffled)
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, *SHORT, *aae, "--trainer.max_epochs", "3", "--ckpt_path", str(shuffled)) == 2
    assert "optimiser 1 state does not fit its parameters" in capsys.readouterr().err
    assert sorted({r["epoch"] for r in _rows(tmp_path / "smoke/version_0/metrics.csv")}) == ["0", "1"]  # nothing lost
