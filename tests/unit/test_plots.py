"""The pictures: one demonstration (data show) with its effort limits, generated trajectories with their verdict marks."""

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


# ------------------------------------------------------------------------------ verdict marks
def _artists(fig):
    """Every text of the figure (titles, annotations, legend entries, figure texts) with its font size."""
    from matplotlib.text import Text

    return [t for t in fig.findobj(Text) if t.get_text()]


def _trajectories(n=3, task_pose=(0.1319, 0.7610, 0.3354, -1.2417, -0.2664, -4.2743, -0.2193)):
    q = np.tile(np.array(task_pose), (n, 240, 1))
    q[:, :, 0] += np.linspace(-0.15, 0.15, n)[:, None]  # each trajectory elsewhere on the table
    q[:, 100:140, 6] += np.linspace(0.0, 2.0, 40)  # a roll of the wrist in the middle
    return q, np.zeros_like(q)


def test_verdict_marks_are_numbered_from_one_in_readable_type_with_a_legend():
    from weaklfd.plots import MARK_FONT, MET, MISSED, JudgedPoints, trajectories_figure

    image = np.full((128, 128, 3), 150, np.uint8)
    q, tau = _trajectories()
    judged = JudgedPoints(np.array([[30.0, 40.0], [60.0, 60.0], [90.0, 80.0]]), objects={"cube": (64.0, 64.0)})
    fig = trajectories_figure(image, q, tau, verdicts=[(True, ""), (False, "force=soft"), (False, "force=soft")], judged=judged)
    scene = fig.axes[0]
    legend = scene.get_legend()
    assert legend is not None and legend in scene.get_children()
    entries = [t.get_text() for t in legend.get_texts()]
    assert any("meets every specified label" in e for e in entries) and any("misses a label" in e for e in entries)
    assert any("centre of cube" in e for e in entries) and "dab point" in legend.get_title().get_text()
    numbers = {t.get_text(): t for t in scene.texts if t.get_text().isdigit()}
    assert set(numbers) == {"1", "2", "3"}  # 1-based, as the CLI's verdict line counts
    assert numbers["1"].get_color() == MET and numbers["2"].get_color() == MISSED
    assert all(t.get_fontsize() >= 9 for t in numbers.values()) and MARK_FONT >= 9
    assert all(t.get_fontsize() >= 9 for t in [*legend.get_texts(), legend.get_title()])
    below = " ".join(t.get_text() for t in fig.texts)
    assert "1/3 meet every specified label" in below and "met: 1" in below and "missed: 2, 3 (force=soft)" in below
    assert all(t.get_fontsize() >= 9 for t in fig.texts)
    assert tuple(numbers["2"].xy) == (60.0, 60.0)  # drawn where the heuristics judged it


def test_without_verdicts_there_are_no_marks_and_no_legend():
    from weaklfd.plots import trajectories_figure

    q, tau = _trajectories()
    fig = trajectories_figure(np.zeros((128, 128, 3), np.uint8), q, tau)
    assert fig.axes[0].get_legend() is None and not [t for t in fig.axes[0].texts if t.get_text().isdigit()]


def test_wrong_number_of_judged_points_is_refused():
    from weaklfd.plots import JudgedPoints, trajectories_figure

    q, tau = _trajectories()
    with pytest.raises(ValueError, match=r"judged points must be \(3, 2\)"):
        trajectories_figure(np.zeros((128, 128, 3), np.uint8), q, tau, verdicts=[(True, "")] * 3, judged=JudgedPoints(np.zeros((2, 2))))


# ------------------------------------------------------------------------------ effort axes
def _effort_axes(fig):
    return [ax for ax in fig.axes if ax.get_xlabel() == "step"]  # the effort row (7 plots)


