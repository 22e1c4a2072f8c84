"""`weaklfd reproduce`: trains recipes with overrides, reuses finished runs, resumes, summarises.

Uses the smoke recipe (4 batches an epoch) under the variant names, so a study takes seconds.
"""

from __future__ import annotations

import json
import re
import shutil

import pytest

from conftest import RECIPES
from weaklfd.cli import main

VARIANTS = ["vae_weak", "vae"]


@pytest.fixture(scope="module")
def recipes(tmp_path_factory):
    """The smoke recipe as vae_weak.yaml, and without its WeakLabels term as vae.yaml."""
    folder = tmp_path_factory.mktemp("recipes")
    text = (RECIPES / "smoke.yaml").read_text()
    weak = "    - class_path: weaklfd.losses.WeakLabels  # gamma\n      init_args: {weight: 10.0}\n"
    assert weak in text
    (folder / "vae_weak.yaml").write_text(text)
    (folder / "vae.yaml").write_text(text.replace(weak, ""))
    return folder


def _reproduce(out, data, recipes, capsys, *extra, epochs=1):
    args = ["reproduce", "--task", "dabbing", "--out", str(out), "--epochs", str(epochs), "--seeds", "0",
            "--variants", *VARIANTS, "--data", str(data), "--num", "2", "--recipes", str(recipes), *extra]
    code = main(args)
    return code, capsys.readouterr()


@pytest.fixture(scope="module")
def study(tmp_path_factory, dataset_dir, recipes):
    out = tmp_path_factory.mktemp("study") / "dabbing"
    from weaklfd.reproduce import reproduce

    lines = []
    reproduce("dabbing", out, epochs=1, seeds=[0], variants=VARIANTS, data=dataset_dir, num=2,
              recipes_dir=recipes, figures=True, report=lines.append)
    return out, lines


