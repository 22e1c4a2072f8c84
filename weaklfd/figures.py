"""The study's figures (matplotlib, Agg, no pyplot state), all written atomically as PNG.

- ``composition_chart``: accuracy of every label composition per variant (the paper's figure), the
  demonstrators' share of each marked where the study has it;
- ``single_label_chart``: single-label accuracy per variant, the paper's Tables 1-2 and the demonstrators'
  share marked beside;
- ``traversal_figure``: one aligned latent axis swept over [-2, 2] on test scenes: the projected tool
  paths and the shoulder-lift and upper-arm-roll efforts (the paper's pouring interpolation figure);
- ``label_gaussians_figure``: the fitted label Gaussians along each group's axis.
"""

from __future__ import annotations

from io import BytesIO
from pathlib import Path

import numpy as np
import torch
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from weaklfd.conditioning import draws_note
from weaklfd.evaluation import held_out_scenes, load_demos, write_atomic
from weaklfd.plots import TIME_CMAP, project_tool_path
from weaklfd.pretrained import load_model
from weaklfd.provenance import PAPER_NAMES
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import task_schema

SHOULDER_LIFT, UPPER_ARM_ROLL = 1, 2  # the effort channels the dabbing heuristics read
TRAVERSAL_RANGE = (-2.0, 2.0)  # the paper's interpolation range of c_0 (pouring figure)
VALUE_CMAP = "viridis"


PALETTE_COLORS = 256  # figures are stored as palette PNGs: the scene photographs made RGB traversals ~0.5 MB


