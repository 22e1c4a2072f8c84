"""Figures (matplotlib, Agg, no pyplot state): a picture of one demonstration.

The tool path is drawn as in the paper's figures: the end-effector positions from the arm's forward
kinematics, projected into the Kinect2 image, coloured from cyan to magenta as time goes on.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from matplotlib import patheffects
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.gridspec import GridSpec
from matplotlib.lines import Line2D

from weaklfd.atomic import atomic_path
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import JOINT_NAMES, N_JOINTS

TIME_CMAP = "cool"  # cyan -> magenta, the paper's time colouring
MARK_FONT = 10  # the verdict numbers and their legend: readable at the PNG's 100 dpi
LEGEND_FONT = 9
MET, MISSED = "#00d400", "#ff2a2a"  # green / red marks, each with a black outline so they read on any scene
LIMIT_REACH = 2.0  # an effort limit is drawn as a line only within this many times the trace's own span
_OUTLINE = [patheffects.withStroke(linewidth=2.5, foreground="black")]


def short_joint_name(name: str) -> str:
    """``r_shoulder_lift_joint`` -> ``shoulder_lift``."""
    return name.removeprefix("r_").removesuffix("_joint")


def project_tool_path(
    joint_positions: np.ndarray, arm: PR2Arm | None = None, camera: Kinect2Camera | None = None
) -> np.ndarray:
    """(T, 7) joint angles (rad) -> (T, 2) pixel (u, v) of the tool; NaN where behind the camera."""
    arm = arm or PR2Arm()
    camera = camera or Kinect2Camera()
    xyz = arm.tool_position(torch.as_tensor(np.asarray(joint_positions), dtype=torch.float64))  # (T, 3) base_link
    uv, depth = camera.project(xyz)  # (T, 2), (T,)
    uv = uv.numpy().copy()
    uv[depth.numpy() <= 0] = np.nan
    return uv


@dataclass(frozen=True)
class JudgedPoints:
    """Where the heuristics judge each trajectory's spatial label, for the verdict marks.

    Args:
        points: (N, 2) pixel (u, v) of the point the spatial heuristic compares with the objects
            (dabbing: the dab, the tool's lowest point; pouring: the pour point dropped to the rim).
        name: what the point is, for the legend.
        tool_points: (N, 2) pixel of the tool itself at that moment, where it differs from
            ``points`` (pouring: the tool above the rim); a dashed line joins the two. None: the same.
        objects: object name -> (u, v) pixel of its segmented centre, the landmarks the points are
            compared with (drawn as crosses).
    """

    points: np.ndarray
    name: str = "dab point (the tool's lowest point)"
    tool_points: np.ndarray | None = None
    objects: dict[str, tuple[float, float]] = field(default_factory=dict)


def lowest_tool_points(positions: np.ndarray, lengths: list[int], arm: PR2Arm | None, camera: Kinect2Camera) -> np.ndarray:
    """(N, T, 7) rad -> (N, 2) pixel of each trajectory's lowest tool point (the dabbing heuristic's dab)."""
    arm = arm or PR2Arm()
    out = np.full((len(positions), 2), np.nan)
    for k, length in enumerate(lengths):
        xyz = arm.tool_position(torch.as_tensor(positions[k, :length], dtype=torch.float64))  # (L, 3)
        uv, depth = camera.project(xyz[int(xyz[:, 2].argmin())])
        if float(depth) > 0:
            out[k] = uv.numpy()
    return out


def _verdict_text(verdicts: list[tuple[bool, str]]) -> str:
    """``heuristics: 3/5 meet ...; met: 2, 4, 5; missed: 1, 3 (cup=red_cup)``: 1-based sample numbers, the
    misses grouped by what the heuristics found instead."""
    met = [str(k + 1) for k, (ok, _) in enumerate(verdicts) if ok]
    missed: dict[str, list[str]] = {}
    for k, (ok, note) in enumerate(verdicts):
        if not ok:
            missed.setdefault(note, []).append(str(k + 1))
    parts = [f"heuristics: {len(met)}/{len(verdicts)} meet every specified label"]
    if met:
        parts.append("met: " + ", ".join(met))
    if missed:
        parts.append("missed: " + "; ".join(", ".join(ks) + (f" ({note})" if note else "") for note, ks in missed.items()))
    return "; ".join(parts)


def _mark_verdicts(fig, ax, verdicts: list[tuple[bool, str]], judged: JudgedPoints) -> None:
    """Number each trajectory (1-based) at its judged point: a green circle where the heuristics find
    every specified label, a red cross where one is missed; a legend and the list of misses below."""
    points = np.asarray(judged.points, dtype=np.float64)
    tools = None if judged.tool_points is None else np.asarray(judged.tool_points, dtype=np.float64)
    for k, (ok, _) in enumerate(verdicts):
        u, v = points[k]
        if not (np.isfinite(u) and np.isfinite(v)):
            continue
        color = MET if ok else MISSED
        if tools is not None and np.isfinite(tools[k]).all():
            ax.plot([tools[k, 0], u], [tools[k, 1], v], color="white", linewidth=1.0, linestyle="--", alpha=0.9)
        ax.scatter([u], [v], s=90, marker="o" if ok else "X", facecolors="none" if ok else color,
                   edgecolors=color if ok else "black", linewidths=1.8 if ok else 0.8, zorder=5)
        ax.annotate(str(k + 1), (u, v), xytext=(5, 4), textcoords="offset points", color=color, fontsize=MARK_FONT,
                    weight="bold", path_effects=_OUTLINE, zorder=6)
    for name, (u, v) in judged.objects.items():
        ax.scatter([u], [v], s=70, marker="+", color="white", linewidths=1.6, zorder=4, path_effects=_OUTLINE)
    handles = [
        Line2D([], [], marker="o", linestyle="", markerfacecolor="none", markeredgecolor=MET, markeredgewidth=1.8, markersize=9,
               label="sample n meets every specified label"),
        Line2D([], [], marker="X", linestyle="", markerfacecolor=MISSED, markeredgecolor="black", markersize=9,
               label="sample n misses a label (listed below)"),
    ]
    where = f"marks at the {judged.name}"
    if tools is not None:
        handles.append(Line2D([], [], color="gray", linestyle="--", label="from the tool above it"))
    if judged.objects:
        handles.append(Line2D([], [], marker="+", linestyle="", color="black", markersize=9, markeredgewidth=1.6,
                              label="centre of " + ", ".join(name.replace("_", " ") for name in judged.objects)))
    legend = ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.01), fontsize=LEGEND_FONT, frameon=False,
                       ncol=2, columnspacing=1.0, handletextpad=0.3, borderaxespad=0.2, title=where, title_fontsize=LEGEND_FONT)
    legend._legend_box.align = "left"
    fig.text(0.015, 0.012, textwrap.fill(_verdict_text(verdicts), 85, max_lines=3, placeholder=" ..."),
             fontsize=LEGEND_FONT, va="bottom", ha="left", color="black")


def _effort_axis(sub, values: np.ndarray, limit: float) -> bool:
    """Scale an effort plot to its own trace; draw the +-limit lines only where they are within reach
    (LIMIT_REACH times the trace's largest |value|), else name the limit in a corner. True if drawn."""
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
    peak = max(abs(lo), abs(hi), 1e-6)
    shown = limit <= LIMIT_REACH * peak
    if shown:
        for sign in (1, -1):
            sub.axhline(sign * limit, color="tab:red", linewidth=0.8, linestyle="--")
        lo, hi = min(lo, -limit), max(hi, limit)
    pad = 0.08 * max(hi - lo, 1e-3)
    sub.set_ylim(lo - pad, hi + pad)
    if not shown:
        sub.text(0.97, 0.03, f"limit ±{limit:g}", transform=sub.transAxes, fontsize=7, ha="right", va="bottom", color="tab:red",
                 bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1.0})
    return shown


