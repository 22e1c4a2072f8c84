"""The study's summary: runs pooled per variant, the paper's numbers beside ours, findings, figures.

Pooling: a variant's accuracy mean and std are over every (seed, test scene) pair of its runs (the
paper: over the 5 test images of one training); its landmark MAE is the mean over all misclassified
trajectories of all runs; a disentanglement score's mean and std are over the seeds.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path

import numpy as np

from weaklfd.conditioning import PAPER_DRAWS, SAMPLERS, changed_draws
from weaklfd.evaluation import read_metrics, write_atomic, write_json
from weaklfd.figures import study_figures
from weaklfd.provenance import PAPER_NAMES, VARIANTS
from weaklfd.schema import task_schema

DIS_KEYS = ("mig", "sap", "dci_disentanglement", "dci_completeness", "dci_informativeness")
FAMILIES = ("vae", "aae", "gs")
CHANCE = 0.5  # a binary label's accuracy by chance


def paper_results() -> dict:
    """The paper's Tables 1 and 2 (dabbing), kept as package data with their source."""
    return json.loads(resources.files("weaklfd").joinpath("data/paper_results.json").read_text())


def _mean_std(values: list[float]) -> dict:
    arr = np.asarray([v for v in values if v is not None], dtype=np.float64)
    if arr.size == 0:
        return {"mean": None, "std": None}
    return {"mean": float(arr.mean()), "std": float(arr.std())}


def _pool_accuracy(entries: list[dict]) -> dict:
    per_scene = [a for e in entries for a in e["acc_per_scene"]]
    arr = np.asarray(per_scene, dtype=np.float64)
    return {"acc_mean": float(arr.mean()), "acc_std": float(arr.std()), "n": len(per_scene)}


def pool_runs(metrics: list[dict]) -> dict:
    """One variant's runs (metrics.json dicts) -> pooled single, composition, disentanglement."""
    single = {}
    for label in metrics[0]["single"]:
        entries = [m["single"][label] for m in metrics]
        pooled = _pool_accuracy(entries)
        counted = [(e["mae"], e.get("misclassified", 0)) for e in entries if e["mae"] is not None]
        weight = sum(c for _, c in counted)
        pooled["mae"] = sum(v * c for v, c in counted) / weight if weight else None
        single[label] = pooled
    composition = {name: _pool_accuracy([m["composition"][name] for m in metrics]) for name in metrics[0]["composition"]}
    by_sampler = {}
    if all("composition_by_sampler" in m for m in metrics):  # metrics.json of older evaluations lack it
        for sampler in metrics[0]["composition_by_sampler"]:
            if not all(sampler in m["composition_by_sampler"] for m in metrics):  # mixture: runs saved without codes
                continue
            runs = [m["composition_by_sampler"][sampler] for m in metrics]
            by_sampler[sampler] = {name: _pool_accuracy([r[name] for r in runs]) for name in runs[0]}
    single_by_sampler = {  # single labels drawn by the mixture sampler, where every run has them
        sampler: {label: _pool_accuracy([m["single_by_sampler"][sampler][label] for m in metrics]) for label in entries}
        for sampler, entries in (metrics[0].get("single_by_sampler") or {}).items()
        if all(sampler in (m.get("single_by_sampler") or {}) for m in metrics)
    }
    following = None
    if all("scene_following" in m for m in metrics):
        following = {k: _mean_std([m["scene_following"][k] for m in metrics]) for k in ("corr", "offset_error")}
        following["image_code_std"] = _mean_std([m.get("image_code_std") for m in metrics])
    dis = {k: _mean_std([m["disentanglement"][k] for m in metrics]) for k in DIS_KEYS}
    groups = metrics[0]["disentanglement"]["axis_purity"]
    dis["axis_purity"] = {g: _mean_std([m["disentanglement"]["axis_purity"][g] for m in metrics]) for g in groups}
    return {
        "runs": len(metrics),
        "seeds": [m.get("train_seed") for m in metrics],
        "single": single,
        "composition": composition,
        "composition_by_sampler": by_sampler,
        "single_by_sampler": single_by_sampler,
        "scene_following": following,
        "disentanglement": dis,
        "reconstruction_mse": _mean_std([m["reconstruction_mse"] for m in metrics]),
    }


