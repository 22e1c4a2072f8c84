"""The data-show figure: one demonstration with the URDF effort limits drawn on the effort plots."""

from __future__ import annotations

import numpy as np
import pytest

from weaklfd.plots import plot_demonstration


def _demo():
    rng = np.random.default_rng(0)
    image = rng.integers(0, 255, (128, 128, 3), dtype=np.uint8)
    q = np.tile(np.array([-0.6, 0.3, -1.6, -1.5, -1.8, -1.4, -2.2]), (240, 1))
    return image, q, rng.normal(0, 3, (240, 7))


def test_show_figure_is_written_with_default_and_given_limits(tmp_path):
    image, q, tau = _demo()
    out = plot_demonstration(image, q, tau, 200, "t", tmp_path / "a.png")
    assert out.stat().st_size > 10_000
    out = plot_demonstration(image, q, tau, 200, "t", tmp_path / "b.png", effort_limits=np.full(7, 50.0))
    assert out.stat().st_size > 10_000


def test_bad_effort_limits_are_rejected(tmp_path):
    image, q, tau = _demo()
    with pytest.raises(ValueError, match=r"effort_limits must be \(7,\)"):
        plot_demonstration(image, q, tau, 200, "t", tmp_path / "c.png", effort_limits=np.ones(3))
    assert not (tmp_path / "c.png").exists()


def test_study_chart_titles_say_how_the_trajectories_were_drawn():
    from weaklfd.conditioning import draws_note

    assert draws_note({"spread": 1.0, "sampler": "product"}) == ""  # the paper's sampling, single labels: nothing to add
    assert draws_note({"spread": 1.0, "sampler": "product"}, sampler=True) == ", product sampler"
    assert draws_note({"spread": 0.25, "sampler": "paper"}, sampler=True) == ", paper sampler, spread 0.25"
    assert draws_note({"spread": 0.5, "emphasis": 1.5, "sampler": "product"}) == ", spread 0.5, emphasis 1.5"
    assert draws_note({}) == ""  # summaries written before either was recorded