def test_a_press_far_below_the_effort_limit_is_not_flattened_by_it():
    from weaklfd.plots import trajectories_figure

    image, q, _ = _demo()
    tau = np.zeros((240, 7))
    tau[50:150, 1] = 6.0  # a 6 N m press against a 30 N m limit
    fig = trajectories_figure(image, q[None], tau[None], [240], effort_limits=np.full(7, 30.0))
    lift = _effort_axes(fig)[1]
    low, high = lift.get_ylim()
    assert 6.0 < high < 8.0 and low > -1.0  # the axis follows the trace
    assert not [line for line in lift.get_lines() if abs(line.get_ydata()[0]) == 30.0]  # no line far off the trace
    assert any(t.get_text() == "limit ±30" for t in lift.texts)  # but the limit is named


def test_a_limit_within_reach_of_the_trace_is_drawn():
    from weaklfd.plots import trajectories_figure

    image, q, _ = _demo()
    tau = np.zeros((240, 7))
    tau[50:150, 1] = 6.0
    fig = trajectories_figure(image, q[None], tau[None], [240], effort_limits=np.full(7, 8.0))
    lift = _effort_axes(fig)[1]
    assert sorted(round(float(line.get_ydata()[0]), 3) for line in lift.get_lines()[-2:]) == [-8.0, 8.0]
    assert lift.get_ylim()[1] > 8.0 and not lift.texts
    assert "dashed" in _effort_axes(fig)[0].get_ylabel()


# ------------------------------------------------------------------------------ the API's picture
def _generated(task, labels, q):
    from weaklfd.trajectories import GeneratedTrajectories

    image = np.full((128, 128, 3), 140, np.uint8)
    image[40:50, 30:40] = (200, 30, 30)  # the red object (cube or red cup)
    image[60:70, 80:90] = (30, 40, 200)  # the blue cup
    n = len(q)
    return GeneratedTrajectories(task=task, spec="s", labels=labels, image=image, positions=q, efforts=np.zeros_like(q),
                                 normalized=np.zeros((n, 240, 14)), latents=np.zeros((n, 8)),
                                 effort_min=np.full(7, -30.0), effort_max=np.full(7, 30.0))


def test_the_pouring_picture_marks_the_point_the_cup_verdict_judges():
    """The cup verdict compares the pour point (largest tilt) dropped to the rim height with the cups; the
    mark is drawn there, not at the tool's lowest point or at the path's end."""
    import torch

    from weaklfd.evaluation import spatial_points
    from weaklfd.metrics import HeuristicLabeler

    q, _ = _trajectories(4)
    out = _generated("pouring", {"cup": "blue_cup"}, q)
    judged = out.judged_points()
    labeler = HeuristicLabeler("pouring", torch.full((7,), -30.0), torch.full((7,), 30.0))
    expected = spatial_points(labeler, torch.from_numpy(q)).numpy()
    np.testing.assert_allclose(judged.points, expected, atol=1e-9)
    cups = np.array([judged.objects["red_cup"], judged.objects["blue_cup"]])
    nearer = np.linalg.norm(judged.points[:, None] - cups[None], axis=-1).argmin(1)  # the cup each mark is nearer to
    assert (nearer == out.heuristic_classes()[:, 0]).all()  # schema order: red_cup 0, blue_cup 1
    assert judged.tool_points is not None and "rim height" in judged.name
    scene = out.figure().axes[0]
    assert scene.get_legend() is not None and "pour point" in scene.get_legend().get_title().get_text()
    assert {t.get_text() for t in scene.texts if t.get_text().isdigit()} == {"1", "2", "3", "4"}


def test_the_dabbing_picture_marks_the_dab():
    import torch

    from weaklfd.metrics import heuristics as h
    from weaklfd.robot.camera import Kinect2Camera
    from weaklfd.robot.kinematics import PR2Arm

    q, _ = _trajectories(2)
    out = _generated("dabbing", {"lateral": "left"}, q)
    np.testing.assert_allclose(out.judged_points().points, h.dab_pixels(torch.from_numpy(q), PR2Arm(), Kinect2Camera()).numpy())
    assert out.plot().size == (1600, 600)
