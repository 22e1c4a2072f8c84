"""``weaklfd data ...`` through main(): the picture, a build on fake data, usage errors."""

from __future__ import annotations

import pytest
from fakes import build_fake, fake_simulate
from PIL import Image

import datamodules.build
from weaklfd.cli import main
from weaklfd.errors import DatasetError


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return build_fake(tmp_path_factory.mktemp("cli") / "weak-label-lfd")


@pytest.mark.parametrize("task, split, index", [("dabbing", "train", 0), ("pouring", "test", 2)])
def test_show_writes_a_png_of_the_expected_size(folder, tmp_path, capsys, task, split, index):
    png = tmp_path / "demo.png"
    argv = ["data", "show", str(folder), "--task", task, "--split", split, "--index", str(index), "--out", str(png)]
    assert main(argv) == 0
    assert f"wrote {png}" in capsys.readouterr().out.replace("\n", "")
    with Image.open(png) as img:
        assert img.size == (1600, 600) and img.format == "PNG"
    assert [p.name for p in tmp_path.iterdir()] == ["demo.png"]  # no temporary file left


def test_show_rejects_a_bad_index_and_split(folder, tmp_path, capsys):
    png = tmp_path / "demo.png"
    assert main(["data", "show", str(folder), "--index", "99", "--out", str(png)]) == 2
    assert capsys.readouterr().err == "weaklfd: error: --index 99 is out of range: dabbing/train has 20 rows\n"
    assert main(["data", "show", str(folder), "--split", "validation", "--out", str(png)]) == 2
    assert "has no split 'validation' (splits: train, test)" in capsys.readouterr().err
    assert not png.exists()


def test_build_through_the_cli(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(datamodules.build, "_default_simulate", lambda: fake_simulate)
    monkeypatch.chdir(tmp_path)
    assert main(["data", "build", "--task", "pouring", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "built weak-label-lfd" in out and "pouring" in out and "12" in out and "dabbing" not in out
    assert sorted(p.name for p in (tmp_path / "weak-label-lfd").iterdir()) == ["README.md", "pouring"]
    assert main(["data", "build", "--task", "pouring"]) == 2
    assert capsys.readouterr().err == "weaklfd: error: weak-label-lfd exists; pass --overwrite to replace it\n"
    assert main(["data", "build", "--out", "other", "--overwrite"]) == 0
    assert sorted(p.name for p in (tmp_path / "other").iterdir()) == ["README.md", "dabbing", "pouring"]


@pytest.mark.parametrize(
    "argv, needle",
    [
        ([], "required"),
        (["fly"], "invalid choice: 'fly'"),
        (["data"], "required"),
        (["data", "build", "--task", "wiping"], "invalid choice: 'wiping'"),
        (["data", "build", "--cooccurrence", "even"], "invalid choice: 'even'"),
        (["data", "show", "x", "--index", "one"], "invalid int value: 'one'"),
    ],
)
def test_usage_errors_exit_2(argv, needle, capsys):
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_help_exits_0_and_debug_reraises(tmp_path, capsys):
    assert main(["data", "--help"]) == 0
    assert "build" in capsys.readouterr().out
    with pytest.raises(DatasetError, match="no such dataset folder"):
        main(["--debug", "data", "show", str(tmp_path / "nothing")])


def test_show_can_also_write_the_bare_scene(folder, tmp_path):
    scene = tmp_path / "scene.png"
    args = ["data", "show", str(folder), "--task", "dabbing", "--index", "0", "--out", str(tmp_path / "d.png")]
    assert main(args + ["--scene-out", str(scene)]) == 0
    with Image.open(scene) as im:
        assert im.size == (128, 128) and im.mode == "RGB"
