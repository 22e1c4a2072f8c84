"""Model cards: rendered from an export and a metrics.json, parsed back by huggingface_hub's ModelCard."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from exports import FIXTURES, export_once, fixture_metrics
from huggingface_hub import ModelCard

from weaklfd.cli import main

ROOT = Path(__file__).resolve().parents[2]
from weaklfd.model_card import CardError, load_metrics, write_card


@pytest.fixture(scope="module")
def export32(smoke_ckpt, dataset_dir, tmp_path_factory):
    return export_once(smoke_ckpt, dataset_dir, tmp_path_factory.mktemp("card-exports"), "float32")


def _write(tmp_path, metrics, name="metrics.json"):
    path = tmp_path / name
    path.write_text(json.dumps(metrics))
    return path


def _numbers(metrics) -> dict[str, float]:
    """Every non-null number of the fixture that belongs in the model-index, by our own walk."""
    out = {}
    for label, e in metrics["single"].items():
        if e["acc_mean"] is not None:
            out[f"accuracy: {label}"] = e["acc_mean"]
        if e["mae"] is not None:
            out[f"landmark MAE of misclassified (normalised image coordinates): {label}"] = e["mae"]
    for combo, e in metrics["composition"].items():
        if e["acc_mean"] is not None:
            out[f"composition accuracy: {combo}"] = e["acc_mean"]
    dis = metrics["disentanglement"]
    names = {"mig": "MIG", "sap": "SAP", "dci_disentanglement": "DCI disentanglement",
             "dci_completeness": "DCI completeness", "dci_informativeness": "DCI informativeness"}
    for key, name in names.items():
        if dis[key] is not None:
            out[name] = dis[key]
    for group, value in dis["axis_purity"].items():
        if value is not None:
            out[f"axis purity: {group}"] = value
    out["reconstruction MSE (normalised trajectories, test)"] = metrics["reconstruction_mse"]
    return out


def test_a_rendered_card_parses_with_its_eval_results(export32, tmp_path):
    metrics = fixture_metrics(export32)
    out = write_card(export32, _write(tmp_path, metrics), tmp_path / "model_cards" / "dabbing-vae_weak.md", load_id="models/dabbing")
    card = ModelCard.load(out)
    data = card.data
    assert data.library_name == "weaklfd" and data.license == "mit" and data.pipeline_tag == "robotics"
    assert {"robotics", "learning-from-demonstration", "simulated-data", "arxiv:2006.09107"} <= set(data.tags)
    assert data.datasets == ["weak-label-lfd"] and data.model_name == "weaklfd-dabbing-vae_weak"
    got = {r.metric_name: r.metric_value for r in data.eval_results}
    expected = _numbers(metrics)
    assert set(got) == set(expected)
    assert all(math.isclose(got[k], v, abs_tol=1e-4) for k, v in expected.items())
    assert "accuracy: fast" not in got  # null in metrics.json: left out, not 0
    first = data.eval_results[0]
    assert (first.task_type, first.dataset_config, first.dataset_split) == ("robotics", "dabbing", "test")
    text = card.text
    assert "**Trained on SIMULATED data.**" in text and "https://arxiv.org/abs/2006.09107" in text
    assert "| hard long fast | 0.300 |" in text and "| speed | fast | n/a | n/a |" in text
    assert "| c2 | force | soft, hard | effort |" in text  # which axis carries which concept
    assert "**What failed:** single labels below 0.75 accuracy: short (0.620 ± 0.200), long (0.700 ± 0.150)." in text
    assert "Not measured (null in metrics.json): fast." in text
    assert 'WeakLabelModel.from_pretrained("models/dabbing")' in text
    assert "@inproceedings{hristov2021learning" in text and "url       = {https://openreview.net/forum?id=Ldau9eHU-qO}" in text
    assert "```yaml" in text and "class_path: weaklfd.nn.GaussianKL" in text  # the resolved recipe
    assert "demonstrators' share" not in text and "Over the whole workspace" not in text  # evaluated before the reference


def _with_reference(metrics: dict) -> dict:
    """The fixture as an evaluation with the demonstrators' reference writes it: shares, ratios, the compositions of a
    spatial label and the workspace scores."""
    for part in ("single", "composition"):
        for name, entry in metrics[part].items():
            share = 0.5 if name in ("left", "hard long fast") else 0.9
            entry.update(demonstrators=share, ratio=None if entry["acc_mean"] is None else entry["acc_mean"] / share)
    metrics["composition_spatial"] = {
        "left hard long fast": {"acc_mean": 0.2, "acc_std": 0.1, "demonstrators": 0.4, "ratio": 0.5},
        "right soft short slow": {"acc_mean": 0.9, "acc_std": 0.0, "demonstrators": 0.6, "ratio": 1.5},
    }
    metrics["demonstrators"] = {"source": "a simulation of the same demonstrators, 50 per label (seed 7)", "rows": 500}
    metrics["workspace"] = {
        "scenes": 31, "num": 5, "scene_ids": list(range(900000, 900031)),
        "spatial": {"left": {"acc_mean": 0.8129, "worst_scene": 0.4, "worst_scene_id": 900014},
                    "behind": {"acc_mean": 0.7419, "worst_scene": 0.2, "worst_scene_id": 900031}},
        "slope": {"u": 0.8327, "v": None},
    }
    return metrics


def test_a_card_shows_the_demonstrators_share_the_ratio_and_the_workspace(export32, tmp_path):
    plain = fixture_metrics(export32)
    metrics = _with_reference(fixture_metrics(export32))
    card = ModelCard.load(write_card(export32, _write(tmp_path, metrics), tmp_path / "c.md"))
    text = card.text
    assert "measured on a simulation of the same demonstrators, 50 per label (seed 7), 500 demonstrations" in text
    assert "| group | label | accuracy (mean ± std over scenes) | landmark MAE of misclassified (normalised image coords) | demonstrators' share | ratio |" in text
    assert "| lateral | left | 0.940 ± 0.050 | 0.021 | 0.500 | 1.88x |" in text
    assert "| speed | fast | n/a | n/a | 0.900 | n/a |" in text  # no accuracy: no ratio
    assert "| labels | demonstrators' share | accuracy: all labels match (mean ± std over scenes) |" in text
    assert "| hard long fast | 0.500 | 0.300 (0.60x) |" in text and "| soft short slow | 0.900 | 0.550 ± 0.100 (0.61x) |" in text
    assert "The 2 compositions of a spatial label with the others: ratio to the demonstrators min 0.50x, mean 1.00x" in text
    assert "| left hard long fast | 0.200 ± 0.100 | 0.400 | 0.50x |" in text
    assert "### Over the whole workspace" in text and "on 31 held-out scenes" in text and "(5 samples per scene and label)" in text
    assert "left 0.813 (worst scene 0.40), behind 0.742 (worst scene 0.20)" in text and "u 0.83, v n/a." in text
    assert text.index("### Compositions") < text.index("### Over the whole workspace") < text.index("### Disentanglement")
    assert len(card.data.eval_results) == len(_numbers(plain))  # the model-index keeps the accuracies only
    metrics["workspace"] = None  # imported data: no workspace paragraph
    assert "Over the whole workspace" not in ModelCard.load(write_card(export32, _write(tmp_path, metrics), tmp_path / "d.md")).text


def test_a_card_shows_every_sampler_s_ratio(export32, tmp_path):
    metrics = _with_reference(fixture_metrics(export32))
    paper = {k: {"acc_mean": 0.125, "acc_std": 0.01, "demonstrators": 0.5, "ratio": 0.25} for k in metrics["composition"]}
    metrics.update(sampler="product", composition_by_sampler={"paper": paper, "product": metrics["composition"]})
    text = ModelCard.load(write_card(export32, _write(tmp_path, metrics), tmp_path / "c.md")).text
    assert "| labels | demonstrators' share | paper | product (default) |" in text
    assert "| hard long fast | 0.500 | 0.125 ± 0.010 (0.25x) | 0.300 (0.60x) |" in text
    assert "The 2 compositions of a spatial label with the others (product sampler)" in text


def test_missing_sections_render_as_not_measured(export32, tmp_path):
    out = write_card(export32, _write(tmp_path, {"task": "dabbing"}), tmp_path / "card.md")
    card = ModelCard.load(out)
    assert card.data.eval_results is None
    assert card.text.count("Not measured") >= 3 and "Reconstruction MSE" in card.text and ": n/a." in card.text


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda m: m.update(task="pouring"), "metrics.json is for pouring, the model is a dabbing model"),
        (lambda m: m["model"].update(variant="AAE-weak"), "variant AAE-weak, the model is vae_weak"),
        (lambda m: m["model"].update(checkpoint_sha256="ab" * 32), "measured on checkpoint abababababab"),
    ],
)
def test_metrics_of_another_model_are_refused(export32, tmp_path, edit, match):
    metrics = fixture_metrics(export32)
    edit(metrics)
    with pytest.raises(CardError, match=match):
        write_card(export32, _write(tmp_path, metrics), tmp_path / "card.md")
    assert not (tmp_path / "card.md").exists()


def test_a_card_names_the_sampler_of_its_compositions_and_shows_every_sampler(export32, tmp_path):
    metrics = fixture_metrics(export32)
    paper = {k: {"acc_mean": 0.125, "acc_std": 0.01} for k in metrics["composition"]}
    metrics.update(sampler="product", composition_by_sampler={"paper": paper, "product": metrics["composition"]})
    card = ModelCard.load(write_card(export32, _write(tmp_path, metrics), tmp_path / "c.md"))
    got = {r.metric_name: r.metric_value for r in card.data.eval_results}
    assert got["composition accuracy (product sampler): hard long fast"] == pytest.approx(0.3)
    assert not any(n.startswith("composition accuracy:") for n in got)
    assert "| labels | paper | product (default) |" in card.text and "| hard long fast | 0.125 ± 0.010 | 0.300" in card.text


def test_a_card_says_when_its_figures_were_not_drawn_the_paper_s_way(export32, tmp_path):
    metrics = fixture_metrics(export32)
    paper = ModelCard.load(write_card(export32, _write(tmp_path, {**metrics, "spread": 1.0, "emphasis": 1.0}), tmp_path / "p.md"))
    assert "Not the paper's sampling" not in paper.text
    other = ModelCard.load(write_card(export32, _write(tmp_path, {**metrics, "spread": 0.5, "emphasis": 1.5}), tmp_path / "o.md"))
    assert "measured with the latent draws at spread 0.5, emphasis 1.5 (1: the paper's)" in other.text


def test_a_variant_written_otherwise_is_the_same_variant(export32, tmp_path):
    metrics = fixture_metrics(export32, variant="VAE-weak")
    assert ModelCard.load(write_card(export32, _write(tmp_path, metrics), tmp_path / "c.md")).data.eval_results


def test_metrics_files_are_read_strictly(tmp_path):
    (tmp_path / "nan.json").write_text('{"task": "dabbing", "reconstruction_mse": NaN}')
    with pytest.raises(CardError, match="not strict JSON: NaN is not valid JSON"):
        load_metrics(tmp_path / "nan.json")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(CardError, match="not a weaklfd metrics.json"):
        load_metrics(tmp_path / "list.json")
    with pytest.raises(CardError, match="does not exist"):
        load_metrics(tmp_path / "none.json")
    assert load_metrics(FIXTURES / "metrics_dabbing.json")["task"] == "dabbing"
    assert load_metrics(_write(tmp_path, {"task": "pouring", "workspace": None, "composition_spatial": {}}))["workspace"] is None
    with pytest.raises(CardError, match=r"composition_spatial\['left hard long fast'\] is not an object"):
        load_metrics(_write(tmp_path, {"task": "dabbing", "composition_spatial": {"left hard long fast": 0.2}}))
    with pytest.raises(CardError, match="'workspace' is a list"):
        load_metrics(_write(tmp_path, {"task": "dabbing", "workspace": []}))


def test_cli_card(export32, tmp_path, capsys):
    metrics = _write(tmp_path, fixture_metrics(export32))
    out = tmp_path / "model_cards" / "dabbing-vae_weak.md"
    assert main(["card", "--model", str(export32), "--metrics", str(metrics), "--out", str(out)]) == 0
    assert "29 evaluation results" in " ".join(capsys.readouterr().out.split())
    assert main(["card", "--model", str(tmp_path / "nope"), "--metrics", str(metrics), "--out", str(tmp_path / "x.md")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no export folder" in err[0] and not (tmp_path / "x.md").exists()


def test_a_pouring_model_round_trips_renders_and_generates(tmp_path):
    """Pouring (three groups, two cups, no compositions measured) through save, load, card and demo,
    on an untrained model with unit label Gaussians: the plumbing, not the quality."""
    import numpy as np
    import torch

    from weaklfd.demo import DemoSession
    from weaklfd.module import WeakLabelModule
    from weaklfd.pretrained import WeakLabelModel

    torch.manual_seed(0)
    module = WeakLabelModule(task="pouring", group_sizes=[2, 2, 2], group_axes=[0, 1, 2]).net
    module.gauss_counts.fill_(20.0)
    module.gauss_means[:, 1, :3] = 1.0
    WeakLabelModel(module, {"variant": "vae_weak"}).save_pretrained(tmp_path / "pour")
    model = WeakLabelModel.from_pretrained(tmp_path / "pour")
    assert model.variant == "vae_weak" and model.info["group_axes"] == {"cup": 0, "side": 1, "amount": 2}
    metrics = {"task": "pouring", "model": {"variant": "vae_weak"},
               "single": {"red_cup": {"acc_mean": 0.8, "acc_std": 0.1, "mae": 0.05}, "blue_cup": {"acc_mean": 0.7, "acc_std": None, "mae": None}},
               "composition": {}, "disentanglement": {"axis_purity": {"cup": 0.5}}, "num": 10, "scenes": 4, "seed": 0}
    card = ModelCard.load(write_card(tmp_path / "pour", _write(tmp_path, metrics), tmp_path / "pouring-vae_weak.md"))
    assert {r.metric_name for r in card.data.eval_results} == {
        "accuracy: red_cup", "accuracy: blue_cup", "landmark MAE of misclassified (normalised image coordinates): red_cup", "axis purity: cup"}
    assert "| cup | red_cup | 0.800 ± 0.100 | 0.050 |" in card.text and "pouring has none in the paper" in card.text
    assert 'pour partially into the blue cup from behind' in card.text
    two_cups = np.full((128, 128, 3), 140, np.uint8)
    two_cups[40:50, 30:40] = (200, 30, 30)
    two_cups[60:70, 80:90] = (30, 40, 200)
    session = DemoSession(model, {"cups": two_cups}, out_dir=tmp_path / "out")
    png, rows, json_path, status = session.run("cups", None, "pour fully into the blue cup", 2, 0)
    assert png and len(rows) == 2 and all(r[1].split()[0] in ("red_cup", "blue_cup") for r in rows)
    assert status.startswith("Read as **cup = blue_cup, amount = fully**")


def test_the_card_names_every_loss_term_the_recipe_turns_on():
    import yaml

    from weaklfd.model import ModelConfig
    from weaklfd.model_card import _loss_text

    def losses(recipe):
        return yaml.safe_load((ROOT / "recipes" / recipe).read_text())["model"]["losses"]

    assert _loss_text(losses("paper/vae_weak.yaml"), ModelConfig()) == "Loss: 1.0 x MSE + 0.1 x regulariser + 10.0 x weak-label cross-entropy."
    text = _loss_text(losses("vae_weak.yaml"), ModelConfig(image_code_norm=True))
    assert "300.0 x weak-label cross-entropy + 100.0 x scene-position loss on i + 300.0 x position adversary on c + 100.0 x channel peak error" in text
    assert "1000.0 x dab transported to another scene + 300.0 x press transported to another scene" in text
    assert "standardised over the batch" in text
    assert "the recipe's" in _loss_text(None, ModelConfig())  # an export without its recipe says so


# ------------------------------------------------------------------------------ the data's effort model
def _data_copy(dataset_dir, tmp_path, spring: bool):
    """The dataset's card and robot.json (all the card reads of it), with or without the counterbalance."""
    import shutil

    out = tmp_path / ("with-spring" if spring else "without-spring")
    (out / "dabbing").mkdir(parents=True)
    shutil.copyfile(dataset_dir / "README.md", out / "README.md")  # the export records this card's sha256
    meta = json.loads((dataset_dir / "dabbing" / "robot.json").read_text())
    if not spring:
        del meta["effort_model"]["counterbalance"]
        meta["effort_model"]["recorded_effort"] = "gravity(q, payload) + J_v(q)^T F_contact + N(0, effort_std^2)"
    (out / "dabbing" / "robot.json").write_text(json.dumps(meta))
    return out


