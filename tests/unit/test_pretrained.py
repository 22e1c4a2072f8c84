"""Exports: safetensors + config.json, no optimiser state, loaded without unpickling, from a folder or a repo id."""

from __future__ import annotations

import json
import os
import pickle
import shutil
import stat

import huggingface_hub
import numpy as np
import pytest
import torch
from exports import export_once
from safetensors.torch import load_file, save_file

import weaklfd.pretrained as pretrained
from weaklfd.cli import main
from weaklfd.errors import WeakLFDError
from weaklfd.pretrained import PretrainedError, WeakLabelModel, export_checkpoint, load_model, scene_images


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return tmp_path_factory.mktemp("exports")


@pytest.fixture(scope="module")
def export32(smoke_ckpt, dataset_dir, root):
    return export_once(smoke_ckpt, dataset_dir, root, "float32")


@pytest.fixture(scope="module")
def small_data(tmp_path_factory):
    """One held-out test scene (fakes.build_fake): keeps the float16 checks short."""
    from fakes import build_fake

    return build_fake(tmp_path_factory.mktemp("small") / "weak-label-lfd", tasks=("dabbing",))


@pytest.fixture(scope="module")
def scene(dataset_dir):
    return scene_images(dataset_dir, "dabbing")[0][1]


def test_export_generates_the_same_trajectories_as_the_checkpoint(smoke_ckpt, export32, scene):
    module = load_model(smoke_ckpt).net
    model = WeakLabelModel.from_pretrained(export32)
    image = torch.from_numpy(scene.copy()).permute(2, 0, 1).float() / 255.0
    for spec, indices in (("press hard", {2: 1}), ("press softly and slowly behind the cube", {1: 1, 2: 0, 4: 0})):
        ref = module.generate(image, indices, 4, seed=7)
        out = model.generate(scene, spec, num=4, seed=7)
        assert torch.equal(torch.from_numpy(out.positions), ref["positions"])
        assert torch.equal(torch.from_numpy(out.efforts), ref["efforts"])
    other = model.generate(scene, "press hard", num=4, seed=8)
    assert not np.array_equal(other.positions, model.generate(scene, "press hard", num=4, seed=7).positions)


def test_an_export_folder_is_readable_like_any_folder_the_user_makes(export32):
    umask = os.umask(0)
    os.umask(umask)
    for path in [export32, *export32.rglob("*")]:
        mode = stat.S_IMODE(path.stat().st_mode)
        assert mode == (0o777 if path.is_dir() else 0o666) & ~umask, f"{path.name}: {oct(mode)}"


def test_an_export_holds_weights_gaussians_and_ranges_but_no_optimiser_state(smoke_ckpt, export32):
    names = sorted(p.relative_to(export32).as_posix() for p in export32.rglob("*") if p.is_file())
    scenes = [f"examples/dabbing-scene-{k}.png" for k in range(100, 105)]  # the 5 held-out test scenes
    assert names == ["config.json", *scenes, "model.safetensors", "recipe.yaml"], names
    assert "model:" in (export32 / "recipe.yaml").read_text()  # the run's resolved LightningCLI config
    state = load_file(export32 / "model.safetensors")
    module = load_model(smoke_ckpt).net
    assert set(state) == set(module.state_dict())  # the network's: no heads, no adversaries
    for key in ("channel_min", "channel_max", "gauss_means", "gauss_covariances", "gauss_counts"):
        assert torch.equal(state[key], module.state_dict()[key])
    assert not any("optim" in k or "exp_avg" in k for k in state)
    raw = torch.load(smoke_ckpt, weights_only=True)
    assert raw["optimizer_states"]  # the checkpoint has them; the export does not
    assert (export32 / "model.safetensors").stat().st_size < 0.4 * smoke_ckpt.stat().st_size
    config = json.loads((export32 / "config.json").read_text())
    assert config["format"] == "weaklfd-export" and config["task"] == "dabbing" and config["variant"] == "vae_weak"
    assert config["group_axes"] == {"lateral": 0, "depth": 1, "force": 2, "duration": 3, "speed": 4}
    assert [g["labels"] for g in config["labels"]["groups"]][2] == ["soft", "hard"]
    assert config["source"]["checkpoint_sha256"] == pretrained.sha256_file(smoke_ckpt)
    assert config["source"]["epoch"] == raw["epoch"]
    assert config["data"]["simulated"] is True and "simulator seed 0, realistic demonstrators" in config["data"]["provenance"]
    assert "hyper_parameters" not in config and config["model"]["latent_dim"] == 8 and config["format_version"] == 2
    assert not any(k.startswith(("heads.", "scene_head.", "adversary.")) or "discriminator" in k for k in state)