def test_study_writes_tables_metrics_and_figures(study, recipes):
    out, lines = study
    assert any("vae_weak/seed_0" in ln and "train" in ln for ln in lines)
    summary = json.loads((out / "metrics.json").read_text(), parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    assert set(summary["variants"]) == set(VARIANTS)
    assert summary["epochs"] == 1 and summary["seeds"] == [0]
    assert set(summary["variants"]["vae"]["single"]) >= {"left", "soft", "fast"}
    assert "paper" in summary and summary["paper"]["single"]["vae_weak"]["soft"]["acc_mean"] == 0.92
    tables = (out / "tables.md").read_text()
    assert "SIMULATED" in tables and "| VAE-weak |" in tables and "| VAE |" in tables
    assert "## Findings" in tables and "VAE-weak vs VAE" in tables
    assert "### Compositions by sampler" in tables and "| Model | paper | conditional | product |" in tables
    assert "## Scene following" in tables and f"--recipes {recipes}" in tables  # the regenerate line names them
    assert summary["recipes"] == str(recipes)
    pooled = summary["variants"]["vae_weak"]
    assert set(pooled["composition_by_sampler"]) == {"paper", "conditional", "product", "marginal", "mixture"}
    assert set(pooled["single_by_sampler"]["mixture"]) == set(pooled["single"])  # the mixture draws single labels too
    assert "| Model | paper | conditional | product | marginal | mixture |" in tables and "### Single labels by sampler" in tables
    assert {"corr", "offset_error", "image_code_std"} <= set(pooled["scene_following"])
    shares = summary["demonstrators"]["labels"]  # the build's reference, recorded once
    assert pooled["single"]["soft"]["demonstrators"] == shares["soft"]["share"]
    assert pooled["single"]["soft"]["ratio"] == pytest.approx(pooled["single"]["soft"]["acc_mean"] / shares["soft"]["share"])
    assert len(pooled["composition_spatial"]) == 32 and pooled["workspace"]["scenes"] > 0
    assert "## Single labels and compositions against the demonstrators" in tables and "| demonstrators |" in tables
    assert "### The 32 compositions of a spatial label with force x duration x speed" in tables
    assert "| left hard long fast |" in tables and "## Workspace" in tables and "slope u" in tables
    from PIL import Image

    for name in ("composition.png", "single_labels.png", "vae_weak_traversal_force.png", "vae_label_gaussians.png"):
        with Image.open(out / "figures" / name) as image:  # a palette PNG: judged by its pixels, not its bytes
            assert image.format == "PNG" and image.width >= 700 and image.height >= 250
            assert len(image.getcolors(maxcolors=256) or range(257)) >= 16  # drawn, not blank
    for v in VARIANTS:
        run = json.loads((out / "eval" / v / "seed_0" / "metrics.json").read_text())
        assert run["model"]["variant"] == v and run["model"]["epoch"] == 1
        assert (out / "runs" / v / "seed_0" / "checkpoints" / "last.ckpt").is_file()


def test_rerun_reuses_everything(study, dataset_dir, recipes, capsys):
    out, _ = study
    code, cap = _reproduce(out, dataset_dir, recipes, capsys, "--no-figures")
    assert code == 0
    assert re.search(r"vae_weak/seed_0\s+current", cap.out) and re.search(r"vae/seed_0\s+current", cap.out)
    assert "start" not in cap.out


@pytest.mark.slow  # 30-80 s each at one thread, like the fresh clone and other-draws cases: `python -m pytest -m slow`
def test_more_epochs_resume_the_run(study, dataset_dir, recipes, capsys, tmp_path):
    out, _ = study
    copy = tmp_path / "dabbing"
    shutil.copytree(out, copy)
    args = ["reproduce", "--out", str(copy), "--epochs", "2", "--seeds", "0", "--variants", "vae", "--data", str(dataset_dir),
            "--num", "2", "--recipes", str(recipes), "--no-figures"]
    code = main(args)
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert re.search(r"vae/seed_0\s+resume", cap.out)
    from weaklfd.checkpoint import read_checkpoint

    assert read_checkpoint(copy / "runs" / "vae" / "seed_0" / "checkpoints" / "last.ckpt")["epoch"] == 1  # 0-based: 2 epochs
    assert json.loads((copy / "metrics.json").read_text())["epochs"] == 2


@pytest.mark.slow  # a second evaluation of the study: ~30 s at one thread
@pytest.mark.parametrize("name, value", [("spread", 0.5), ("emphasis", 1.5), ("emphasis", 1.0)])  # 1: the paper's, not the default
def test_other_draws_evaluate_again_and_are_recorded(name, value, study, dataset_dir, recipes, capsys, tmp_path):
    out, _ = study
    copy = tmp_path / "s"
    shutil.copytree(out, copy)
    code, cap = _reproduce(copy, dataset_dir, recipes, capsys, "--no-train", "--no-figures", f"--{name}", str(value))
    assert code == 0, cap.err
    assert re.search(r"vae_weak/seed_0\s+evaluate", cap.out) and "start fit" not in cap.out  # the draws are part of "current"
    assert json.loads((copy / "eval" / "vae" / "seed_0" / "metrics.json").read_text())[name] == value
    summary = json.loads((copy / "metrics.json").read_text())
    assert summary[name] == value and summary["sampler"] == "marginal"  # both go into the charts' titles
    assert f"{name} {value:g}" in (copy / "tables.md").read_text() and f"--{name} {value:g}" in (copy / "tables.md").read_text()
    code, cap = _reproduce(copy, dataset_dir, recipes, capsys, "--no-train", "--no-figures", f"--{name}", str(value))
    assert code == 0 and "start" not in cap.out


@pytest.mark.slow
def test_a_fresh_clone_keeps_recorded_runs_and_adds_seeds(study, dataset_dir, recipes, capsys, tmp_path):
    out, _ = study
    copy = tmp_path / "clone"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("checkpoints"))  # checkpoints are not committed
    recorded = (copy / "eval" / "vae_weak" / "seed_0" / "metrics.json").read_text()
    code, cap = _reproduce(copy, dataset_dir, recipes, capsys)  # training allowed, figures on
    assert code == 0, cap.err
    assert re.search(r"vae_weak/seed_0\s+recorded", cap.out) and "start" not in cap.out  # nothing retrained
    assert (copy / "eval" / "vae_weak" / "seed_0" / "metrics.json").read_text() == recorded
    assert (copy / "runs" / "vae_weak" / "seed_0" / "metrics.csv").is_file()  # the run's record is not deleted
    assert json.loads((copy / "metrics.json").read_text())["variants"]["vae_weak"]["runs"] == 1
    args = ["reproduce", "--out", str(copy), "--epochs", "1", "--seeds", "0", "1", "--variants", "vae_weak", "--data", str(dataset_dir),
            "--num", "2", "--recipes", str(recipes), "--no-figures"]
    code = main(args)
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert re.search(r"vae_weak/seed_0\s+recorded", cap.out) and re.search(r"vae_weak/seed_1\s+train", cap.out)
    summary = json.loads((copy / "metrics.json").read_text())
    assert summary["seeds"] == [0, 1] and summary["variants"]["vae_weak"]["runs"] == 2  # the new seed pooled with the recorded one
    code, cap = _reproduce(copy, dataset_dir, recipes, capsys, "--no-figures", "--reevaluate")
    assert code == 0 and re.search(r"vae_weak/seed_0\s+train", cap.out)  # --reevaluate trains a recorded run again
    assert (copy / "runs" / "vae_weak" / "seed_0" / "checkpoints" / "last.ckpt").is_file()