def test_the_counterbalance_sentence_comes_from_the_data(export32, dataset_dir, tmp_path):
    metrics = _write(tmp_path, fixture_metrics(export32))
    with_spring = ModelCard.load(write_card(export32, metrics, tmp_path / "a.md", data_dir=_data_copy(dataset_dir, tmp_path, True))).text
    assert "less the shoulder's counterbalance spring, which cancels 90% of the links' gravity torque on the shoulder lift and upper arm roll joints" in with_spring
    assert "models the shoulder counterbalance spring as cancelling a fixed 90%" in with_spring
    assert "no counterbalance spring" not in with_spring and "does not model the shoulder counterbalance" not in with_spring
    without = ModelCard.load(write_card(export32, metrics, tmp_path / "b.md", data_dir=_data_copy(dataset_dir, tmp_path, False))).text
    assert "with no counterbalance spring" in without and "the simulator does not model the shoulder counterbalance spring" in without
    assert "cancels" not in without
    recorded = ModelCard.load(write_card(export32, metrics, tmp_path / "c.md")).text  # the folder config.json records
    assert "cancels 90% of the links' gravity torque" in recorded


def test_data_of_another_build_is_refused_and_missing_data_is_said(export32, dataset_dir, tmp_path):
    metrics = _write(tmp_path, fixture_metrics(export32))
    other = _data_copy(dataset_dir, tmp_path, True)
    (other / "README.md").write_text("another dataset card\n")
    with pytest.raises(CardError, match="is not the data the model was trained on"):
        write_card(export32, metrics, tmp_path / "x.md", data_dir=other)
    assert not (tmp_path / "x.md").exists()
    from weaklfd.model_card import data_effort_model

    config = json.loads((export32 / "config.json").read_text())  # export's --data (its scenes) is passed over instead
    assert data_effort_model(config, other, strict=False)["counterbalance"]["cancelled_fraction_of_link_gravity"] == 0.9
    moved = tmp_path / "moved"
    import shutil

    shutil.copytree(export32, moved)
    config = json.loads((moved / "config.json").read_text())
    config["data"]["dataset"] = str(tmp_path / "gone")
    (moved / "config.json").write_text(json.dumps(config))
    text = ModelCard.load(write_card(moved, metrics, tmp_path / "y.md")).text
    assert "was not at hand when this card was rendered" in text and "counterbalance" not in text


