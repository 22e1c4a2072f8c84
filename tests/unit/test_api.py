"""The public API: from weaklfd import ..., a README example that runs, and the generation result."""

from __future__ import annotations

import doctest
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
import torch
from exports import export_once
from PIL import Image

import weaklfd
from weaklfd.pretrained import scene_images

README = Path(__file__).resolve().parents[2] / "README.md"


@pytest.fixture(scope="module")
def export32(smoke_ckpt, dataset_dir, tmp_path_factory):
    return export_once(smoke_ckpt, dataset_dir, tmp_path_factory.mktemp("api-exports"), "float32")


def test_the_package_top_names_the_api():
    from importlib import metadata

    from weaklfd import GeneratedTrajectories, WeakLabelModel, load_dataset_folder, parse_spec  # noqa: F401

    assert weaklfd.__version__ == metadata.version("weaklfd")
    assert set(weaklfd.__all__) <= set(dir(weaklfd))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        weaklfd.nope  # noqa: B018


def test_the_api_doctests_pass():
    import weaklfd.api

    result = doctest.testmod(weaklfd.api)
    assert result.attempted >= 2 and result.failed == 0


def test_the_readme_python_example_runs(export32, dataset_dir, tmp_path, monkeypatch):
    block = re.search(r"<!-- python-api -->\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    (tmp_path / "models").mkdir()
    os.symlink(export32, tmp_path / "models" / "dabbing")
    os.symlink(dataset_dir, tmp_path / "weak-label-lfd")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)  # the README's own lines, as a notebook runs them
    record = json.loads((tmp_path / "trajectories.json").read_text())
    assert record["labels"] == {"depth": "behind", "force": "soft"} and len(record["trajectories"]) == 5
    assert Image.open(tmp_path / "trajectories.png").size == (1600, 600)
    assert len(namespace["out"].verdicts()) == 5


def test_every_image_form_gives_the_same_trajectories(export32, dataset_dir, tmp_path):
    import cv2

    model = weaklfd.WeakLabelModel.from_pretrained(export32)
    rgb = scene_images(dataset_dir, "dabbing")[0][1]
    path = tmp_path / "scene.png"
    cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    forms = [rgb, Image.fromarray(rgb), str(path), path, torch.from_numpy(rgb.copy()).permute(2, 0, 1).float() / 255]
    outs = [model.generate(form, "press hard", num=2, seed=3) for form in forms]
    assert all(np.array_equal(outs[0].positions, o.positions) for o in outs[1:])
    assert np.array_equal(model.generate(rgb, {"force": "hard"}, 2, 3).positions, outs[0].positions)
    with pytest.raises(weaklfd.WeakLFDError, match="expected 128x128"):
        model.generate(np.zeros((64, 64, 3), np.uint8), "press hard")
    with pytest.raises(weaklfd.WeakLFDError, match="unknown word 'wobbly'"):
        model.generate(rgb, "press wobbly")
    for num in (0, -1, 10**6, 2.5, "many"):
        with pytest.raises(weaklfd.WeakLFDError, match="num must be an integer from 1 to 1000"):
            model.generate(rgb, "press hard", num=num)
    with pytest.raises(weaklfd.WeakLFDError, match=r"seed must be an integer from 0 to 4294967295, got -1"):
        model.generate(rgb, "press hard", seed=-1)
    for rate in (0, 1e-320, float("nan"), float("inf")):
        with pytest.raises(weaklfd.WeakLFDError, match="--rate-hz must be a positive number"):
            model.generate(rgb, "press hard", rate_hz=rate)


def test_the_result_writes_json_npz_png_and_judges_its_samples(export32, dataset_dir, tmp_path):
    model = weaklfd.WeakLabelModel.from_pretrained(export32)
    rgb = scene_images(dataset_dir, "dabbing")[0][1]
    out = model.generate(rgb, "press hard and slowly left of the cube", num=3, seed=0)
    record = json.loads(out.to_json(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert record["joint_names"][0] == "r_shoulder_pan_joint" and record["units"]["efforts"] == "N m"
    point = record["trajectories"][0]["points"][10]
    assert point["time_from_start"] == 1.0 and len(point["positions"]) == 7
    assert set(record["trajectories"][0]["heuristic"]) == {"lateral", "force", "speed"}
    assert out.to_json(tmp_path / "t.json").read_text() == out.to_json()
    npz = np.load(out.to_npz(tmp_path / "t.npz"))
    assert npz["positions"].shape == (3, 240, 7) and npz["latents"].shape == (3, 8)
    picture = out.plot()
    assert isinstance(picture, Image.Image) and picture.size == (1600, 600)
    assert out.plot(tmp_path / "t.png").size == (1600, 600) and (tmp_path / "t.png").is_file()
    # the verdicts are the heuristics' own classes
    classes = out.heuristic_classes()
    for k, verdict in enumerate(out.verdicts()):
        assert verdict["force"]["heuristic"] == ("soft", "hard")[classes[k, 2]]
        assert verdict["force"]["ok"] == (classes[k, 2] == 1)
    expected = np.mean([(c[0] == 0) and (c[2] == 1) and (c[4] == 0) for c in classes])
    assert out.accuracy() == pytest.approx(expected)


def test_a_scene_without_the_cube_leaves_spatial_labels_unjudged(export32):
    model = weaklfd.WeakLabelModel.from_pretrained(export32)
    grey = np.full((128, 128, 3), 140, np.uint8)
    out = model.generate(grey, "press hard left of the cube", num=2)
    assert [v["lateral"]["ok"] for v in out.verdicts()] == [None, None]
    assert all(v["force"]["ok"] is not None for v in out.verdicts())
    assert out.unjudged() == ["lateral"]


def test_parse_spec_and_load_dataset_folder(dataset_dir):
    assert weaklfd.parse_spec("pour fully into the red cup", "pouring") == {"cup": "red_cup", "amount": "fully"}
    test = weaklfd.load_dataset_folder(dataset_dir, "pouring", split="test")
    assert len(test) == 24
    with pytest.raises(weaklfd.WeakLFDError):
        weaklfd.load_dataset_folder(dataset_dir.parent / "missing")
