"""The study's summary: runs pooled per variant, the paper's numbers beside ours, findings, figures.

Pooling: a variant's accuracy mean and std are over every (seed, test scene) pair of its runs (the
paper: over the 5 test images of one training); its landmark MAE is the mean over all misclassified
trajectories of all runs; a disentanglement score's mean and std are over the seeds.

The demonstrators' reference (``demonstrators`` of a run's metrics.json: the heuristics' agreement with the
intent of a simulation of the same demonstrators) is the same data for every run of a study: the summary records
the first run's once, and every pooled label and composition gets its ``demonstrators`` share and ``ratio``
(pooled accuracy / share). The workspace scores (``workspace``, simulated builds only) pool per spatial label
over the runs that have them: accuracy over every (seed, workspace scene), the share on the asked side over
every draw, the worst scene of any seed, and the slopes' mean and std over the seeds.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path

import numpy as np

from weaklfd.conditioning import PAPER_DRAWS, SAMPLERS, default_emphasis, drawn_emphasis, single_label_other
from weaklfd.evaluation import ratio, read_metrics, with_scene_reference, write_atomic, write_json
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


def _pool_accuracy(entries: list[dict], share: float | None = None) -> dict:
    """Accuracy over every (seed, scene) pair of the runs' entries, beside the demonstrators' ``share``."""
    per_scene = [a for e in entries for a in e["acc_per_scene"]]
    arr = np.asarray(per_scene, dtype=np.float64)
    mean = float(arr.mean())
    return {"acc_mean": mean, "acc_std": float(arr.std()), "n": len(per_scene), "demonstrators": share, "ratio": ratio(mean, share)}


def _shares(reference: dict | None, part: str, entries: dict) -> dict[str, float | None]:
    """{name: the demonstrators' share} of one part of the reference (``labels``, ``compositions``,
    ``composition_spatial``); where the reference lacks a name, the share a run recorded in its entry."""
    known = (reference or {}).get(part) or {}
    return {name: (known.get(name) or {}).get("share", entry.get("demonstrators")) for name, entry in entries.items()}


def _pool_entries(runs: list[dict], shares: dict[str, float | None]) -> dict:
    """{name: pooled accuracy} of a part every run has ({name: entry} per run)."""
    return {name: _pool_accuracy([r[name] for r in runs], shares.get(name)) for name in runs[0]}


def _pool_workspace(metrics: list[dict]) -> dict | None:
    """The runs' ``workspace`` scores pooled (None where no run has them: imported data, older evaluations)."""
    spaces = [m["workspace"] for m in metrics if m.get("workspace")]
    if not spaces:
        return None
    spatial = {}
    for label in spaces[0]["spatial"]:
        entries = [w["spatial"][label] for w in spaces if label in w["spatial"]]
        per_scene = [a for e in entries for a in e.get("acc_per_scene") or []]
        draws = [w["scenes"] * w["num"] for w in spaces if label in w["spatial"]]  # every draw weighs the same
        worst = min(range(len(entries)), key=lambda k: entries[k]["worst_scene"])
        spatial[label] = {
            "acc_mean": float(np.mean(per_scene)) if per_scene else _mean_std([e["acc_mean"] for e in entries])["mean"],
            "acc_std": float(np.std(per_scene)) if per_scene else None,
            "share_on_side": float(np.average([e["share_on_side"] for e in entries], weights=draws)),
            "worst_scene": entries[worst]["worst_scene"], "worst_scene_id": entries[worst]["worst_scene_id"],
        }
    per_label = {label: {axis: _mean_std([(w.get("slope_per_label") or {}).get(label, {}).get(axis) for w in spaces]) for axis in "uv"}
                 for label in spaces[0].get("slope_per_label") or {}}
    return {
        "runs": len(spaces), "scenes": spaces[0]["scenes"], "scene_ids": spaces[0].get("scene_ids"), "num": spaces[0]["num"],
        "spatial": spatial,
        "slope": {axis: _mean_std([w["slope"][axis] for w in spaces]) for axis in "uv"},
        "slope_per_label": per_label,
    }


