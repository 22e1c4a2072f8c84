"""Shared fixtures: the real simulated dataset (built once per session) and a smoke-trained model."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parents[1]
RECIPES = ROOT / "recipes"

# the default run has one pytest-xdist worker per core (pyproject.toml): one torch thread each, so two workers
# share two cores instead of spinning against each other, and what a test starts inherits it
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ["OMP_NUM_THREADS"] = "1"
    torch.set_num_threads(1)

# nothing in the test run may reach a hub
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("HF_DATASETS_OFFLINE", "1")


def _shared(tmp_path_factory, name: str, make) -> Path:
    """``make(folder)`` once for the whole run: the xdist workers share the result through a lock in their
    common temporary folder (each worker building its own costs ~20 s at one thread). Tests only read it."""
    import filelock

    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent
    folder, done = root / name, root / f"{name}.done"
    with filelock.FileLock(str(root / f"{name}.lock")):
        if not done.exists():
            make(folder)
            done.write_text("ok")
    return folder


@pytest.fixture(scope="session")
def dataset_dir(tmp_path_factory) -> Path:
    """Both tasks, simulated with seed 0, as `weaklfd data build` writes them, with a smaller demonstrators'
    reference (10 per label, not 50; about 100 in the test scenes, not 1,000: the file and its use are what the
    tests read, not its precision)."""
    from datamodules.build import build_dataset

    return _shared(tmp_path_factory, "weak-label-lfd",
                   lambda folder: build_dataset(folder, seed=0, progress=False, reference_per_label=10,
                                                reference_scene_demos=100))


def fit(recipe: Path | str, data: Path, out: Path, *extra: str) -> int:
    """`weaklfd fit --config recipe` in-process on the fixture data, logging under ``out``."""
    from weaklfd.cli import main

    args = ["fit", "--config", str(recipe), "--data.path", str(data), "--trainer.default_root_dir", str(out),
            "--trainer.logger.init_args.save_dir", str(out)]  # nothing written into the checkout
    return main(args + list(extra))


@pytest.fixture(scope="session")
def smoke_ckpt(dataset_dir, tmp_path_factory) -> Path:
    """last.ckpt of the smoke recipe (VAE-weak, 2 short epochs) trained through the CLI."""

    def train(folder: Path) -> None:
        assert fit(RECIPES / "smoke.yaml", dataset_dir, folder) == 0

    out = _shared(tmp_path_factory, "smoke", train)
    (ckpt,) = out.glob("smoke/version_0/checkpoints/last.ckpt")
    return ckpt


@pytest.fixture
def one_torch_thread():
    """One torch thread for the test (frozen outputs were computed so: more threads split a convolution's sums
    differently), the count restored after."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