def plot_demonstration(
    image: np.ndarray,
    joint_positions: np.ndarray,
    joint_efforts: np.ndarray,
    length: int,
    title: str = "",
    out_path: str | Path = "demo.png",
    figsize: tuple[float, float] = (16.0, 6.0),
    dpi: int = 100,
    arm: PR2Arm | None = None,
    camera: Kinect2Camera | None = None,
    effort_limits: np.ndarray | None = None,
) -> Path:
    """Save a PNG of one demonstration: see :func:`plot_trajectories` (one trajectory).

    The effort plots are scaled to the demonstration's own efforts; each joint's effort limit (N m),
    by default the URDF's (``arm.effort_limits``), is drawn dashed red at +-limit where it is within
    reach of the trace and named in the plot's corner where it is not. Pass ``effort_limits`` (7,) to
    use a dataset's ``robot.json``.
    """
    positions = np.asarray(joint_positions, dtype=np.float64)
    efforts = np.asarray(joint_efforts, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] != N_JOINTS or efforts.shape != positions.shape:
        raise ValueError(f"joint arrays must both be (T, {N_JOINTS}), got {positions.shape} and {efforts.shape}")
    arm = arm or PR2Arm()
    limits = arm.effort_limits.numpy() if effort_limits is None else np.asarray(effort_limits, dtype=np.float64)
    if limits.shape != (N_JOINTS,):
        raise ValueError(f"effort_limits must be ({N_JOINTS},), got {limits.shape}")
    return plot_trajectories(image, positions[None], efforts[None], [length], title, out_path, figsize, dpi, arm, camera,
                             effort_limits=limits)