def test_float16_export_is_small_and_checked_against_the_checkpoint(smoke_ckpt, small_data, root, export32, scene):
    half = export_once(smoke_ckpt, small_data, root, "float16")
    size = (half / "model.safetensors").stat().st_size
    assert size < 5e6 and abs(size / (export32 / "model.safetensors").stat().st_size - 0.5) < 0.01
    config = json.loads((half / "config.json").read_text())
    check = config["float16_check"]
    assert config["dtype"] == "float16" and check["agreement"] >= 0.99
    assert check["trajectories"] == 2 * 1 * 10 and check["classes_compared"] == 2 * 1 * 10 * 5  # num x scenes x labels (x groups)
    assert load_file(half / "model.safetensors")["gauss_means"].dtype == torch.float16 and config["float32_modules"] == []
    model = WeakLabelModel.from_pretrained(half)
    assert all(p.dtype == torch.float32 for p in model.net.parameters())  # computed in float32
    a = WeakLabelModel.from_pretrained(export32).generate(scene, "press hard", num=3, seed=1)
    b = model.generate(scene, "press hard", num=3, seed=1)
    assert np.abs(a.positions - b.positions).max() < 0.05


def test_a_failed_float16_check_leaves_nothing(smoke_ckpt, small_data, tmp_path, monkeypatch):
    out = tmp_path / "models" / "dabbing"
    monkeypatch.setattr("weaklfd.pretrained.label_agreement", lambda *a, **k: {"agreement": 0.9, "classes_compared": 10})
    with pytest.raises(PretrainedError, match="float16 export generates other heuristic labels"):
        export_checkpoint(smoke_ckpt, out, dtype="float16", data=small_data, check_num=1, min_agreement=0.99)
    assert not out.exists() and list(out.parent.iterdir()) == []
    with pytest.raises(PretrainedError, match="give --data"):
        export_checkpoint(smoke_ckpt, out, dtype="float16")