# ------------------------------------------------------------------------------- tables.md
def _f(value, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _acc(entry: dict | None) -> str:
    if not entry or entry.get("acc_mean") is None:
        return "-"
    return f"{entry['acc_mean']:.2f} ({entry['acc_std']:.2f})"


def _label_table(task: str, variants: dict, paper: dict | None, labels: list[str], with_mae: bool) -> list[str]:
    head = ["Model"]
    for label in labels:
        head += [f"`{label}` ours", "paper"] if paper else [f"`{label}`"]
        if with_mae:
            head += ["MAE ours", "paper"] if paper else ["MAE"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v, pooled in variants.items():
        row = [PAPER_NAME(v)]
        for label in labels:
            ours, theirs = pooled["single"][label], (paper or {}).get(v, {}).get(label)
            row.append(_acc(ours))
            if paper:
                row.append(_acc(theirs))
            if with_mae:
                row.append(_f(ours["mae"], 3))
                if paper:
                    row.append(_f((theirs or {}).get("mae"), 3))
        lines.append("| " + " | ".join(row) + " |")
    return lines


def PAPER_NAME(variant: str) -> str:  # noqa: N802 - reads as the paper's name of a variant

    return PAPER_NAMES.get(variant, variant)


def findings(task: str, variants: dict, paper: dict | None) -> list[str]:
    """Short statements generated from the numbers: weak vs unlabelled per label, mode collapse,
    which variants compose, disentanglement."""
    schema = task_schema(task)
    out = []
    for family in FAMILIES:
        weak, plain = variants.get(family + "_weak"), variants.get(family)
        if not weak or not plain:
            continue
        diffs = {l: weak["single"][l]["acc_mean"] - plain["single"][l]["acc_mean"] for l in schema.labels}
        better = [l for l, d in diffs.items() if d > 0.02]
        worse = [l for l, d in diffs.items() if d < -0.02]
        line = (f"- {PAPER_NAME(family + '_weak')} vs {PAPER_NAME(family)}: weak labels raise the accuracy on "
                f"{len(better)} of {len(schema.labels)} labels ({', '.join(better) or 'none'}), lower it on "
                f"{len(worse)} ({', '.join(worse) or 'none'}); the rest within 0.02.")
        if paper and family in paper and family + "_weak" in paper:
            p = {l: paper[family + "_weak"][l]["acc_mean"] - paper[family][l]["acc_mean"] for l in schema.labels}
            agree = sum(np.sign(round(diffs[l], 2)) == np.sign(round(p[l], 2)) for l in schema.labels)
            line += f" Paper: raised on {sum(d > 0.02 for d in p.values())}, lowered on {sum(d < -0.02 for d in p.values())}; the direction agrees on {agree} of {len(schema.labels)} labels."
        out.append(line)
    collapsed = [(v, l, p["single"][l]["acc_mean"]) for v, p in variants.items() for l in schema.labels if p["single"][l]["acc_mean"] < CHANCE]
    if collapsed:
        out.append("- Below chance (partial mode collapse, as the paper's VAE on `soft`): "
                   + ", ".join(f"{PAPER_NAME(v)} `{l}` {a:.2f}" for v, l, a in collapsed) + ".")
    else:
        out.append("- No variant is below chance on any single label.")
    combos = {v: [c["acc_mean"] for c in p["composition"].values()] for v, p in variants.items()}
    chance = 1 / len(next(iter(combos.values()))) if combos else 0
    ranked = sorted(combos, key=lambda v: -np.mean(combos[v]))
    out.append("- Compositions (mean over the combinations; chance for three binary labels 0.125): "
               + ", ".join(f"{PAPER_NAME(v)} {np.mean(combos[v]):.2f} (worst {min(combos[v]):.2f})" for v in ranked) + ".")
    reliable = [PAPER_NAME(v) for v in ranked if min(combos[v]) >= 0.5]
    out.append(f"- Compose reliably (every combination >= 0.5): {', '.join(reliable) or 'none'}. "
               "Paper: VAE-weak and AAE-weak best, GS-weak behind them, the unlabelled variants unreliable.")
    if chance and all(np.mean(c) < 2 * chance for c in combos.values()):
        out.append("- No variant composes much above chance.")
    mig = {v: p["disentanglement"]["mig"]["mean"] for v, p in variants.items() if p["disentanglement"]["mig"]["mean"] is not None}
    if mig:
        best = max(mig, key=mig.get)
        out.append(f"- Disentanglement against the true labels: highest MIG {PAPER_NAME(best)} {mig[best]:.2f}; "
                   + ", ".join(f"{PAPER_NAME(v)} {m:.2f}" for v, m in sorted(mig.items(), key=lambda kv: -kv[1])) + ".")
    return out


def tables_markdown(task: str, summary: dict, commands: list[str]) -> str:
    schema = task_schema(task)
    variants = summary["variants"]
    paper = summary.get("paper", {}).get("single") if task == "dabbing" else None
    spatial = [l for g in schema.groups if g.modality == "spatial" for l in g.labels]
    other = [l for g in schema.groups if g.modality != "spatial" for l in g.labels]
    lines = [
        f"# {task}: the paper's study on SIMULATED data",
        "",
        f"Generated by `weaklfd reproduce` on {summary['written']}. The demonstrations are **simulated** (a simulator on the real "
        "PR2 kinematics), not the paper's recordings, so the paper's numbers are a reference, not a target.",
        "",
        f"Settings: {summary['epochs']} epochs, seeds {summary['seeds']}, {summary['num']} samples per test scene and label, "
        f"{summary['scenes']} test scenes"
        + ("" if summary.get("spread", 1.0) == 1.0 else f", latent draws at spread {summary['spread']:g} (1: the paper's sampling)")
        + ("" if summary.get("emphasis", 1.0) == 1.0 else f", labels drawn at emphasis {summary['emphasis']:g} along their axes (1: the paper's sampling)")
        + ". Accuracy: mean (std) over test scenes and seeds; MAE: landmark error of the "
        "misclassified trajectories in normalised image coordinates (u / width, v / height).",
        "",
        "Regenerate:",
        "",
        "```",
        *commands,
        "```",
        "",
        f"## Table 1: spatial labels{' (ours | paper, Table 1)' if paper else ''}",
        "",
        *_label_table(task, variants, paper, spatial, with_mae=True),
        "",
        f"## Table 2: {'effort' if task == 'dabbing' else 'manner'} labels{' (ours | paper, Table 2)' if paper else ''}",
        "",
        *_label_table(task, variants, paper, other, with_mae=False),
        "",
        f"## Compositions ({' x '.join(summary['composition_groups'])}): share of trajectories whose composed labels all match",
        "",
        "The paper shows these as a figure without numbers ([figures/composition.png](figures/composition.png)).",
        "",
    ]
    names = list(next(iter(variants.values()))["composition"])
    lines += ["| combination | " + " | ".join(PAPER_NAME(v) for v in variants) + " |", "|" + "---|" * (len(variants) + 1)]
    for name in names:
        lines.append(f"| {name} | " + " | ".join(_acc(p["composition"][name]) for p in variants.values()) + " |")
    present = {s for p in variants.values() for s in p.get("composition_by_sampler", {})}
    samplers = [s for s in SAMPLERS if s in present]
    if samplers:
        lines += [
            "",
            "### Compositions by sampler: mean (min) over the combinations",
            "",
            "`paper` is Algorithm 2 (the specified axes from their labels' Gaussians, the others from the prior); "
            "`conditional` draws the others from the aggregate posterior given the specified axes; `product` samples the "
            "product of the labels' Gaussians; `mixture` the product of the labels' mixtures over their training "
            "demonstrations' codes (`weaklfd.label_mixtures`; runs saved before it have `-`).",
            "",
            "| Model | " + " | ".join(samplers) + " |",
            "|" + "---|" * (len(samplers) + 1),
        ]
        for v, p in variants.items():
            cells = []
            for sampler in samplers:
                accs = [e["acc_mean"] for e in p.get("composition_by_sampler", {}).get(sampler, {}).values()]
                cells.append(f"{np.mean(accs):.2f} ({min(accs):.2f})" if accs else "-")
            lines.append(f"| {PAPER_NAME(v)} | " + " | ".join(cells) + " |")
    if any(p.get("single_by_sampler") for p in variants.values()):
        lines += ["", "### Single labels by sampler: mean (min) over the labels", "",
                  "Algorithm 1 draws every axis from the label's Gaussian; `mixture` draws around a demonstration of the label.", "",
                  "| Model | Algorithm 1 | mixture |", "|---|---|---|"]
        for v, p in variants.items():
            cells = []
            for entries in (p["single"], (p.get("single_by_sampler") or {}).get("mixture", {})):
                accs = [e["acc_mean"] for e in entries.values()]
                cells.append(f"{np.mean(accs):.2f} ({min(accs):.2f})" if accs else "-")
            lines.append(f"| {PAPER_NAME(v)} | " + " | ".join(cells) + " |")
    if any(p.get("scene_following") for p in variants.values()):
        lines += [
            "",
            "## Scene following (held-out scenes)",
            "",
            "For each spatial label, the same latent draws in every test scene: the correlation of the generated point "
            "with the object's pixel position (mean of u and v; 0 when the model ignores the scene), the error of its offset "
            "from the object against the label's demonstrated offset (normalised image coordinates), and the image code's "
            "std over the training scenes (~0: a constant code). Mean (std) over seeds.",
            "",
            "| Model | correlation | offset error | image-code std |",
            "|---|---|---|---|",
        ]
        for v, p in variants.items():
            f = p.get("scene_following")
            if f:
                cells = [f"{_f(f[k]['mean'], d)} ({_f(f[k]['std'], d)})" for k, d in (("corr", 2), ("offset_error", 3), ("image_code_std", 3))]
                lines.append(f"| {PAPER_NAME(v)} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Disentanglement against the simulator's ground truth (not measurable in the paper)",
        "",
        "Posterior-mean codes of the held-out demonstrations against the true label of every concept group "
        "(`sim_label_*`). MIG (20-bin histograms), SAP (one-axis linear SVMs) and DCI (gradient-boosted trees, fitted on the "
        "train demonstrations) as in disentanglement_lib; axis purity: the share of the aligned axis' mutual information that "
        "is about its own group, each MI corrected for chance, on the codes of all demonstrations (1 pure, 1/G as "
        "informative about every group). Mean (std) over seeds.",
        "",
    ]
    groups = [g.name for g in schema.groups]
    head = ["Model", "MIG", "SAP", "DCI dis.", "DCI compl.", "DCI inform.", *[f"purity {g}" for g in groups], "recon. MSE"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v, p in variants.items():
        d = p["disentanglement"]
        cells = [f"{_f(d[k]['mean'])} ({_f(d[k]['std'])})" for k in DIS_KEYS]
        cells += [_f(d["axis_purity"][g]["mean"]) for g in groups]
        cells.append(_f(p["reconstruction_mse"]["mean"], 4))
        lines.append(f"| {PAPER_NAME(v)} | " + " | ".join(cells) + " |")
    lines += ["", "## Findings (generated from the numbers above)", "", *findings(task, variants, paper), ""]
    figures = summary.get("figures") or []
    if figures:
        lines += ["## Figures", ""] + [f"- [{Path(f).name}](figures/{Path(f).name})" for f in figures] + [""]
    return "\n".join(lines)


def write_study(
    task: str,
    out: str | Path,
    runs: list,
    epochs: int,
    num: int,
    data: str | Path = "weak-label-lfd",
    figures: bool = True,
    report: Callable[[str], None] = print,
    recipes_dir: str | Path | None = None,
) -> dict:
    """Pool the finished runs' metrics, write ``out/metrics.json``, ``out/tables.md`` and ``out/figures``."""
    out = Path(out)
    per_variant: dict[str, list[dict]] = {}
    paths: dict[str, dict[str, str]] = {}
    for run in runs:
        m = read_metrics(run.metrics_path)
        m["train_seed"] = run.seed
        per_variant.setdefault(run.variant, []).append(m)
        paths.setdefault(run.variant, {})[str(run.seed)] = str(run.metrics_path.relative_to(out))
    if not per_variant:
        report("no finished run to summarise")
        return {}
    order = [v for v in VARIANTS if v in per_variant]
    first = per_variant[order[0]][0]
    summary = {
        "task": task,
        "data": "simulated (weaklfd data build), not the paper's recordings",
        "epochs": epochs,
        "num": num,
        "seeds": sorted({run.seed for run in runs}),
        "scenes": first["scenes"],
        "composition_groups": first["composition_groups"],
        "written": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        **{name: first.get(name, paper) for name, paper in PAPER_DRAWS.items()},
        "sampler": first.get("sampler"),
        "variants": {v: pool_runs(per_variant[v]) for v in order},
        "runs": paths,
    }
    if task == "dabbing":
        summary["paper"] = paper_results()
    if figures:
        by_variant = {v: [r for r in runs if r.variant == v] for v in order}
        summary["figures"] = [str(p.relative_to(out)) for p in study_figures(task, summary, by_variant, data, out / "figures")]
    seeds = " ".join(str(s) for s in summary["seeds"])
    where = (f" --data {data}" if str(data) != "weak-label-lfd" else "") + (f" --recipes {recipes_dir}" if recipes_dir else "")
    where += "".join(f" --{name} {value:g}" for name, value in changed_draws(summary).items())
    summary["recipes"] = str(recipes_dir or "recipes")
    base = f"weaklfd reproduce --task {task} --out {out} --epochs {epochs} --seeds {seeds} --num {num} --variants {' '.join(order)}{where}"
    commands = [base, f"{base} --no-train   # tables and figures only"]
    write_json(out / "metrics.json", summary)
    text = tables_markdown(task, summary, commands)
    write_atomic(out / "tables.md", lambda tmp: tmp.write_text(text))
    report(f"wrote {out / 'tables.md'} and {out / 'metrics.json'}")
    return summary
