"""weaklfd.atomic (temp + rename, all or none) and datamodules.staging (leftovers of killed builds)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from datamodules.staging import clean_stale, stale_siblings
from weaklfd.atomic import atomic_files, atomic_path, atomic_write_text


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_atomic_write_replaces_only_when_complete(tmp_path):
    target = tmp_path / "a.json"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["a.json"]


def test_atomic_files_all_or_none(tmp_path):
    (tmp_path / "c.png").mkdir()  # the last target cannot be replaced
    with pytest.raises(IsADirectoryError):
        with atomic_files([tmp_path / "a.npz", tmp_path / "b.json", tmp_path / "c.png"]) as tmps:
            for t in tmps:
                t.write_text("x")
    assert sorted(os.listdir(tmp_path)) == ["c.png"]  # neither a.npz nor b.json appeared
    with atomic_files([tmp_path / "a.npz", tmp_path / "b.json"]) as (a, b):
        assert a.suffix == ".npz" and a.parent == tmp_path  # the suffix is kept for format-by-name writers
        a.write_text("1")
        b.write_text("2")
    assert sorted(os.listdir(tmp_path)) == ["a.npz", "b.json", "c.png"]


def test_stale_staging_of_dead_builds_is_removed_and_a_half_swap_restored(tmp_path):
    out = tmp_path / "weak-label-lfd"
    dead = _dead_pid()
    tmp_dead = tmp_path / f"weak-label-lfd.tmp-{dead}"
    tmp_live = tmp_path / f"weak-label-lfd.tmp-{os.getppid()}"  # a live process: a concurrent build
    old_dead = tmp_path / f"weak-label-lfd.old-{dead}"
    for d in (tmp_dead, tmp_live, old_dead):
        d.mkdir()
    (old_dead / "README.md").write_text("the previous dataset")
    assert {p for _, _, p in stale_siblings(out)} == {tmp_dead, old_dead}
    clean_stale(out)  # killed between moving the old folder out and the new one in: restore the old
    assert (out / "README.md").read_text() == "the previous dataset"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, tmp_live.name])
    old_again = tmp_path / f"weak-label-lfd.old-{dead}"
    old_again.mkdir()
    clean_stale(out)  # out exists: a dead swap folder is just removed
    assert not old_again.exists() and (out / "README.md").is_file()


def test_build_cleans_what_a_killed_build_left(tmp_path):
    from fakes import build_fake

    dead = _dead_pid()
    stale = tmp_path / f"d.tmp-{dead}"
    stale.mkdir()
    (stale / "junk.parquet").write_bytes(b"x" * 100)
    build_fake(tmp_path / "d", tasks=("dabbing",))
    assert not stale.exists() and (tmp_path / "d" / "README.md").is_file()


def test_a_killed_writers_staging_file_is_removed_by_the_next_write(tmp_path):
    from weaklfd.atomic import clean_stale as clean_stale_files
    from weaklfd.atomic import temp_sibling

    target = tmp_path / "trajectories.npz"
    dead, live = _dead_pid(), os.getppid()
    stale, other = temp_sibling(target, pid=dead), temp_sibling(target, pid=live)
    assert stale.name == f".trajectories.npz.tmp-{dead}.npz"  # the writer's pid in the name
    stale.write_bytes(b"half a file")  # what kill -9 of a writer leaves
    other.write_bytes(b"a concurrent writer")
    stage = temp_sibling(tmp_path / "models", pid=dead)  # a staging folder of the same form
    stage.mkdir()
    (stage / "model.safetensors").write_bytes(b"x")
    atomic_write_text(target, "new")
    assert sorted(os.listdir(tmp_path)) == sorted(["trajectories.npz", other.name, stage.name])
    assert clean_stale_files(tmp_path / "models") == [stage]  # what an export of models/ calls before staging
    assert sorted(os.listdir(tmp_path)) == sorted(["trajectories.npz", other.name])


def _full_disk(monkeypatch, what="write_text"):
    import errno
    from pathlib import Path

    def no_space(self, *args, **kwargs):
        with open(self, "w") as f:
            f.write("half")  # the first bytes got out before the disk filled
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Path, what, no_space)


def test_a_full_disk_leaves_no_partial_json_and_no_new_folder(tmp_path, monkeypatch):
    from weaklfd.evaluation import write_json

    _full_disk(monkeypatch)
    with pytest.raises(OSError, match="No space left"):
        write_json(tmp_path / "new" / "deeper" / "agreement.json", {"a": 1})
    assert os.listdir(tmp_path) == []


def _evaluate_args(tmp_path, figures: bool):
    import argparse

    return argparse.Namespace(out=str(tmp_path / "eval"), json=str(tmp_path / "also.json"), figures=figures,
                              ckpt="model.ckpt", data="data")


def _fake_figures(calls):
    def model_figures(ckpt, data, out_dir, seed=0):
        out_dir.mkdir(parents=True, exist_ok=True)
        paths = [out_dir / "traversal_force.png", out_dir / "label_gaussians.png"]
        for p in paths:
            p.write_bytes(b"png")
        calls.append(out_dir)
        return paths

    return model_figures


def test_evaluate_writes_all_its_outputs_or_none(tmp_path, monkeypatch):
    import weaklfd.figures
    from weaklfd.commands.evaluate import write_outputs
    from weaklfd.errors import WeakLFDError

    calls = []
    monkeypatch.setattr(weaklfd.figures, "model_figures", _fake_figures(calls))
    written = write_outputs(_evaluate_args(tmp_path, True), {"acc": float("nan")}, seed=0)
    assert sorted(p.relative_to(tmp_path).as_posix() for p in written) == [
        "also.json", "eval/figures/label_gaussians.png", "eval/figures/traversal_force.png", "eval/metrics.json"]
    assert sorted(os.listdir(tmp_path / "eval")) == ["figures", "metrics.json"]  # the staging folder is gone
    assert (tmp_path / "eval" / "metrics.json").read_text() == '{\n  "acc": null\n}\n'
    # a full disk on a second evaluation: the first one's files stay as they were, nothing half-written appears
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    _full_disk(monkeypatch)
    with pytest.raises(WeakLFDError, match="No space left on device.*nothing was written") as err:
        write_outputs(_evaluate_args(tmp_path, True), {"acc": 0.5}, seed=0)
    assert "\n" not in str(err.value)
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before
    # and into new folders: none of them is left behind
    fresh = tmp_path / "fresh"
    with pytest.raises(WeakLFDError):
        write_outputs(_evaluate_args(fresh, True), {"acc": 0.5}, seed=0)
    assert not fresh.exists()


def test_a_kill_of_evaluate_leaves_nothing_the_next_run_keeps(tmp_path, monkeypatch):
    import weaklfd.figures
    from weaklfd.atomic import temp_sibling
    from weaklfd.commands.evaluate import write_outputs

    dead = _dead_pid()
    (tmp_path / "eval").mkdir()
    stale_stage = temp_sibling(tmp_path / "eval" / "figures", pid=dead)  # a killed evaluation's figures
    stale_stage.mkdir()
    (stale_stage / "traversal_force.png").write_bytes(b"half")
    stale_json = temp_sibling(tmp_path / "eval" / "metrics.json", pid=dead)
    stale_json.write_text("{")
    monkeypatch.setattr(weaklfd.figures, "model_figures", _fake_figures([]))
    write_outputs(_evaluate_args(tmp_path, True), {"acc": 0.5}, seed=0)
    assert sorted(os.listdir(tmp_path / "eval")) == ["figures", "metrics.json"]
