"""Every recipe runs: one fast_dev_run batch of fit through the CLI, on the simulated data."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from conftest import RECIPES, fit

SHARED = RECIPES / "shared" / "trainer.yaml"
ALL = sorted(p for p in RECIPES.rglob("*.yaml") if p.parent.name != "shared")


def _trainer(recipe: Path, cfg: dict) -> dict:
    """The recipe's trainer block, read through a shared trainer file when it names one."""
    trainer = cfg["trainer"]
    return yaml.safe_load((recipe.parent / trainer).read_text()) if isinstance(trainer, str) else trainer


def test_variants_share_one_trainer_file_and_name_their_runs():
    # one place for the Trainer and callbacks: every variant names the shared file, none repeats it
    for recipe in ALL:
        if recipe.name == "smoke.yaml":
            continue
        cfg = yaml.safe_load(recipe.read_text())
        assert (recipe.parent / cfg["trainer"]).resolve() == SHARED.resolve(), recipe
        expected = "-".join([*recipe.relative_to(RECIPES).parent.parts, recipe.stem])  # paper/pouring/gs -> paper-pouring-gs
        assert cfg["run_name"] == expected
    shared = yaml.safe_load(SHARED.read_text())
    assert shared["accelerator"] == "auto"
    assert "name" not in shared["logger"]["init_args"]  # each recipe's run_name names the folder
    assert not any("ProgressBar" in cb["class_path"] for cb in shared["callbacks"])  # the CLI adds it


def test_run_name_names_the_run_folder_and_an_explicit_logger_name_wins(dataset_dir, tmp_path):
    recipe = RECIPES / "pouring" / "gs.yaml"
    short = ["--trainer.max_epochs", "1", "--trainer.limit_train_batches", "1", "--trainer.limit_val_batches", "1",
             "--trainer.enable_progress_bar", "false"]
    assert fit(recipe, dataset_dir, tmp_path, *short) == 0
    assert (tmp_path / "pouring-gs" / "version_0" / "checkpoints" / "last.ckpt").is_file()
    assert fit(recipe, dataset_dir, tmp_path, *short, "--trainer.logger.init_args.name", "mine") == 0
    assert (tmp_path / "mine" / "version_0" / "config.yaml").is_file()


def test_there_are_six_variants_per_task_and_a_smoke_recipe():
    names = {str(p.relative_to(RECIPES)) for p in ALL}
    variants = {f"{m}{w}.yaml" for m in ("vae", "aae", "gs") for w in ("", "_weak")}
    assert variants <= names and {f"pouring/{v}" for v in variants} <= names and "smoke.yaml" in names
    assert {f"paper/{v}" for v in variants} <= names and {f"paper/pouring/{v}" for v in variants} <= names


@pytest.mark.parametrize("recipe", ALL, ids=[str(p.relative_to(RECIPES)) for p in ALL])
def test_recipe_fast_dev_run(recipe: Path, dataset_dir, tmp_path):
    assert fit(recipe, dataset_dir, tmp_path, "--trainer.fast_dev_run", "true") == 0


PAPER = [p for p in ALL if p.relative_to(RECIPES).parts[0] == "paper"]
DEFAULTS = [p for p in ALL if p.name != "smoke.yaml" and p not in PAPER]
# what the project's default recipes change from the paper's (docs/decisions.md): the architecture's settings,
# the paper's loss weights, and the terms they add
NETWORK_DEVIATIONS = {"image_code_dim", "image_encoder", "decoder_width", "time_features", "image_code_norm", "image_code_detached",
                      "keypoint_norm", "keypoint_pool"}
ADDED_TERMS = {"SceneLandmarks", "PositionAdversary", "Extremes", "Timing", "Independence", "Transport", "PressTransport", "PourTransport"}
DATA_DEVIATIONS = {"dabbing": {"pan_rotation"}, "pouring": {"pan_rotation"}}  # the scene augmentation


def _terms(cfg: dict) -> dict[str, dict]:
    return {t["class_path"].rpartition(".")[2]: t.get("init_args") or {} for t in cfg["model"]["losses"]}


@pytest.mark.parametrize("recipe", DEFAULTS, ids=lambda p: str(p.relative_to(RECIPES)))
def test_default_recipes_differ_from_the_paper_only_where_they_say_why(recipe: Path):
    paper = RECIPES / "paper" / recipe.relative_to(RECIPES)
    cfg, ref = yaml.safe_load(recipe.read_text()), yaml.safe_load(paper.read_text())
    data_changed = {k for k in set(cfg["data"]) | set(ref["data"]) if cfg["data"].get(k) != ref["data"].get(k)}
    assert data_changed <= DATA_DEVIATIONS[cfg["data"]["task"]], data_changed
    assert cfg["seed_everything"] == ref["seed_everything"]
    net, ref_net = cfg["model"]["network"], ref["model"]["network"]
    changed = {k for k in set(net) | set(ref_net) if net.get(k) != ref_net.get(k) and k != "regularizer"}
    assert changed <= NETWORK_DEVIATIONS, changed
    assert net["regularizer"]["class_path"] == ref_net["regularizer"]["class_path"]
    terms, ref_terms = _terms(cfg), _terms(ref)
    assert ("WeakLabels" in terms) == ("WeakLabels" in ref_terms) == recipe.stem.endswith("_weak")
    assert set(terms) - set(ref_terms) <= ADDED_TERMS and set(ref_terms) <= set(terms)
    lines = {ln.split(":")[0].strip(): ln for ln in recipe.read_text().splitlines() if ln.startswith("    ") and ":" in ln}
    assert all("#" in lines[k] for k in changed), "each deviation says why"
    text = recipe.read_text()
    assert all(f"weaklfd.losses.{t}  #" in text for t in terms), "each term says what it is"
    assert all("#" in ln for ln in text.splitlines() if ln.strip().startswith(tuple(data_changed)))


@pytest.mark.parametrize("recipe", PAPER, ids=lambda p: str(p.relative_to(RECIPES)))
def test_recipes_keep_the_paper_settings(recipe: Path):
    cfg = yaml.safe_load(recipe.read_text())
    weak = recipe.stem.endswith("_weak")
    assert _trainer(recipe, cfg)["max_epochs"] == 100 and cfg["data"]["batch_size"] == 8
    model = cfg["model"]
    assert model["lr"] == 0.001 and set(model["network"]) == {"latent_dim", "regularizer"} and model["network"]["latent_dim"] == 8
    expected = {"Reconstruction": {"weight": 1.0}, "LatentRegularization": {"weight": 0.1}, **({"WeakLabels": {"weight": 10.0}} if weak else {})}
    assert _terms(cfg) == expected  # the paper's loss (eq. 5) and nothing else
    family = {"vae": "GaussianKL", "aae": "AdversarialUniform", "gs": "GumbelSoftmaxGroups"}[recipe.stem.split("_")[0]]
    assert model["network"]["regularizer"]["class_path"] == f"weaklfd.nn.{family}"
    assert cfg["data"]["task"] == ("pouring" if recipe.parent.name == "pouring" else "dabbing")
    assert not set().union(*DATA_DEVIATIONS.values()) & set(cfg["data"])  # nor our augmentation
    # sizes that come from the data are linked, never written in a recipe
    assert not {"group_sizes", "group_axes", "trajectory_shape", "task"} & set(model)
