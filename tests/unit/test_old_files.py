"""Checkpoints written before the network and its loss terms were split still load, or are refused in one line.

tests/fixtures/old_checkpoints.json holds, from real checkpoints of that code (the smoke recipe as VAE-, AAE- and
GS-weak, and one epoch of the default VAE-weak recipe), their hyper-parameters and their state's names, shapes and
dtypes; the tests rebuild such a file with weights filled by name.
"""

from __future__ import annotations

import json
import zlib
from pathlib import Path

import pytest
import torch

from conftest import RECIPES
from weaklfd.cli import main
from weaklfd.errors import WeakLFDError
from weaklfd.pretrained import load_model

OLD = json.loads((Path(__file__).resolve().parents[1] / "fixtures" / "old_checkpoints.json").read_text())
VARIANTS = {"vae_weak_smoke": "vae_weak", "aae_weak_smoke": "aae_weak", "gs_weak_smoke": "gs_weak", "vae_weak_default": "vae_weak"}


def old_checkpoint(name: str, path: Path, **changed) -> Path:
    """A checkpoint as that code wrote it: its hyper-parameters, its state's names and shapes (weights by name;
    label Gaussians at the prior, the data's ranges as the default build's)."""
    record = OLD[name]
    state = {}
    for key, (shape, dtype) in record["state_dict"].items():
        if key in ("gauss_covariances",):
            value = torch.eye(shape[-1]).expand(*shape).clone()
        elif key == "gauss_counts":
            value = torch.ones(shape)
        elif key in ("channel_min", "channel_max"):
            value = torch.full(shape, -3.0 if key == "channel_min" else 3.0)
        elif key.startswith(("gauss_", "demo_")) or dtype != "float32" or "running" in key:
            value = torch.zeros(shape, dtype=getattr(torch, dtype)) + (1 if "running_var" in key else 0)
        else:
            g = torch.Generator().manual_seed(zlib.crc32(key.encode()))
            value = (torch.rand(shape, generator=g) * 2 - 1) * 0.1
        state[key] = value
    ckpt = {"hyper_parameters": {**record["hyper_parameters"], **changed}, "state_dict": state, "epoch": 1, "global_step": 8,
            "pytorch-lightning_version": "2.6.6"}
    torch.save(ckpt, path)
    return path


@pytest.mark.parametrize("name", sorted(OLD))
def test_an_old_checkpoint_loads_without_its_training_heads_and_generates(name, tmp_path):
    model = load_model(old_checkpoint(name, tmp_path / "old.ckpt"))
    assert model.variant == VARIANTS[name]
    assert not any(k.startswith(("heads.", "scene_head.", "adversary.")) or "discriminator" in k for k in model.net.state_dict())
    out = model.net.generate(torch.rand(3, 128, 128), {2: 1, 3: 1}, n=2, seed=0)
    assert torch.isfinite(out["positions"]).all() and out["efforts"].shape == (2, 240, 7)


def test_an_old_checkpoint_is_tested_exported_and_refused_for_resuming(tmp_path, dataset_dir, capsys):
    ckpt = old_checkpoint("vae_weak_smoke", tmp_path / "old.ckpt")
    args = ["--config", str(RECIPES / "smoke.yaml"), "--data.path", str(dataset_dir), "--trainer.logger.init_args.save_dir", str(tmp_path)]
    assert main(["test", *args, "--ckpt_path", str(ckpt)]) == 0  # its state mapped onto the module's terms
    assert main(["export", "--ckpt", str(ckpt), "--out", str(tmp_path / "export")]) == 0
    config = json.loads((tmp_path / "export" / "config.json").read_text())
    assert config["format_version"] == 2 and config["model"]["latent_dim"] == 8 and "hyper_parameters" not in config
    capsys.readouterr()
    assert main(["fit", *args, "--ckpt_path", str(ckpt)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "a fit cannot resume from it" in err


@pytest.mark.parametrize("setting, value", [("swap_weight", 1.0), ("scene_to_efforts", "physics"), ("label_entropy_weight", 10.0)])
def test_an_old_checkpoint_that_used_a_removed_term_is_refused_in_one_line(setting, value, tmp_path):
    ckpt = old_checkpoint("vae_weak_smoke", tmp_path / "old.ckpt", **{setting: value})
    with pytest.raises(WeakLFDError, match=f"trained with {setting}={value!r}, a setting weaklfd no longer has") as info:
        load_model(ckpt)
    assert "\n" not in str(info.value) and str(info.value).count(str(ckpt)) == 1
    unused = old_checkpoint("vae_weak_smoke", tmp_path / "unused.ckpt", **{setting: {"swap_weight": 0.0, "scene_to_efforts": "decoder",
                                                                                       "label_entropy_weight": 0.0}[setting]})
    assert load_model(unused).variant == "vae_weak"  # at its off value the setting is only a name