def pool_runs(metrics: list[dict], reference: dict | None = None) -> dict:
    """One variant's runs (metrics.json dicts) -> pooled single, composition, disentanglement, workspace.

    Args:
        metrics: the variant's runs.
        reference: the demonstrators' reference (metrics.json's ``demonstrators``); None: the first run's.
    """
    reference = reference if reference is not None else metrics[0].get("demonstrators")
    label_shares = _shares(reference, "labels", metrics[0]["single"])
    single = {}
    for label in metrics[0]["single"]:
        entries = [m["single"][label] for m in metrics]
        pooled = _pool_accuracy(entries, label_shares[label])
        counted = [(e["mae"], e.get("misclassified", 0)) for e in entries if e["mae"] is not None]
        weight = sum(c for _, c in counted)
        pooled["mae"] = sum(v * c for v, c in counted) / weight if weight else None
        single[label] = pooled
    combo_shares = _shares(reference, "compositions", metrics[0]["composition"])
    composition = _pool_entries([m["composition"] for m in metrics], combo_shares)
    by_sampler = {}
    if all("composition_by_sampler" in m for m in metrics):  # metrics.json of older evaluations lack it
        for sampler in metrics[0]["composition_by_sampler"]:
            if not all(sampler in m["composition_by_sampler"] for m in metrics):  # mixture: runs saved without codes
                continue
            by_sampler[sampler] = _pool_entries([m["composition_by_sampler"][sampler] for m in metrics], combo_shares)
    single_by_sampler = {  # single labels drawn by the sampler that is not the default, where every run has them
        sampler: _pool_entries([m["single_by_sampler"][sampler] for m in metrics], label_shares)
        for sampler in metrics[0].get("single_by_sampler") or {}
        if all(sampler in (m.get("single_by_sampler") or {}) for m in metrics)
    }
    spatial = {}
    if metrics[0].get("composition_spatial") and all(m.get("composition_spatial") for m in metrics):  # older: none
        spatial = _pool_entries([m["composition_spatial"] for m in metrics],
                                _shares(reference, "composition_spatial", metrics[0]["composition_spatial"]))
    following = None
    if all("scene_following" in m for m in metrics):
        following = {k: _mean_std([m["scene_following"][k] for m in metrics]) for k in ("corr", "offset_error")}
        following["image_code_std"] = _mean_std([m.get("image_code_std") for m in metrics])
    dis = {k: _mean_std([m["disentanglement"][k] for m in metrics]) for k in DIS_KEYS}
    groups = metrics[0]["disentanglement"]["axis_purity"]
    dis["axis_purity"] = {g: _mean_std([m["disentanglement"]["axis_purity"][g] for m in metrics]) for g in groups}
    in_scenes = (reference or {}).get("test_scenes")
    if in_scenes:  # the same demonstrators in the test scenes: a second share and ratio beside each entry
        parts = {"labels": [single, *single_by_sampler.values()], "compositions": [composition, *by_sampler.values()],
                 "composition_spatial": [spatial]}
        for part, sections in parts.items():
            for entries in sections:
                with_scene_reference(entries, in_scenes.get(part) or {})
    return {
        "runs": len(metrics),
        "seeds": [m.get("train_seed") for m in metrics],
        "sampler": metrics[0].get("sampler"),  # the runs' default sampler ("single" and "composition" are drawn by it)
        "single": single,
        "composition": composition,
        "composition_by_sampler": by_sampler,
        "single_by_sampler": single_by_sampler,
        "composition_spatial": spatial,
        "workspace": _pool_workspace(metrics),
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


def _ratio(entry: dict | None) -> str:
    """``0.72 (0.77x)``: a pooled accuracy and its ratio to the demonstrators' share ("-" where unknown)."""
    if not entry or entry.get("acc_mean") is None:
        return "-"
    r = entry.get("ratio")
    return f"{entry['acc_mean']:.2f} ({'-' if r is None else f'{r:.2f}x'})"


def _ratios(entries: dict) -> list[float]:
    return [e["ratio"] for e in entries.values() if e.get("ratio") is not None]


def _x(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}x"


def _share(summary: dict, part: str, section: str, name: str) -> float | None:
    """The demonstrators' share of a label or composition: the study's reference (``part`` of it), else the first
    pooled entry (``section`` of a variant) that carries one."""
    known = ((summary.get("demonstrators") or {}).get(part) or {}).get(name)
    if known:
        return known.get("share")
    entries = [(p.get(section) or {}).get(name) or {} for p in summary["variants"].values()]
    return next((e["demonstrators"] for e in entries if e.get("demonstrators") is not None), None)


def _partial_seeds(summary: dict) -> str:
    """A sentence naming each variant's seeds where not every variant has every seed of the study ("" otherwise)."""
    seeds = {v: sorted(s for s in p.get("seeds") or [] if s is not None) for v, p in summary["variants"].items()}
    if all(s == summary["seeds"] for s in seeds.values()):
        return ""
    listed = "; ".join(f"{PAPER_NAME(v)} {', '.join(map(str, s)) or '?'}" for v, s in seeds.items())
    return f" **Not every variant has every seed**; each is pooled over its own: {listed}."


def _ratio_table(summary: dict, labels: list[str], combos: list[str], key: str = "") -> list[str]:
    """Per variant, each label's and composition's pooled accuracy and ratio to the demonstrators' share:
    the build's reference (``key`` ""), or the same demonstrators in the test scenes (``key`` "_scenes")."""
    def share(part: str, section: str, name: str):
        if key:
            return (((summary.get("demonstrators") or {}).get("test_scenes") or {}).get(part) or {}).get(name, {}).get("share")
        return _share(summary, part, section, name)

    def cell(entry: dict | None) -> str:
        return _ratio(entry and {"acc_mean": entry.get("acc_mean"), "ratio": entry.get("ratio" + key)})

    def ratios(entries: dict) -> list[float]:
        return [e["ratio" + key] for e in entries.values() if e.get("ratio" + key) is not None]

    head = ["Model", *[f"`{l}`" for l in labels], *combos, "min ratio labels", "min ratio compositions"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    shares = [_f(share("labels", "single", l)) for l in labels] + [_f(share("compositions", "composition", c)) for c in combos]
    lines.append(f"| demonstrators{' (test scenes)' if key else ''} | " + " | ".join(shares) + " | | |")
    for v, p in summary["variants"].items():
        cells = [cell(p["single"].get(l)) for l in labels] + [cell(p["composition"].get(c)) for c in combos]
        low = [_x(min(r)) if r else "-" for r in (ratios(p["single"]), ratios(p["composition"]))]
        lines.append(f"| {PAPER_NAME(v)} | " + " | ".join(cells + low) + " |")
    return lines


def _reference_tables(task: str, summary: dict, labels: list[str]) -> list[str]:
    """The single labels, the compositions and (dabbing) the compositions of a spatial label against the
    demonstrators' shares: pooled accuracy (ratio accuracy / share)."""
    variants = summary["variants"]
    first = next(iter(variants.values()))
    combos = list(first["composition"])
    reference = summary.get("demonstrators") or {}
    lines = ["", "## Single labels and compositions against the demonstrators", ""]
    if not any(_ratios(p["single"]) or _ratios(p["composition"]) for p in variants.values()):
        return lines + ["Not measured: the runs' metrics.json carry no demonstrators' reference (evaluated before it; "
                        "`weaklfd evaluate` adds it)."]
    source = f", measured on {reference['source']}: {reference['rows']} demonstrations" if reference.get("source") and reference.get("rows") else ""
    lines += [
        f"The demonstrators' share is how often the heuristics agree with the demonstrators' own intent{source}. It is "
        "the score of a model that copied the demonstrations exactly. Cells: pooled accuracy (ratio accuracy / share); 1.00x scores as "
        "the demonstrators, above 1 is possible (a model that generates a label's typical demonstration can beat them). "
        f"Compositions of {' x '.join(summary['composition_groups'])} with the `{summary.get('sampler') or 'default'}` sampler.",
        "",
    ]
    lines += _ratio_table(summary, labels, combos)
    in_scenes = reference.get("test_scenes") or {}
    if in_scenes:
        lines += [
            "", "### Against the same demonstrators in the test scenes", "",
            f"The same cells against {in_scenes.get('source', 'the demonstrators in the test scenes')}: "
            f"{in_scenes.get('rows', '?')} demonstrations, judged as the generated ones are. The efforts the force, "
            "duration and speed heuristics read depend on where the arm works, so the demonstrators meet them more or "
            "less often in these scenes than over the whole workspace; this is the score of a model that copied the "
            "demonstrators in the scenes it is judged in.",
            "",
        ]
        lines += _ratio_table(summary, labels, combos, "_scenes")
    if task != "dabbing":  # pouring's compositions already hold its spatial groups
        return lines
    weak = [v for v in variants if v.endswith("_weak")] or list(variants)
    names = next((list(variants[v]["composition_spatial"]) for v in weak if variants[v].get("composition_spatial")), [])
    lines += ["", f"### The {len(names) or 'four-label'} compositions of a spatial label with {' x '.join(summary['composition_groups'])}", ""]
    if not names:
        return lines + ["Not measured: the runs' metrics.json have no `composition_spatial` (evaluated before it)."]
    scene_part = (in_scenes.get("composition_spatial") or {}) if in_scenes else {}
    lines += [
        "The share of trajectories whose four labels all match (the README's example: `left hard long fast`), against "
        "the demonstrators' share of the same composition: pooled accuracy (ratio)"
        + ("; after the slash the ratio to the same demonstrators in the test scenes." if scene_part else "."),
        "",
        "| composition | demonstrators |" + (" in the test scenes |" if scene_part else "") + " " + " | ".join(PAPER_NAME(v) for v in weak) + " |",
        "|" + "---|" * (len(weak) + 2 + bool(scene_part)),
    ]

    def cell(entry: dict | None) -> str:
        text = _ratio(entry)
        if scene_part and entry and entry.get("ratio_scenes") is not None:
            text = text[:-1] + f" / {entry['ratio_scenes']:.2f}x)"
        return text

    for name in names:
        cells = [cell((variants[v].get("composition_spatial") or {}).get(name)) for v in weak]
        scene_cell = f" {_f((scene_part.get(name) or {}).get('share'))} |" if scene_part else ""
        lines.append(f"| {name} | {_f(_share(summary, 'composition_spatial', 'composition_spatial', name))} |{scene_cell} " + " | ".join(cells) + " |")
    for key, label in (("ratio", ""), ("ratio_scenes", ", test scenes")) if scene_part else (("ratio", ""),):
        for what, reduce in (("min ratio", min), ("mean ratio", np.mean)):
            found = {v: [e[key] for e in (variants[v].get("composition_spatial") or {}).values() if e.get(key) is not None] for v in weak}
            cells = [_x(float(reduce(r))) if (r := found[v]) else "-" for v in weak]
            lines.append(f"| **{what}{label}** | |" + (" |" if scene_part else "") + " " + " | ".join(cells) + " |")
    return lines


def _workspace_table(summary: dict, spatial: list[str]) -> list[str]:
    """Per variant and spatial label, the workspace accuracy and worst scene; the slopes."""
    variants = summary["variants"]
    lines = ["", "## Workspace: the spatial labels over scenes covering the whole workspace", ""]
    measured = [p["workspace"] for p in variants.values() if p.get("workspace")]
    if not measured:
        return lines + ["Not measured: the runs' metrics.json have no workspace scores (imported data, or evaluated before them)."]
    lines += [
        f"{measured[0]['scenes']} held-out scenes on a grid over the workspace (`weaklfd.sim.workspace`), {measured[0]['num']} "
        "samples per scene and label. Per spatial label: accuracy (mean over seeds and scenes) / the worst scene of any seed. "
        "Slope: of the generated point against the landmark's pixel position across the scenes (1: it follows the object, "
        "0: it ignores it), mean over the labels, mean (std) over seeds.",
        "",
    ]
    head = ["Model", *[f"`{l}`" for l in spatial], "slope u", "slope v"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v, p in variants.items():
        w = p.get("workspace") or {}
        cells = []
        for label in spatial:
            e = (w.get("spatial") or {}).get(label)
            cells.append(f"{_f(e['acc_mean'])} / {_f(e['worst_scene'])}" if e else "-")
        for axis in "uv":
            s = (w.get("slope") or {}).get(axis) or {}
            cells.append(f"{_f(s.get('mean'))} ({_f(s.get('std'))})" if s.get("mean") is not None else "-")
        lines.append(f"| {PAPER_NAME(v)} | " + " | ".join(cells) + " |")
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
        + ("" if summary.get("emphasis", 1.0) == 1.0 else f", how labels drawn at emphasis {summary['emphasis']:g} along their axes (1: the paper's sampling)")
        + ". Accuracy: mean (std) over test scenes and seeds; MAE: landmark error of the "
        "misclassified trajectories in normalised image coordinates (u / width, v / height)."
        + _partial_seeds(summary),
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
            "product of the labels' Gaussians; `marginal` the product of each label's Gaussian marginalised off the other "
            "specified groups' axes; `mixture` the product of the labels' mixtures over their training "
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
        default = next(iter(variants.values())).get("sampler") or "marginal"
        other = single_label_other(default)
        name = lambda s: "Algorithm 1" if s != "mixture" else "mixture"  # noqa: E731 every Gaussian sampler draws one label by Algorithm 1
        lines += ["", "### Single labels by sampler: mean (min) over the labels", "",
                  "Algorithm 1 draws every axis from the label's Gaussian; `mixture` draws around a demonstration of the label.", "",
                  f"| Model | {name(default)} (the default) | {name(other)} |", "|---|---|---|"]
        for v, p in variants.items():
            cells = []
            for entries in (p["single"], (p.get("single_by_sampler") or {}).get(other, {})):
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
    lines += _reference_tables(task, summary, [l for g in schema.groups for l in g.labels])
    lines += _workspace_table(summary, spatial)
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
    reference = next((m["demonstrators"] for v in order for m in per_variant[v] if m.get("demonstrators")), None)
    if reference is None and (Path(data) / task).is_dir():  # runs evaluated before the reference: the data folder's
        from weaklfd.evaluation import reference_summary
        from weaklfd.metrics.demonstrators import load_reference

        reference = reference_summary(load_reference(data, task))
        reference["source"] += f" (read from {data}: the runs' metrics.json predate the reference)"
    elif reference is not None and "test_scenes" not in reference and (Path(data) / task).is_dir():
        from weaklfd.evaluation import reference_summary
        from weaklfd.metrics.demonstrators import load_reference

        in_scenes = load_reference(data, task).get("test_scenes")  # runs evaluated before the build had it
        if in_scenes:
            reference = {**reference, "test_scenes": reference_summary(in_scenes)}
            reference["test_scenes"]["source"] += f" (read from {data}: the runs' metrics.json predate it)"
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
        "demonstrators": reference,  # the same data for every run: recorded once (None: evaluated before it)
        "variants": {v: pool_runs(per_variant[v], reference) for v in order},
        "runs": paths,
    }
    if task == "dabbing":
        summary["paper"] = paper_results()
    if figures:
        by_variant = {v: [r for r in runs if r.variant == v] for v in order}
        summary["figures"] = [str(p.relative_to(out)) for p in study_figures(task, summary, by_variant, data, out / "figures")]
    seeds = " ".join(str(s) for s in summary["seeds"])
    where = (f" --data {data}" if str(data) != "weak-label-lfd" else "") + (f" --recipes {recipes_dir}" if recipes_dir else "")
    defaults = {**PAPER_DRAWS, "emphasis": drawn_emphasis(task_schema(task).groups, default_emphasis(task))}  # what reproduce draws unless told
    where += "".join(f" --{name} {summary[name]:g}" for name in PAPER_DRAWS if summary[name] != defaults[name])
    summary["recipes"] = str(recipes_dir or "recipes")
    base = f"weaklfd reproduce --task {task} --out {out} --epochs {epochs} --seeds {seeds} --num {num} --variants {' '.join(order)}{where}"
    commands = [base, f"{base} --no-train   # tables and figures only"]
    write_json(out / "metrics.json", summary)
    text = tables_markdown(task, summary, commands)
    write_atomic(out / "tables.md", lambda tmp: tmp.write_text(text))
    report(f"wrote {out / 'tables.md'} and {out / 'metrics.json'}")
    return summary