def plot_trajectories(
    image: np.ndarray,
    joint_positions: np.ndarray,
    joint_efforts: np.ndarray,
    lengths: list[int] | None = None,
    title: str = "",
    out_path: str | Path = "trajectories.png",
    figsize: tuple[float, float] = (16.0, 6.0),
    dpi: int = 100,
    arm: PR2Arm | None = None,
    camera: Kinect2Camera | None = None,
    *,
    effort_limits: np.ndarray | None = None,
    verdicts: list[tuple[bool, str]] | None = None,
    judged: JudgedPoints | None = None,
) -> Path:
    """Save a PNG: scene image with the projected tool paths, then joint positions and efforts.

    Args:
        image: (H, W, 3) uint8 RGB first frame.
        joint_positions: (N, T, 7) rad, one row per trajectory.
        joint_efforts: (N, T, 7) N m.
        lengths: true length of each trajectory (None: all T); only the first ``length`` steps are
            drawn on the image, and the joint plots show the padding dotted.
        title: figure title.
        out_path: PNG to write (atomically: a failure leaves no partial file).
        figsize: inches.
        dpi: pixels per inch of the saved PNG.
        arm: kinematics for the tool path; the default PR2 right arm if None.
        camera: the camera the image was taken with; the default Kinect2 pose if None.
        effort_limits: (7,) N m; the effort plots show +-limit (:func:`_effort_axis`). None: the
            effort plots are scaled to the traces and no limit is shown.
        verdicts: per trajectory, (does the heuristic judge it to match the specification, a short
            note of the missed labels such as "speed=slow"); each trajectory is numbered from 1 at
            its judged point, a green circle (met) or a red cross (missed), with a legend and the
            list of misses under the image.
        judged: where the marks go and what the point is (:class:`JudgedPoints`); None: each
            trajectory's lowest tool point (the dabbing heuristic's dab).

    Returns:
        The PNG path.
    """
    fig = trajectories_figure(image, joint_positions, joint_efforts, lengths, title, figsize, dpi, arm, camera,
                              effort_limits=effort_limits, verdicts=verdicts, judged=judged)
    out = Path(out_path)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return out


