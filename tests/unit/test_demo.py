"""The demo page's work (DemoSession), without Gradio; and the weaklfd demo command's errors."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest
from exports import export_once
from PIL import Image

from weaklfd.cli import main
from weaklfd.demo import DemoSession


@pytest.fixture(scope="module")
def session(smoke_ckpt, dataset_dir, tmp_path_factory):
    export = export_once(smoke_ckpt, dataset_dir, tmp_path_factory.mktemp("demo-exports"), "float32")
    return DemoSession.from_folder(export, out_dir=tmp_path_factory.mktemp("demo-out"))


def test_the_test_scenes_of_the_export_are_offered(session):
    assert list(session.scenes) == [f"test scene {k}" for k in range(100, 105)]
    assert all(im.shape == (128, 128, 3) and im.dtype == np.uint8 for im in session.scenes.values())
    assert "SIMULATED" in session.intro() and "c2 = force (soft/hard)" in session.intro()


def test_a_request_gives_the_figure_the_verdicts_and_the_json(session):
    png, rows, json_path, status = session.run("test scene 101", None, "press hard and slowly left of the cube", 4, 2)
    assert Image.open(png).size == (1600, 600)
    record = json.loads(open(json_path).read())
    assert record["labels"] == {"lateral": "left", "force": "hard", "speed": "slow"} and len(record["trajectories"]) == 4
    assert len(rows) == 4 and all(len(r) == 4 for r in rows)
    assert [r[0] for r in rows] == ["1", "2", "3", "4"]  # numbered as the figure's marks and the CLI's verdict line
    assert all(cell.split()[-1] in "✓✗" for r in rows for cell in r[1:])
    assert status.startswith("Read as **lateral = left, force = hard, speed = slow**; the heuristics agree")
    assert session.headers("press hard and slowly left of the cube") == ["sample", "lateral (heuristic)", "force (heuristic)", "speed (heuristic)"]
    # the table is the heuristics' verdicts of the same samples
    again = session.model.generate(session.scenes["test scene 101"], "press hard and slowly left of the cube", 4, 2)
    assert [r[2].split()[0] for r in rows] == [v["force"]["heuristic"] for v in again.verdicts()]


@pytest.mark.parametrize(
    "scene, upload, spec, num, message",
    [
        ("test scene 100", None, "press hard softly", 3, "'hard' and 'softly' are both force labels"),
        ("test scene 100", None, "press wobbly", 3, "unknown word 'wobbly'"),
        (None, None, "press hard", 3, "pick a test scene or upload"),
        (None, np.zeros((64, 64, 3), np.uint8), "press hard", 3, "the scene is 64x64, expected 128x128"),
        ("test scene 100", None, "press hard", 0, "samples must be between 1 and 20"),
    ],
)
def test_bad_requests_show_one_line_and_write_nothing(session, scene, upload, spec, num, message):
    before = set(session.out_dir.iterdir())
    png, rows, json_path, status = session.run(scene, upload, spec, num, 0)
    assert (png, rows, json_path) == (None, [], None)
    assert status.startswith("**error:** ") and message in status and "\n" not in status
    assert set(session.out_dir.iterdir()) == before


def test_an_uploaded_scene_without_the_cube_is_judged_where_it_can_be(session):
    _, rows, _, status = session.run(None, np.full((128, 128, 3), 140, np.uint8), "press hard left", 2, 0)
    assert [r[1] for r in rows] == ["n/a ?", "n/a ?"]
    assert "lateral not judged: the scene's object was not found by its colour" in status


@pytest.mark.skipif(importlib.util.find_spec("gradio") is None, reason="gradio (the demo extra) is not installed")
def test_the_page_is_built_around_the_session(session):
    app = build = __import__("weaklfd.demo", fromlist=["build_app"]).build_app(session)
    ids = {getattr(b, "elem_id", None) for b in app.blocks.values()}
    assert {"scene", "upload", "spec", "num", "seed", "generate", "figure", "verdicts", "download", "status"} <= ids
    del build


@pytest.mark.skipif(importlib.util.find_spec("gradio") is None, reason="gradio (the demo extra) is not installed")
def test_the_figure_has_the_page_s_full_width(session):
    """The figure is a child of the page's top level, not of a column that shares a row with the controls."""
    from weaklfd.demo import build_app

    app = build_app(session)
    figure = next(b for b in app.blocks.values() if getattr(b, "elem_id", None) == "figure")
    assert figure.parent is app and figure in app.children


def test_the_demo_figure_carries_the_verdict_marks(session):
    png, rows, _, _ = session.run("test scene 101", None, "press hard and slowly left of the cube", 3, 0)
    out = session.model.generate(session.scenes["test scene 101"], "press hard and slowly left of the cube", 3, 0)
    scene = out.figure().axes[0]
    assert scene.get_legend() is not None
    assert {t.get_text() for t in scene.texts if t.get_text().isdigit()} == {r[0] for r in rows} == {"1", "2", "3"}


def test_cli_demo_errors_are_one_line(tmp_path, capsys):
    assert main(["demo", "--model", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("weaklfd: error: no export folder")


def test_without_gradio_the_demo_says_how_to_install_it(session, monkeypatch):
    import builtins

    import weaklfd.demo as demo
    from weaklfd.errors import WeakLFDError

    real_import = builtins.__import__

    def no_gradio(name, *args, **kwargs):
        if name == "gradio" or name.startswith("gradio."):
            raise ImportError("No module named 'gradio'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_gradio)
    with pytest.raises(WeakLFDError, match=r'the demo needs Gradio: pip install -e "\.\[demo\]"'):
        demo.build_app(session)
