"""``weaklfd validate | test | predict`` on every committed recipe, and predict's ``predictions.pt``.

Each recipe runs the three verbs on two batches of one sample without a checkpoint (the recipe's model as
built); the smoke model's checkpoint is predicted in full.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from conftest import RECIPES
from weaklfd.cli import main

ALL = sorted(p for p in RECIPES.rglob("*.yaml") if p.parent.name != "shared")
VERBS = ("validate", "test", "predict")


def _verb(verb: str, recipe: Path, data: Path, out: Path, *extra: str) -> int:
    return main([verb, "--config", str(recipe), "--data.path", str(data), "--trainer.default_root_dir", str(out),
                 "--trainer.logger.init_args.save_dir", str(out), "--trainer.enable_progress_bar", "false", *extra])


# one recipe per task in the default run (about 10 s each at one thread); every other recipe with -m slow
QUICK = {RECIPES / "smoke.yaml", RECIPES / "pouring" / "vae_weak.yaml"}
CASES = [pytest.param(p, id=str(p.relative_to(RECIPES)), marks=() if p in QUICK else pytest.mark.slow) for p in ALL]


@pytest.mark.parametrize("recipe", CASES)
def test_every_recipe_validates_tests_and_predicts(recipe: Path, dataset_dir, tmp_path, capsys):
    # two batches of one: a limit of "1" can reach the Trainer as 1.0 (all batches) when jsonargparse has met 1.0 before
    two = ["--data.batch_size", "1", "--trainer.accelerator", "cpu",
           *(arg for stage in ("val", "test", "predict") for arg in (f"--trainer.limit_{stage}_batches", "2"))]
    for verb in VERBS:
        assert _verb(verb, recipe, dataset_dir, tmp_path, *two) == 0, verb
    (predictions,) = tmp_path.rglob("predictions.pt")
    values = torch.load(predictions, weights_only=True)
    assert values["reconstruction"].shape == (2, 240, 14) and values["c"].shape[0] == 2
    assert f"predictions: {predictions} (2 samples;" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == [recipe.stem if recipe.name == "smoke.yaml" else
                                                          "-".join([*recipe.relative_to(RECIPES).parent.parts, recipe.stem])]


def test_predict_writes_the_test_splits_reconstructions_and_codes(smoke_ckpt, dataset_dir, tmp_path, capsys):
    from weaklfd.pretrained import load_model

    assert _verb("predict", RECIPES / "smoke.yaml", dataset_dir, tmp_path, "--ckpt_path", str(smoke_ckpt)) == 0
    path = tmp_path / "smoke" / "version_0" / "predictions.pt"
    assert f"predictions: {path} (50 samples;" in capsys.readouterr().out  # the dabbing test split: 50 demonstrations
    values = torch.load(path, weights_only=True)
    assert set(values) == {"reconstruction", "positions", "efforts", "i", "mean", "logvar", "c", "labels", "demo_id"}
    assert values["positions"].shape == values["efforts"].shape == (50, 240, 7) and values["labels"].shape == (50, 5)
    net = load_model(smoke_ckpt).net
    # the reconstruction is the decoding of the written code, by the checkpoint's weights
    with torch.no_grad():
        assert torch.allclose(net.decode(values["c"][:4], values["i"][:4]), values["reconstruction"][:4], atol=1e-5)


def test_ckpt_path_last_tests_the_newest_run(smoke_ckpt, dataset_dir, tmp_path, capsys):
    for version in ("version_0", "version_3"):
        folder = tmp_path / "smoke" / version / "checkpoints"
        folder.mkdir(parents=True)
        (folder / "last.ckpt").write_bytes(smoke_ckpt.read_bytes())
    (tmp_path / "smoke" / "version_7").mkdir()  # no checkpoint: not a run to take
    limit = ["--trainer.limit_test_batches", "2", "--ckpt_path", "last"]
    assert _verb("test", RECIPES / "smoke.yaml", dataset_dir, tmp_path, *limit) == 0
    out = capsys.readouterr().out
    assert f"test: {tmp_path / 'smoke/version_3/checkpoints/last.ckpt'} (the newest run's last checkpoint)" in out
    assert (tmp_path / "smoke" / "version_8").is_dir()  # its logs in a folder of their own, as for any checkpoint