def trajectories_figure(
    image: np.ndarray,
    joint_positions: np.ndarray,
    joint_efforts: np.ndarray,
    lengths: list[int] | None = None,
    title: str = "",
    figsize: tuple[float, float] = (16.0, 6.0),
    dpi: int = 100,
    arm: PR2Arm | None = None,
    camera: Kinect2Camera | None = None,
    *,
    effort_limits: np.ndarray | None = None,
    verdicts: list[tuple[bool, str]] | None = None,
    judged: JudgedPoints | None = None,
) -> Figure:
    """The figure :func:`plot_trajectories` saves (same arguments, less ``out_path``)."""
    image = np.asarray(image)
    positions = np.asarray(joint_positions, dtype=np.float64)  # (N, T, J)
    efforts = np.asarray(joint_efforts, dtype=np.float64)  # (N, T, J)
    if positions.ndim != 3 or positions.shape[2] != N_JOINTS or efforts.shape != positions.shape:
        raise ValueError(f"joint arrays must both be (N, T, {N_JOINTS}), got {positions.shape} and {efforts.shape}")
    n, steps_total = positions.shape[:2]
    lengths = [steps_total] * n if lengths is None else [max(1, min(int(k), steps_total)) for k in lengths]
    camera = camera or Kinect2Camera(width=image.shape[1], height=image.shape[0])
    if verdicts is not None and len(verdicts) != n:
        raise ValueError(f"{len(verdicts)} verdicts for {n} trajectories")
    if judged is not None and np.asarray(judged.points).shape != (n, 2):
        raise ValueError(f"judged points must be ({n}, 2), got {np.asarray(judged.points).shape}")

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    # the image (and its colour bar) on the left, a 2 x 7 grid of joint plots on the right; with
    # verdicts the image leaves room below it for their legend and the list of misses
    bottom = 0.27 if verdicts is not None else 0.1
    ax = fig.add_axes((0.02, bottom, 0.245, 0.86 - bottom), anchor="NW")  # with its colour bar and label: to x = 0.33
    grid = GridSpec(2, N_JOINTS, figure=fig, wspace=0.55, hspace=0.35, left=0.36, right=0.99, top=0.86, bottom=0.1)
    h, w = image.shape[:2]
    ax.imshow(image, interpolation="nearest", extent=(-0.5, w - 0.5, h - 0.5, -0.5))  # pixel centres at integers
    vmax = max(max(lengths) - 1, 1)
    for k in range(n):
        uv = project_tool_path(positions[k, : lengths[k]], arm, camera)  # (L, 2)
        ax.plot(uv[:, 0], uv[:, 1], color="white", linewidth=0.6, alpha=0.6)
        points = ax.scatter(uv[:, 0], uv[:, 1], c=np.arange(lengths[k]), cmap=TIME_CMAP, s=9 if n == 1 else 4, vmin=0, vmax=vmax)
    if verdicts is not None:
        judged = judged or JudgedPoints(lowest_tool_points(positions, lengths, arm, camera))
        _mark_verdicts(fig, ax, verdicts, judged)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    what = "tool path" if n == 1 else f"{n} tool paths"
    ax.set_title(f"{what}, steps 0..{vmax} (cyan -> magenta)", fontsize=10)
    bar = fig.colorbar(points, cax=ax.inset_axes((1.03, 0.0, 0.05, 1.0)))  # beside the image, whatever its size
    bar.set_label("time step", fontsize=8)
    bar.ax.tick_params(labelsize=7)

    t = np.arange(steps_total)
    alpha = 1.0 if n == 1 else max(0.25, 1.0 / np.sqrt(n))
    drawn: list[bool] = []
    for row, (values, unit) in enumerate(((positions, "rad"), (efforts, "N m"))):
        for j, name in enumerate(JOINT_NAMES):
            sub = fig.add_subplot(grid[row, j])
            for k, length in enumerate(lengths):
                sub.plot(t[:length], values[k, :length, j], color="tab:blue", linewidth=1.0, alpha=alpha)
                if length < steps_total:
                    sub.plot(t[length - 1 :], values[k, length - 1 :, j], color="tab:gray", linewidth=1.0, linestyle=":")
            if row == 1 and effort_limits is not None:
                drawn.append(_effort_axis(sub, values[:, :, j], float(effort_limits[j])))
            sub.set_title(short_joint_name(name), fontsize=8)
            sub.tick_params(labelsize=7)
            if j == 0:
                first = sub
                first.set_ylabel(f"{'position' if row == 0 else 'effort'} ({unit})", fontsize=8)
            if row == 1:
                sub.set_xlabel("step", fontsize=7)
    if any(drawn):  # the effort row's first label names the dashed lines where any plot has them
        first.set_ylabel("effort (N m)\n(dashed: ±limit)", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=12)
    return fig
