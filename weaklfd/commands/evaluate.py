"""``weaklfd evaluate``: the paper's heuristic evaluation of a trained model on the test scenes.

    weaklfd evaluate --ckpt runs/vae_weak/version_0/checkpoints/last.ckpt --out eval/vae_weak --num 1000

writes ``eval/vae_weak/metrics.json`` (strict JSON, null where a value is undefined) and prints the
tables; ``--figures`` also draws the latent traversals and label Gaussians into ``OUT/figures``.
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from weaklfd.console import cli_console


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("evaluate", help="heuristic accuracy of generated trajectories, disentanglement; metrics.json")
    p.add_argument("--ckpt", required=True, help="a weaklfd checkpoint (.ckpt) or an export folder (weaklfd export, e.g. models/dabbing)")
    p.add_argument("--data", default="weak-label-lfd", help="dataset folder with the test scenes (default weak-label-lfd)")
    p.add_argument("--out", default=None, help="folder for metrics.json (and figures/ with --figures)")
    p.add_argument("--num", default="100", help="trajectories per scene and label, 1 .. 10000 (default 100; paper: 1000)")
    p.add_argument("--seed", default="0", help="seed of the latent draws, 0 .. 2**32-1 (default 0)")
    p.add_argument("--spread", default="1", help="scale of the latent draws around their Gaussians' means: 1 (default) "
                   "the paper's sampling, 0 the means only; recorded in metrics.json")
    p.add_argument("--emphasis", default=None, help="how far each specified effort label (force, duration, speed) is pushed along its concept axis away from the group's other labels: 1 the paper's sampling; default (measured) 1.25, a quarter as far again, for dabbing and 1.5 for pouring's amount; pouring's cup and side and dabbing's where are not pushed; recorded in metrics.json")
    p.add_argument("--recipe", default=None, help="the recipe the model was trained from (recorded in metrics.json)")
    p.add_argument("--figures", action="store_true", help="also write the traversal and label-Gaussian figures")
    p.add_argument("--json", default=None, help="also write the metrics to this JSON file")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no tables")
    p.set_defaults(run=run)


def print_tables(result: dict, console: Console) -> None:
    """The single-label, composition and disentanglement tables of one metrics dict."""
    from weaklfd.conditioning import draws_note

    at = draws_note(result)
    by = f", {result['sampler']} sampler" if result.get("sampler") else ""
    table = Table(title=f"{result['task']}: single labels, {result['num']} samples x {result['scenes']} test scenes each{by}{at}")
    table.add_column("label")
    table.add_column("accuracy (mean)", justify="right")
    table.add_column("std over scenes", justify="right")
    table.add_column("MAE misclassified (norm. px)", justify="right")
    table.add_column("demonstrators", justify="right")
    table.add_column("ratio", justify="right")
    others = result.get("single_by_sampler") or {}  # the labels drawn by the sampler that is not the default
    for name in others:
        table.add_column(f"{name} sampler", justify="right")
    for label, r in result["single"].items():
        mae = r["mae"]
        cells = [label, f"{r['acc_mean']:.3f}", f"{r['acc_std']:.3f}", "-" if mae is None else f"{mae:.3f}", *_reference_cells(r)]
        table.add_row(*cells, *(f"{o[label]['acc_mean']:.3f}" for o in others.values()))
    console.print(table)
    comp = Table(title=f"compositions ({' '.join(result['composition_groups'])}): all composed heuristic labels match")
    comp.add_column(" ".join(result["composition_groups"]))
    for name in ("accuracy (mean)", "std over scenes", "demonstrators", "ratio"):
        comp.add_column(name, justify="right")
    for name, r in result["composition"].items():
        comp.add_row(name, f"{r['acc_mean']:.3f}", f"{r['acc_std']:.3f}", *_reference_cells(r))
    console.print(comp)
    spatial = result.get("composition_spatial") or {}
    if spatial:
        console.print(_spatial_table(spatial, result["composition"]))
    reference = result.get("demonstrators") or {}
    if reference.get("source"):
        console.print(f"demonstrators: the heuristics' agreement with the demonstrators' intent, from {reference['source']}; "
                      f"ratio: model / demonstrators (1: as often as the demonstrators)")
    workspace = result.get("workspace")
    if workspace:
        console.print(_workspace_table(workspace))
    by_sampler = result.get("composition_by_sampler") or {}
    if by_sampler:
        samplers = Table(title=f"compositions by sampler (default: {result.get('sampler')}): mean and min over the combinations")
        for name in ("sampler", "mean", "min"):
            samplers.add_column(name, justify="left" if name == "sampler" else "right")
        for name, combos in by_sampler.items():
            accs = [r["acc_mean"] for r in combos.values()]
            samplers.add_row(name, f"{sum(accs) / len(accs):.3f}", f"{min(accs):.3f}")
        console.print(samplers)
    following = result.get("scene_following")
    if following:
        console.print(
            f"scene following over the test scenes: correlation {following['corr']:.2f}, offset error "
            f"{following['offset_error']:.3f} (normalised image coordinates); image-code std {result.get('image_code_std', float('nan')):.3f}"
        )
    d = result["disentanglement"]
    dis = Table(title="disentanglement vs the simulator's true labels (held-out demonstrations)")
    for name in ("MIG", "SAP", "DCI dis.", "DCI compl.", "DCI inform.", "recon. MSE"):
        dis.add_column(name, justify="right")
    values = [d["mig"], d["sap"], d["dci_disentanglement"], d["dci_completeness"], d["dci_informativeness"], result["reconstruction_mse"]]
    dis.add_row(*("-" if v is None or v != v else f"{v:.3f}" for v in values))
    console.print(dis)
    purity = ", ".join(f"{g} {'-' if v is None or v != v else f'{v:.2f}'}" for g, v in d["axis_purity"].items())
    console.print(f"axis purity (share of the aligned axis' information about its own group): {purity}")


def _reference_cells(entry: dict) -> list[str]:
    """The demonstrators' share and the ratio model / demonstrators of a metrics entry ("-" where unknown)."""
    share, ratio = entry.get("demonstrators"), entry.get("ratio")
    return ["-" if share is None else f"{share:.3f}", "-" if ratio is None else f"{ratio:.2f}"]