def _save(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Render to a 256-colour palette PNG (fast octree; a fifth of the RGB size, indistinguishable here)."""
    buffer = BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    buffer.seek(0)
    image = Image.open(buffer).convert("RGB").quantize(PALETTE_COLORS, method=Image.Quantize.FASTOCTREE)
    return write_atomic(Path(path), lambda tmp: image.save(tmp, format="png", optimize=True))


def _new(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def _accuracy_error_bars(mean, std) -> list[np.ndarray]:
    """Lower and upper std bars of accuracies, clipped to [0, 1]: an accuracy cannot leave it."""
    mean, std = np.asarray(mean, dtype=float), np.asarray(std, dtype=float)
    return [np.minimum(std, mean), np.minimum(std, 1.0 - mean)]


def _names(variants):
    return [PAPER_NAMES.get(v, v) for v in variants]


def _shares(entries: dict, names: list[str]) -> np.ndarray | None:
    """The demonstrators' share of each name (NaN where unknown); None where the entries carry none (older runs)."""
    shares = np.array([np.nan if entries[n].get("demonstrators") is None else entries[n]["demonstrators"] for n in names], dtype=float)
    return None if np.isnan(shares).all() else shares


def _seeds(summary: dict) -> str:
    """``seeds [0, 1, 2]``, or a pointer to the tables where not every variant has every seed."""
    full = all(sorted(s for s in (p.get("seeds") or summary["seeds"]) if s is not None) == summary["seeds"]
               for p in summary["variants"].values())
    return f"seeds {summary['seeds']}" if full else f"seeds up to {summary['seeds']} (each variant's: tables.md)"


def composition_chart(summary: dict, path: str | Path) -> Path:
    """Grouped bars: one group per composition, one bar per variant, std over scenes and seeds."""
    variants = list(summary["variants"])
    combos = list(summary["variants"][variants[0]]["composition"])
    fig = _new((max(8.0, 1.3 * len(combos) + 2), 4.2))
    fig.set_layout_engine("constrained")  # the legend below the axes without a band of empty space
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / len(variants)
    colors = colormaps["tab10"]
    for k, (v, name) in enumerate(zip(variants, _names(variants))):
        comp = summary["variants"][v]["composition"]
        mean = [comp[c]["acc_mean"] for c in combos]
        std = [comp[c]["acc_std"] for c in combos]
        x = np.arange(len(combos)) + (k - (len(variants) - 1) / 2) * width
        ax.bar(x, mean, width, yerr=_accuracy_error_bars(mean, std), capsize=2, label=name, color=colors(k), error_kw={"elinewidth": 0.7})
    shares = _shares(summary["variants"][variants[0]]["composition"], combos)
    if shares is not None:  # the same reference for every variant
        ax.hlines(shares, np.arange(len(combos)) - 0.42, np.arange(len(combos)) + 0.42, color="black", linewidth=1.2, label="demonstrators")
    chance = 1.0 / len(combos)
    ax.axhline(chance, color="gray", linestyle=":", linewidth=1)
    ax.text(len(combos) - 0.5, chance + 0.01, "chance", color="gray", fontsize=7, ha="right")
    ax.set_xticks(np.arange(len(combos)), combos, rotation=20, fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("accuracy (all composed labels match)")
    groups = " x ".join(summary["composition_groups"])
    ax.set_title(f"{summary['task']} (simulated): compositions of {groups}, {summary['epochs']} epochs, {_seeds(summary)}"
                 f"{draws_note(summary, sampler=True)}", fontsize=10)
    fig.legend(fontsize=7, ncol=len(variants), loc="outside lower center", frameon=False)
    return _save(fig, path)


def single_label_chart(summary: dict, path: str | Path) -> Path:
    """One panel per variant: our accuracy per label (bars, std), the paper's as black ticks."""
    variants = list(summary["variants"])
    paper = (summary.get("paper") or {}).get("single", {})
    labels = list(summary["variants"][variants[0]]["single"])
    cols = min(3, len(variants))
    rows = int(np.ceil(len(variants) / cols))
    fig = _new((max(7.0, 4.6 * cols), 2.9 * rows + 0.4))
    fig.set_layout_engine("constrained")  # one variant or six: titles and tick labels inside the canvas
    for k, (v, name) in enumerate(zip(variants, _names(variants))):
        ax = fig.add_subplot(rows, cols, k + 1)
        single = summary["variants"][v]["single"]
        x = np.arange(len(labels))
        mean, std = [single[l]["acc_mean"] for l in labels], [single[l]["acc_std"] for l in labels]
        ax.bar(x, mean, yerr=_accuracy_error_bars(mean, std),
               color="tab:blue", capsize=2, error_kw={"elinewidth": 0.7}, label="ours (simulated)")
        if v in paper:
            ax.scatter(x, [paper[v][l]["acc_mean"] for l in labels], marker="_", s=200, color="black", label="paper")
        shares = _shares(single, labels)
        if shares is not None:
            ax.scatter(x, shares, marker="_", s=200, color="tab:orange", label="demonstrators")
        ax.set_xticks(x, labels, rotation=45, fontsize=7)
        ax.set_ylim(0, 1.05)
        ax.set_title(name, fontsize=9)
        ax.tick_params(axis="y", labelsize=7)
        if k == 0:
            ax.legend(fontsize=6, loc="lower left")
    fig.suptitle(f"{summary['task']} (simulated): single-label accuracy, mean and std over test scenes and seeds"
                 f"{draws_note(summary)}", fontsize=10)
    return _save(fig, path)


@torch.no_grad()
def traversal_figure(module, scenes: list, group: int, path: str | Path, steps: int = 5, arm: PR2Arm | None = None, title: str = "") -> Path:
    """Sweep group ``group``'s latent axis over [-2, 2] (other axes 0) on each scene.

    Rows: scenes. Columns: the tool path projected on the scene for each value (time cyan ->
    magenta), then the shoulder-lift and upper-arm-roll efforts of every value (coloured by value).

    Args:
        module: a trained :class:`~weaklfd.model.WeakLabelNet`.
        scenes: ``weaklfd.evaluation.Scene`` objects.
        group: index of the concept group whose axis is swept.
        path: PNG to write.
        steps: values in the range.
        arm: kinematics for the tool path.
        title: figure title prefix.
    """
    arm = arm or PR2Arm()
    schema = module.schema
    axis = int(module.config.group_axes[group])
    values = np.linspace(*TRAVERSAL_RANGE, steps)
    fig = _new((2.0 * steps + 6.0, 2.3 * len(scenes) + 0.6))
    grid = fig.add_gridspec(len(scenes), steps + 2, width_ratios=[1] * steps + [1.5, 1.5], wspace=0.3, hspace=0.35)
    value_colors = colormaps[VALUE_CMAP](np.linspace(0, 1, steps))
    for row, scene in enumerate(scenes):
        c = torch.zeros(steps, module.config.latent_dim, dtype=module.channel_min.dtype)
        c[:, axis] = torch.as_tensor(values, dtype=c.dtype)
        i = module.image_encoder(scene.image[None].to(c.dtype)).expand(steps, -1)
        positions, efforts = module.denormalize(module.decode(c, i))
        image = scene.raw_image
        camera = Kinect2Camera(width=image.shape[1], height=image.shape[0])
        h, w = image.shape[:2]
        for k in range(steps):
            ax = fig.add_subplot(grid[row, k])
            ax.imshow(image, extent=(-0.5, w - 0.5, h - 0.5, -0.5))
            uv = project_tool_path(positions[k].numpy(), arm, camera)
            ax.plot(uv[:, 0], uv[:, 1], color="white", linewidth=0.5, alpha=0.6)
            ax.scatter(uv[:, 0], uv[:, 1], c=np.arange(len(uv)), cmap=TIME_CMAP, s=3)
            ax.set_xlim(-0.5, w - 0.5)
            ax.set_ylim(h - 0.5, -0.5)
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(f"c{axis} = {values[k]:+.1f}", fontsize=9)
            if k == 0:
                ax.set_ylabel(f"scene {scene.scene_id}", fontsize=8)
        for col, (joint, name) in enumerate(((SHOULDER_LIFT, "shoulder lift"), (UPPER_ARM_ROLL, "upper arm roll"))):
            ax = fig.add_subplot(grid[row, steps + col])
            for k in range(steps):
                ax.plot(efforts[k, :, joint].numpy(), color=value_colors[k], linewidth=1.0, label=f"{values[k]:+.1f}")
            ax.tick_params(labelsize=6)
            ax.set_title(f"{name} effort (N m)", fontsize=8)
            if row == len(scenes) - 1:
                ax.set_xlabel("step", fontsize=7)
            if row == 0 and col == 1:
                ax.legend(fontsize=5, title=f"c{axis}", title_fontsize=6, loc="best")
    name = schema.groups[group].name
    fig.suptitle(f"{title}traversal of c{axis} (group {name}: {' / '.join(schema.groups[group].labels)}), other axes 0", fontsize=10)
    fig.subplots_adjust(left=0.03, right=0.99, top=0.9, bottom=0.08)
    return _save(fig, path)


def label_gaussians_figure(module, path: str | Path, title: str = "") -> Path:
    """The 1-D marginal of every label Gaussian along its group's axis, one panel per group."""
    g = module.label_gaussians
    schema = module.schema
    fig = _new((3.0 * len(schema.groups), 2.6))
    separation = g.separation()
    for j, group in enumerate(schema.groups):
        ax = fig.add_subplot(1, len(schema.groups), j + 1)
        a = g.group_axes[j]
        mus = g.means[j, : len(group.labels), a].double()
        sds = g.covariances[j, : len(group.labels), a, a].double().sqrt()
        lo, hi = float((mus - 4 * sds).min()), float((mus + 4 * sds).max())
        x = np.linspace(min(lo, -3.0), max(hi, 3.0), 400)
        for l, word in enumerate(group.labels):
            mu, sd = float(mus[l]), float(sds[l])
            ax.plot(x, np.exp(-0.5 * ((x - mu) / sd) ** 2) / (sd * np.sqrt(2 * np.pi)), label=f"{word} ({mu:+.2f}, {sd:.2f})")
        ax.set_title(f"{group.name}: c{a}, d' = {float(separation[j]):.1f}", fontsize=9)
        ax.set_xlabel(f"c{a}", fontsize=8)
        ax.tick_params(labelsize=6)
        ax.legend(fontsize=6, loc="upper left")
    fig.suptitle(f"{title}label Gaussians N(mu, sigma) along each group's axis", fontsize=10)
    fig.subplots_adjust(left=0.04, right=0.99, top=0.8, bottom=0.18, wspace=0.3)
    return _save(fig, path)


def model_figures(ckpt: str | Path, data: str | Path, out_dir: str | Path, seed: int = 0, prefix: str = "", title: str = "") -> list[Path]:
    """The traversal of every aligned axis (2 test scenes; pouring's c0 on all 4) and the label
    Gaussians of one checkpoint, into ``out_dir``."""
    module = load_model(ckpt).net
    schema = module.schema
    demos = load_demos(data, schema, "test", module.channel_min, module.channel_max)
    scenes = held_out_scenes(demos, schema)
    out_dir = Path(out_dir)
    arm = PR2Arm()
    paths = []
    for j, group in enumerate(schema.groups):
        shown = scenes if (schema.task == "pouring" and j == 0) else scenes[:2]  # the paper's c0 figure: 4 scenes
        paths.append(traversal_figure(module, shown, j, out_dir / f"{prefix}traversal_{group.name}.png", arm=arm, title=title))
    paths.append(label_gaussians_figure(module, out_dir / f"{prefix}label_gaussians.png", title=title))
    return paths


def study_figures(task: str, summary: dict, runs_by_variant: dict, data: str | Path, out_dir: str | Path) -> list[Path]:
    """The study's charts, and each variant's traversals and label Gaussians (its first seed that has a
    checkpoint: a recorded run of a fresh clone has none)."""
    out_dir = Path(out_dir)
    paths = [composition_chart(summary, out_dir / "composition.png"), single_label_chart(summary, out_dir / "single_labels.png")]
    for variant, runs in runs_by_variant.items():
        runs = [r for r in runs if r.last_ckpt.is_file()]
        if runs:
            run = min(runs, key=lambda r: r.seed)
            paths += model_figures(run.last_ckpt, data, out_dir, prefix=f"{variant}_", title=f"{PAPER_NAMES.get(variant, variant)} seed {run.seed}: ")
        else:  # a recorded run: the figures drawn when it was trained stay, and are listed
            names = [f"{variant}_traversal_{g.name}.png" for g in task_schema(task).groups] + [f"{variant}_label_gaussians.png"]
            paths += [out_dir / name for name in names if (out_dir / name).is_file()]
    return paths
