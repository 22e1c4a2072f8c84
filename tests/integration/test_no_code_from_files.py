"""A class path in a checkpoint or an export is looked up among weaklfd's own classes: nothing it names is imported."""

from __future__ import annotations

import json
import shutil
import sys

import pytest
import torch

from conftest import RECIPES
from weaklfd.cli import main

HELPER = "helper_reg_module_that_must_not_run"
# modules whose import does something: this prints the Zen of Python, antigravity opens a web browser, the helper
# (planted beside the working directory) writes a file
NAMED = ("this", "antigravity", HELPER)


@pytest.fixture
def planted(tmp_path, monkeypatch):
    """A module beside the working directory whose import writes a file, and the marker it would write."""
    marker = tmp_path / "ran.txt"
    (tmp_path / f"{HELPER}.py").write_text(f"open({str(marker)!r}, 'w').write('imported')\nclass Reg: pass\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in NAMED:
        sys.modules.pop(name, None)
    yield marker
    assert not [name for name in NAMED if name in sys.modules]


def _tampered(smoke_ckpt, tmp_path, edit):
    ckpt = torch.load(smoke_ckpt, map_location="cpu", weights_only=True)
    edit(ckpt["hyper_parameters"])
    path = tmp_path / "tampered.ckpt"
    torch.save(ckpt, path)
    return path


@pytest.mark.parametrize("module", NAMED)
def test_a_checkpoint_naming_a_module_never_imports_it(module, smoke_ckpt, dataset_dir, tmp_path, planted, capsys):
    def regularizer(hp):
        hp["network"]["regularizer"] = {"class_path": f"{module}.Reg", "init_args": {}}

    def loss(hp):
        hp["losses"].append({"class_path": f"{module}.Reg", "init_args": {}})

    scene = tmp_path / "scene.png"
    assert main(["data", "show", str(dataset_dir), "--task", "dabbing", "--split", "test", "--index", "0", "--out", str(tmp_path / "d.png"),
                 "--scene-out", str(scene)]) == 0
    fit = ["fit", "--config", str(RECIPES / "smoke.yaml"), "--data.path", str(dataset_dir), "--trainer.logger.init_args.save_dir", str(tmp_path / "runs")]
    generate = ["generate", "--image", str(scene), "--spec", "press hard", "--num", "1", "--out", str(tmp_path / "g")]
    # generate, evaluate, export, the demo and the API load through the same model_config; fit resumes through LightningCLI
    calls = [(regularizer, generate[:1] + ["--ckpt"]), (regularizer, fit + ["--ckpt_path"]), (loss, fit + ["--ckpt_path"])]
    for edit, args in calls:
        ckpt = _tampered(smoke_ckpt, tmp_path, edit)
        capsys.readouterr()
        full = args + [str(ckpt)] + (generate[1:] if args[0] == "generate" else [])
        assert main(full) == 2, full
        out = capsys.readouterr()
        assert "\n" not in out.err.strip() and f"{module}.Reg" in out.err, out.err
        assert "Beautiful is better" not in out.out + out.err
    assert not planted.exists()


def test_an_export_naming_a_module_never_imports_it(smoke_ckpt, tmp_path, planted):
    from weaklfd.pretrained import PretrainedError, WeakLabelModel

    assert main(["export", "--ckpt", str(smoke_ckpt), "--out", str(tmp_path / "e")]) == 0
    config = json.loads((tmp_path / "e" / "config.json").read_text())
    for module in NAMED:
        config["model"]["regularizer"] = {"class_path": f"{module}.Reg", "init_args": {}}
        (tmp_path / "e" / "config.json").write_text(json.dumps(config))
        with pytest.raises(PretrainedError, match=f"unknown regularizer '{module}.Reg'"):
            WeakLabelModel.from_pretrained(tmp_path / "e")
    assert not planted.exists()
    shutil.rmtree(tmp_path / "e")