def _spatial_table(spatial: dict, compositions: dict) -> Table:
    """The four-label compositions as a grid: a row per spatial label, a column per composition, each cell the
    ratio model / demonstrators (the accuracies are in metrics.json's ``composition_spatial``)."""
    table = Table(title="compositions with a spatial label: ratio model / demonstrators")
    table.add_column("")
    for name in compositions:
        table.add_column(name.replace(" ", "\n"), justify="right")
    rows: dict[str, list[str]] = {}
    for name, r in spatial.items():
        head = name.split(" ", 1)[0]
        rows.setdefault(head, []).append("-" if r.get("ratio") is None else f"{r['ratio']:.2f}")
    for head, cells in rows.items():
        table.add_row(head, *cells)
    return table


def _workspace_table(workspace: dict) -> Table:
    """Each spatial label over the workspace scenes: mean accuracy, pooled share, worst scene; the slope in the title."""
    slope = workspace["slope"]
    table = Table(title=f"workspace: {workspace['scenes']} held-out scenes over the whole workspace, {workspace['num']} samples each; "
                        f"slope of the generated point against the object u {_num(slope['u'])}, v {_num(slope['v'])} (1: follows)")
    for name in ("label", "accuracy (mean)", "on its side (all draws)", "worst scene", "worst scene id"):
        table.add_column(name, justify="left" if name == "label" else "right")
    for label, r in workspace["spatial"].items():
        table.add_row(label, _num(r["acc_mean"], 3), _num(r["share_on_side"], 3), _num(r["worst_scene"], 3), str(r["worst_scene_id"]))
    return table


def _num(value, digits: int = 2) -> str:
    return "-" if value is None or value != value else f"{value:.{digits}f}"


def run(args: argparse.Namespace) -> int:
    from weaklfd.evaluation import evaluate_model

    from weaklfd.limits import MAX_EVALUATE, check_count

    num, seed = check_count(args.num, "--num", MAX_EVALUATE), check_count(args.seed, "--seed", 2**32 - 1, minimum=0)
    console = cli_console()
    progress = Progress(
        TextColumn("evaluate"), BarColumn(), MofNCompleteColumn(), TextColumn("trajectories"),
        TimeElapsedColumn(), TimeRemainingColumn(), console=Console(stderr=True), disable=args.quiet, transient=True,
    )
    with progress:
        task = progress.add_task("evaluate", total=None)
        result = evaluate_model(
            args.ckpt, args.data, num, seed, recipe=args.recipe, spread=args.spread, emphasis=args.emphasis,
            progress=lambda n: progress.advance(task, n), on_start=lambda total: progress.update(task, total=total),
        )
    if not args.quiet:
        print_tables(result, console)
    for path in write_outputs(args, result, seed):
        console.print(f"wrote {path}")
    return 0


def write_outputs(args: argparse.Namespace, result: dict, seed: int) -> list[Path]:
    """``OUT/metrics.json``, ``--json`` and ``OUT/figures``: every file or none. The figures are drawn into a
    staging folder beside ``OUT/figures`` first, then all the files are renamed into place together; a failure
    (a full disk, an interrupt) leaves the earlier outputs as they were and no temporary file."""
    from weaklfd.atomic import atomic_files, clean_stale, temp_sibling
    from weaklfd.errors import WeakLFDError
    from weaklfd.evaluation import json_text

    texts = {}
    if args.out:
        texts[Path(args.out) / "metrics.json"] = json_text(result)
    if args.json:
        texts[Path(args.json)] = json_text(result)
    figures_dir = Path(args.out) / "figures" if args.out and args.figures else None
    stage = temp_sibling(figures_dir) if figures_dir is not None else None
    created = [d for d in [Path(args.out), *Path(args.out).parents] if not d.exists()] if stage is not None else []
    finals = []
    try:
        staged = []
        if figures_dir is not None:
            from weaklfd.figures import model_figures

            clean_stale(figures_dir)
            staged = model_figures(args.ckpt, args.data, stage, seed=seed)
        finals = [*texts, *(figures_dir / p.name for p in staged)]
        with atomic_files(finals) as tmps:
            for tmp, text in zip(tmps, texts.values()):
                tmp.write_text(text)
            for tmp, figure in zip(tmps[len(texts):], staged):
                os.replace(figure, tmp)
    except OSError as err:
        raise WeakLFDError(f"cannot write the evaluation's outputs ({' '.join(str(err).split())}); nothing was written") from None
    finally:
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)
        for folder in created:  # folders made for the staging folder, when nothing else went into them
            try:
                folder.rmdir()
            except OSError:
                break
    return finals