# ------------------------------------------------------------------------------ --load-id
@pytest.mark.parametrize("load_id", ['x"); import os; os.system("id"); ("', "a b", "me/x\nimport os", "../../etc", "me/x`id`", "c:\\models"])
def test_a_load_id_that_is_not_a_repo_id_or_plain_path_is_refused(export32, tmp_path, capsys, load_id):
    metrics = _write(tmp_path, fixture_metrics(export32))
    out = tmp_path / "card.md"
    assert main(["card", "--model", str(export32), "--metrics", str(metrics), "--out", str(out), "--load-id", load_id]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("weaklfd: error: --load-id ") and "neither a Hub repo id" in err[0]
    assert not out.exists()


@pytest.mark.parametrize("load_id", ["me/weaklfd-dabbing", "models/dabbing", "/abs/exports/pouring-vae_weak", "exports/v1.2_x"])
def test_a_load_id_lands_in_the_example_as_a_python_string(export32, tmp_path, load_id):
    import ast

    card = ModelCard.load(write_card(export32, _write(tmp_path, fixture_metrics(export32)), tmp_path / "c.md", load_id=load_id))
    line = next(l for l in card.text.splitlines() if "from_pretrained(" in l)
    call = ast.parse(line.strip()).body[0].value  # m = WeakLabelModel.from_pretrained(...)
    assert [ast.literal_eval(a) for a in call.args] == [load_id]
    assert f"weaklfd demo --model {load_id}`" in card.text


def test_a_folder_that_is_no_plain_path_needs_a_load_id(export32, tmp_path):
    import shutil

    from weaklfd.model_card import default_load_id

    spaced = tmp_path / "my exports" / "dabbing"
    shutil.copytree(export32, spaced)
    with pytest.raises(CardError, match="is not a plain path to paste into the card's example: give --load-id"):
        write_card(spaced, None, tmp_path / "c.md")
    assert 'from_pretrained("me/x")' in ModelCard.load(write_card(spaced, None, tmp_path / "c.md", load_id="me/x")).text
    assert default_load_id("models/dabbing") == "models/dabbing"


# ------------------------------------------------------------------------------ export writes the card
def test_export_writes_the_card_of_the_model_it_exports(smoke_ckpt, dataset_dir, tmp_path, capsys):
    from weaklfd.model_card import card_identity

    first = tmp_path / "first"
    assert main(["export", "--ckpt", str(smoke_ckpt), "--out", str(first), "--check-num", "1"]) == 0
    card = ModelCard.load(first / "README.md")
    assert card.data.to_dict()["weaklfd"] == card_identity(first) and card.data.eval_results is None
    assert "Not measured" in card.text and "nothing measured" in capsys.readouterr().out
    metrics = json.loads((FIXTURES / "metrics_dabbing.json").read_text())
    metrics["model"]["checkpoint_sha256"] = json.loads((first / "config.json").read_text())["source"]["checkpoint_sha256"]
    out = tmp_path / "measured"
    assert main(["export", "--ckpt", str(smoke_ckpt), "--out", str(out), "--data", str(dataset_dir), "--check-num", "1",
                 "--metrics", str(_write(tmp_path, metrics)), "--load-id", "me/weaklfd-dabbing"]) == 0
    card = ModelCard.load(out / "README.md")
    assert len(card.data.eval_results) == 29 and 'from_pretrained("me/weaklfd-dabbing")' in card.text
    assert "cancels 90% of the links' gravity torque" in card.text
    assert card.data.to_dict()["weaklfd"]["weights_sha256"] == card_identity(out)["weights_sha256"]
    capsys.readouterr()
    metrics["task"] = "pouring"  # metrics of another model: refused, and nothing is left exported
    gone = tmp_path / "refused"
    assert main(["export", "--ckpt", str(smoke_ckpt), "--out", str(gone), "--check-num", "1", "--metrics", str(_write(tmp_path, metrics, "p.json"))]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "metrics.json is for pouring" in err[0] and not gone.exists()
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}  # a refused card keeps an existing export
    assert main(["export", "--ckpt", str(smoke_ckpt), "--out", str(out), "--check-num", "1", "--overwrite",
                 "--metrics", str(tmp_path / "p.json")]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name or ".old-" in p.name]