def test_loading_an_export_never_unpickles(export32, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("unpickling on the export loading path")

    monkeypatch.setattr(torch, "load", refuse)
    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(pickle, "Unpickler", refuse)
    model = WeakLabelModel.from_pretrained(export32)
    assert model.net.has_label_gaussians


def test_a_hub_repo_id_is_downloaded_through_the_hub_client(export32, scene, monkeypatch):
    calls = []

    def fake_download(repo_id, filename, **kwargs):
        calls.append((repo_id, filename, kwargs.get("revision")))
        return str(export32 / filename)

    monkeypatch.setattr(huggingface_hub.hub_mixin, "hf_hub_download", fake_download)
    monkeypatch.setattr(pretrained, "hf_hub_download", fake_download)
    model = WeakLabelModel.from_pretrained("someone/weaklfd-dabbing", revision="v1")
    assert calls == [("someone/weaklfd-dabbing", "config.json", "v1"), ("someone/weaklfd-dabbing", "model.safetensors", "v1")]
    local = WeakLabelModel.from_pretrained(export32)
    assert np.array_equal(model.generate(scene, "press hard", 2).positions, local.generate(scene, "press hard", 2).positions)


def _http_error(status: int):
    from huggingface_hub.errors import HfHubHTTPError
    from test_hub import http

    request = http.Request("GET", "https://huggingface.co/someone/x/resolve/main/config.json")
    return HfHubHTTPError(f"{status} Client Error: Repository Not Found", response=http.Response(status, request=request))


@pytest.mark.parametrize(
    "error, match",
    [
        (lambda: _http_error(404), "the Hugging Face Hub has no weaklfd model 'someone/x': 404"),
        (lambda: huggingface_hub.errors.OfflineModeIsEnabled("offline mode is enabled"), "cannot load 'someone/x' from the Hugging Face Hub: offline"),
    ],
)
def test_hub_failures_are_one_line(monkeypatch, error, match):
    def fail(**kwargs):
        raise error()

    monkeypatch.setattr(huggingface_hub.hub_mixin, "hf_hub_download", fail)
    monkeypatch.setattr(pretrained, "hf_hub_download", fail)
    with pytest.raises(PretrainedError, match=match) as info:
        WeakLabelModel.from_pretrained("someone/x")
    assert "\n" not in str(info.value)


def _copy(export32, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(export32, bad)
    return bad


def _edit_config(folder, edit):
    config = json.loads((folder / "config.json").read_text())
    edit(config)
    (folder / "config.json").write_text(json.dumps(config))


@pytest.mark.parametrize(
    "damage, match",
    [
        ("missing", "no export folder"),
        ("no_config", "has no config.json"),
        ("not_ours", "is not a weaklfd export"),
        ("no_weights", "has no model.safetensors"),
        ("corrupt_weights", "is not a readable safetensors file"),
        ("foreign_regularizer", "unknown regularizer 'os.system'"),
        ("wrong_shape", "do not fit its config"),
        ("newer_format", "export format 99"),
    ],
)
def test_broken_exports_are_one_line(export32, tmp_path, damage, match):
    bad = _copy(export32, tmp_path)
    target = str(bad)
    if damage == "missing":
        target = str(tmp_path / "nothing" / "here")
    elif damage == "no_config":
        (bad / "config.json").unlink()
    elif damage == "not_ours":
        (bad / "config.json").write_text(json.dumps({"model_type": "bert"}))
    elif damage == "no_weights":
        (bad / "model.safetensors").unlink()
    elif damage == "corrupt_weights":
        (bad / "model.safetensors").write_bytes(b"\x00" * 64)
    elif damage == "foreign_regularizer":
        _edit_config(bad, lambda c: c["model"].update(regularizer={"class_path": "os.system", "init_args": {}}))
    elif damage == "wrong_shape":
        _edit_config(bad, lambda c: c["model"].update(latent_dim=12))
    elif damage == "newer_format":
        _edit_config(bad, lambda c: c.update(format_version=99))
    with pytest.raises(PretrainedError, match=match) as info:
        WeakLabelModel.from_pretrained(target)
    assert "\n" not in str(info.value)


def test_save_pretrained_round_trips(export32, tmp_path):
    model = WeakLabelModel.from_pretrained(export32)
    model.save_pretrained(tmp_path / "again")
    assert {p.name for p in (tmp_path / "again").iterdir()} == {"config.json", "model.safetensors", "README.md"}
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE((tmp_path / "again" / "model.safetensors").stat().st_mode) == 0o666 & ~umask  # safetensors writes 0600
    again = WeakLabelModel.from_pretrained(tmp_path / "again")
    for key, value in model.net.state_dict().items():
        assert torch.equal(value, again.net.state_dict()[key]), key
    assert again.info["source"] == model.info["source"]  # provenance survives a re-save
    card = huggingface_hub.ModelCard.load(tmp_path / "again" / "README.md")
    assert card.data.library_name == "weaklfd" and "robotics" in card.data.tags


def test_cli_export(smoke_ckpt, small_data, tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["export", "--ckpt", str(smoke_ckpt), "--out", str(out)]) == 0
    assert "model.safetensors 6.50 MB (float32)" in " ".join(capsys.readouterr().out.split())
    assert main(["export", "--ckpt", str(smoke_ckpt), "--out", str(out)]) == 2  # exists
    assert "pass --overwrite" in capsys.readouterr().err
    bad = tmp_path / "bad.ckpt"
    bad.write_bytes(b"junk" * 10)
    assert main(["export", "--ckpt", str(bad), "--out", str(tmp_path / "n")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("weaklfd: error: checkpoint") and "corrupt" in err[0]
    assert not (tmp_path / "n").exists()
    assert main(["export", "--ckpt", str(smoke_ckpt), "--out", str(tmp_path / "h"), "--dtype", "float16", "--data",
                 str(small_data), "--check-num", "1"]) == 0
    assert "float16 check: the same heuristic label as the checkpoint in" in " ".join(capsys.readouterr().out.split())


def test_a_tampered_safetensors_header_cannot_run_code(export32, tmp_path):
    """safetensors is data only: replacing the weights by a pickle payload just fails to parse."""
    bad = _copy(export32, tmp_path)

    class Boom:
        def __reduce__(self):
            return (exec, ("raise SystemExit('pwned')",))

    (bad / "model.safetensors").write_bytes(pickle.dumps(Boom()))
    with pytest.raises(PretrainedError, match="not a readable safetensors file"):
        WeakLabelModel.from_pretrained(bad)
    # and a well-formed file with other tensors is refused by the strict load
    save_file({"x": torch.zeros(2)}, str(bad / "model.safetensors"))
    with pytest.raises(PretrainedError, match="do not fit its config"):
        WeakLabelModel.from_pretrained(bad)


@pytest.mark.parametrize(
    "regularizer, gamma, variant",
    [("AdversarialUniform", 10.0, "aae_weak"), ("GumbelSoftmaxGroups", 0.0, "gs"), ("GaussianKL", 0.0, "vae")],
)
def test_every_latent_family_round_trips(tmp_path, regularizer, gamma, variant):
    torch.manual_seed(0)
    from weaklfd.module import WeakLabelModule

    losses = [{"class_path": "weaklfd.losses.WeakLabels", "init_args": {"weight": gamma}}] if gamma else []
    module = WeakLabelModule(network={"regularizer": f"weaklfd.nn.{regularizer}"}, losses=losses).net
    module.gauss_counts.fill_(10.0)
    WeakLabelModel(module, {"variant": variant}).save_pretrained(tmp_path / variant, dtype="float16")
    loaded = WeakLabelModel.from_pretrained(tmp_path / variant)
    assert loaded.variant == variant and type(loaded.net.regularizer).__name__ == regularizer
    assert json.loads((tmp_path / variant / "config.json").read_text())["dtype"] == "float16"
    assert (tmp_path / variant / "model.safetensors").stat().st_size < 5e6
    for key, value in module.state_dict().items():
        assert torch.allclose(value.float(), loaded.net.state_dict()[key].float(), atol=1e-2, rtol=1e-2), key
    image = torch.rand(3, 128, 128)
    a, b = module.generate(image, {2: 1}, 2, 0), loaded.net.generate(image, {2: 1}, 2, 0)
    assert torch.allclose(a["normalized"], b["normalized"], atol=0.05)


def test_an_export_folder_is_evaluated_like_its_checkpoint(smoke_ckpt, export32, small_data):
    from weaklfd.evaluation import evaluate_model
    from weaklfd.provenance import sha256_file

    from_export = evaluate_model(export32, small_data, num=3, seed=0)
    from_ckpt = evaluate_model(smoke_ckpt, small_data, num=3, seed=0)
    model = from_export["model"]
    assert model["checkpoint_sha256"] == sha256_file(smoke_ckpt) and model["export_dtype"] == "float32"
    assert model["epoch"] == from_ckpt["model"]["epoch"] and model["variant"] == from_ckpt["model"]["variant"]
    assert from_export["single"] == from_ckpt["single"]  # float32 export: the same weights, the same draws


def test_a_float16_export_keeps_a_standardised_image_code_s_encoder_float32(tmp_path):
    # with image_code_norm the code is divided by its (small) std over the training scenes, which would multiply the
    # encoder's float16 rounding: that encoder stays float32, the rest of the weights are halved
    from safetensors.torch import load_file

    from weaklfd.module import WeakLabelModule

    torch.manual_seed(0)
    module = WeakLabelModule(network={"image_code_norm": True}).net
    module.gauss_counts.fill_(10.0)
    WeakLabelModel(module).save_pretrained(tmp_path / "normed", dtype="float16")
    tensors = load_file(tmp_path / "normed" / "model.safetensors")
    floats = {k: v.dtype for k, v in tensors.items() if v.is_floating_point()}
    assert {d for k, d in floats.items() if k.startswith("image_encoder.")} == {torch.float32}
    assert {d for k, d in floats.items() if not k.startswith("image_encoder.")} == {torch.float16}
    assert json.loads((tmp_path / "normed" / "config.json").read_text())["float32_modules"] == ["image_encoder"]
    loaded = WeakLabelModel.from_pretrained(tmp_path / "normed")
    assert loaded.net.config.image_code_norm and all(p.dtype == torch.float32 for p in loaded.net.parameters())
    loaded.save_pretrained(tmp_path / "again", dtype="float32")  # a float32 re-save keeps nothing back, and says so
    assert "float32_modules" not in json.loads((tmp_path / "again" / "config.json").read_text())
    image = torch.rand(3, 128, 128)
    module.eval(), loaded.net.eval()
    a, b = module.generate(image, {2: 1}, 2, 0), loaded.net.generate(image, {2: 1}, 2, 0)
    assert torch.allclose(a["normalized"], b["normalized"], atol=0.05)


def test_a_killed_export_s_staging_is_removed_by_the_next_and_no_user_file_is_replaced(smoke_ckpt, tmp_path):
    out = tmp_path / "models" / "dabbing"
    out.parent.mkdir(parents=True)
    dead = 2**22 + 12345  # above the default pid_max: no process has it
    stale = out.with_name(f"{out.name}.tmp-{dead}")
    stale.mkdir()
    (stale / "model.safetensors").write_bytes(b"half-written")
    export_checkpoint(smoke_ckpt, out)
    assert not stale.exists() and sorted(p.name for p in out.parent.iterdir()) == ["dabbing"]
    (out / "thesis.tex").write_text("the user's")
    with pytest.raises(PretrainedError, match="holds thesis.tex, which no export writes"):
        export_checkpoint(smoke_ckpt, out, overwrite=True)
    assert (out / "thesis.tex").read_text() == "the user's" and (out / "config.json").is_file()


def test_generated_json_is_strict_or_refused(export32, scene):
    import dataclasses

    model = WeakLabelModel.from_pretrained(export32)
    out = model.generate(scene, "press hard", num=2)
    json.loads(out.to_json(), parse_constant=lambda name: pytest.fail(f"{name} in the JSON"))
    broken = dataclasses.replace(out, positions=np.full_like(out.positions, np.nan))
    with pytest.raises(WeakLFDError, match="hold NaN or inf; nothing is written"):
        broken.to_json()