def test_fewer_epochs_than_trained_is_one_line(study, dataset_dir, recipes, capsys, tmp_path):
    out, _ = study
    copy = tmp_path / "d"
    shutil.copytree(out, copy)
    code, cap = _reproduce(copy, dataset_dir, recipes, capsys, "--no-train", "--no-figures", epochs=1)
    assert code == 0 and "start" not in cap.out  # 1 epoch trained, 1 asked, evaluations current
    code, cap = _reproduce(copy, dataset_dir, recipes, capsys, "--no-train", epochs=2)
    assert code == 2 and cap.err.count("\n") == 1 and "not finished" in cap.err


@pytest.mark.parametrize("bad", [["--epochs", "0"], ["--seeds", "-1"], ["--num", "x"], ["--variants", "nope"], ["--jobs", "0"], ["--spread", "-1"], ["--emphasis", "x"]])
def test_bad_arguments_are_one_line(bad, tmp_path, dataset_dir, capsys):
    code = main(["reproduce", "--out", str(tmp_path / "o"), "--data", str(dataset_dir), *bad])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_missing_data_folder_is_one_line(tmp_path, capsys):
    code = main(["reproduce", "--out", str(tmp_path / "o"), "--data", str(tmp_path / "none")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "does not exist" in err[0]


def _gone(pid: int, within: float) -> bool:
    import os
    import time

    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


STUDY = """
import sys
from pathlib import Path
from weaklfd.reproduce import Job, Run, run_jobs
out = Path(sys.argv[1])
run = Run("dabbing", "vae", 0, out / "vae.yaml", out)
child = [sys.executable, "-c", "import os, time; open(%r, 'w').write(str(os.getpid())); time.sleep(120)" % str(out / "child.pid")]
run_jobs([Job(run, "fit", child)], parallel=1, threads=1, report=lambda line: None)
"""


def test_a_killed_study_takes_its_trainings_with_it(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    study = subprocess.Popen([sys.executable, "-c", STUDY, str(tmp_path)])
    pid_file = tmp_path / "child.pid"
    deadline = time.monotonic() + 60
    while not (pid_file.is_file() and pid_file.read_text()) and time.monotonic() < deadline:
        time.sleep(0.1)
    child = int(pid_file.read_text())
    assert not _gone(child, 0.2)  # the training is running
    os.kill(study.pid, signal.SIGKILL)  # kill -9: the study runs no cleanup of its own
    study.wait()
    assert _gone(child, 5.0), "the training outlived the killed study"


def test_a_run_folder_held_by_a_dead_runs_leftover_is_taken_over(tmp_path):
    import os
    import subprocess
    import sys
    import time

    from weaklfd.run_folder import LOCK_FILE, RunFolderError, run_folder_lock

    folder = tmp_path / "runs" / "vae" / "seed_0"
    folder.mkdir(parents=True)
    (folder / "metrics.csv").write_text("epoch,step\n")
    # the holder forks a worker (as a data loader does) and dies: the worker keeps the lock's file open
    holder = f"""
import os, sys, time
from weaklfd.run_folder import run_folder_lock
with run_folder_lock({str(folder)!r}):
    if os.fork() == 0:
        open({str(tmp_path / 'worker.pid')!r}, 'w').write(str(os.getpid()))
        time.sleep(60)
        os._exit(0)
    while not os.path.exists({str(tmp_path / 'worker.pid')!r}):
        time.sleep(0.05)
    os._exit(0)
"""
    subprocess.run([sys.executable, "-c", holder], check=True, timeout=60)
    worker = int((tmp_path / "worker.pid").read_text())
    try:
        assert (folder / LOCK_FILE).is_file() and not _gone(worker, 0.2)
        with run_folder_lock(folder):  # the pid in the lock is dead: taken over, not "in use"
            assert (folder / LOCK_FILE).read_text() == str(os.getpid())
            with pytest.raises(RunFolderError, match="in use by another process"):  # while held by a live one: refused
                with run_folder_lock(folder):
                    pass
    finally:
        os.kill(worker, 9)
    time.sleep(0)
