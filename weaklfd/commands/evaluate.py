"""``weaklfd evaluate``: the paper's heuristic evaluation of a trained model on the test scenes.

    weaklfd evaluate --ckpt runs/vae_weak/version_0/checkpoints/last.ckpt --out eval/vae_weak --num 1000

writes ``eval/vae_weak/metrics.json`` (strict JSON, null where a value is undefined) and prints the
tables; ``--figures`` also draws the latent traversals and label Gaussians into ``OUT/figures``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table


def count(text: str, flag: str, minimum: int = 1) -> int:
    """An integer option read from its text; one clear error line (WeakLFDError) otherwise.

    Checked here rather than by an argparse ``type`` so the error is one line, not usage + error.
    """
    from weaklfd.errors import WeakLFDError

    what = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
    try:
        value = int(str(text).strip())
    except ValueError:
        raise WeakLFDError(f"{flag} must be {what}, got {text!r}") from None
    if value < minimum:
        raise WeakLFDError(f"{flag} must be {what}, got {value}")
    return value


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("evaluate", help="heuristic accuracy of generated trajectories, disentanglement; metrics.json")
    p.add_argument("--ckpt", required=True, help="a weaklfd checkpoint (.ckpt) or an export folder (weaklfd export, e.g. models/dabbing)")
    p.add_argument("--data", default="weak-label-lfd", help="dataset folder with the test scenes")
    p.add_argument("--out", default=None, help="folder for metrics.json (and figures/ with --figures)")
    p.add_argument("--num", default="100", help="trajectories per scene and label (paper: 1000)")
    p.add_argument("--seed", default="0", help="seed of the latent draws")
    p.add_argument("--spread", default="1", help="scale of the latent draws around their Gaussians' means: 1 (default) "
                   "the paper's sampling, 0 the means only; recorded in metrics.json")
    p.add_argument("--emphasis", default="1", help="how far each specified label is pushed along its concept axis away from the group's other labels: 1 (default) the paper's sampling, 1.5 half as far again; recorded in metrics.json")
    p.add_argument("--recipe", default=None, help="the recipe the model was trained from (recorded in metrics.json)")
    p.add_argument("--figures", action="store_true", help="also write the traversal and label-Gaussian figures")
    p.add_argument("--json", default=None, help="also write the metrics to this JSON file")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no tables")
    p.set_defaults(run=run)


def print_tables(result: dict, console: Console) -> None:
    """The single-label, composition and disentanglement tables of one metrics dict."""
    from weaklfd.conditioning import draws_note

    at = draws_note(result)
    table = Table(title=f"{result['task']}: single labels, {result['num']} samples x {result['scenes']} test scenes each{at}")
    table.add_column("label")
    table.add_column("accuracy (mean)", justify="right")
    table.add_column("std over scenes", justify="right")
    table.add_column("MAE misclassified (norm. px)", justify="right")
    mixture = (result.get("single_by_sampler") or {}).get("mixture", {})
    if mixture:
        table.add_column("mixture sampler", justify="right")
    for label, r in result["single"].items():
        mae = r["mae"]
        cells = [label, f"{r['acc_mean']:.3f}", f"{r['acc_std']:.3f}", "-" if mae is None else f"{mae:.3f}"]
        table.add_row(*cells, *([f"{mixture[label]['acc_mean']:.3f}"] if mixture else []))
    console.print(table)
    comp = Table(title=f"compositions ({' '.join(result['composition_groups'])}): all composed heuristic labels match")
    comp.add_column(" ".join(result["composition_groups"]))
    comp.add_column("accuracy (mean)", justify="right")
    comp.add_column("std over scenes", justify="right")
    for name, r in result["composition"].items():
        comp.add_row(name, f"{r['acc_mean']:.3f}", f"{r['acc_std']:.3f}")
    console.print(comp)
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


def run(args: argparse.Namespace) -> int:
    from weaklfd.evaluation import evaluate_model, write_json

    num, seed = count(args.num, "--num"), count(args.seed, "--seed", minimum=0)
    console = Console(stderr=False)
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
    written = []
    if args.out:
        written.append(write_json(Path(args.out) / "metrics.json", result))
        if args.figures:
            from weaklfd.figures import model_figures

            written += model_figures(args.ckpt, args.data, Path(args.out) / "figures", seed=seed)
    if args.json:
        written.append(write_json(args.json, result))
    for path in written:
        console.print(f"wrote {path}")
    return 0
