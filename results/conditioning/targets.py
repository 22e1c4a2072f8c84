"""Issue 8's targets, study by study: mean (std) over seeds of every targeted figure, and whether it is met.

Reads ``<study>/eval/<variant>/seed_*/metrics.json`` (written by ``weaklfd reproduce``) and prints a
markdown table, one column per study, the first study's column marked met or not; with
``--demonstrators DIR`` a last column gives the heuristics' agreement with the demonstrators of that
dataset folder (``weaklfd data agreement``) for the single labels and compositions. Values: each
seed's accuracy averaged over the held-out scenes, then mean (population std) over the seeds.

    python results/conditioning/targets.py results/conditioning/more_scenes results/conditioning/more_scenes_clean \
        [--variant vae_weak] [--sampler product] [--demonstrators /work/data-n50]

SIMULATED data.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

TARGETS = {"single": 0.95, "composition": 0.90, "purity": 0.8, "scene": 0.9}


def rows_of(metrics: dict, sampler: str) -> dict[str, tuple[float, float | None]]:
    """{row name: (value, target or None)} of one evaluation."""
    singles = (metrics.get("single_by_sampler") or {}).get(sampler, metrics["single"])  # the mixture draws one label its own way
    compositions = metrics["composition_by_sampler"].get(sampler)
    if compositions is None:  # an evaluation without this sampler (mixture: checkpoints saved before it): blank cells
        compositions = {k: {"acc_mean": float("nan")} for k in metrics["composition_by_sampler"]["product"]}
        singles = {k: {"acc_mean": float("nan")} for k in singles}
    rows = {f"single `{k}`": (v["acc_mean"], TARGETS["single"]) for k, v in singles.items()}
    rows |= {f"composition `{k}` ({sampler})": (v["acc_mean"], TARGETS["composition"]) for k, v in compositions.items()}
    rows[f"**mean of the {len(compositions)}** ({sampler})"] = (statistics.fmean(v["acc_mean"] for v in compositions.values()), None)
    rows["mean of the 8 (Algorithm 2)"] = (statistics.fmean(v["acc_mean"] for v in metrics["composition_by_sampler"]["paper"].values()), None)
    rows |= {f"axis purity `{k}`": (v, TARGETS["purity"]) for k, v in metrics["disentanglement"]["axis_purity"].items()}
    rows["scene-following correlation"] = (metrics["scene_following"]["corr"], TARGETS["scene"])
    rows["image-code std over training scenes"] = (metrics["image_code_std"], None)
    rows["held-out reconstruction MSE"] = (metrics["reconstruction_mse"], None)
    variety = [v["variety"] for v in singles.values() if "variety" in v]  # evaluations since 2026-12-17
    rows["single-label variety (std across draws)"] = (statistics.fmean(variety) if variety else float("nan"), None)
    rows["latent spread of the draws"] = (float(metrics.get("spread", 1.0)), None)
    return rows


def study(folder: Path, variant: str, sampler: str) -> tuple[int, dict[str, tuple[float, float, float | None]]]:
    files = sorted((folder / "eval" / variant).glob("seed_*/metrics.json"))
    if not files:
        raise SystemExit(f"{folder}: no eval/{variant}/seed_*/metrics.json")
    per_seed = [rows_of(json.loads(f.read_text()), sampler) for f in files]
    out = {}
    for name, (_, target) in per_seed[0].items():
        values = [r[name][0] for r in per_seed]
        if any(v != v for v in values):  # a figure an older evaluation did not record
            out[name] = (float("nan"), None, target)
            continue
        out[name] = (statistics.fmean(values), statistics.pstdev(values) if len(values) > 1 else 0.0, target)
    return len(files), out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("studies", nargs="+", type=Path)
    p.add_argument("--variant", default="vae_weak")
    p.add_argument("--sampler", default="product")
    p.add_argument("--demonstrators", type=Path, default=None, help="dataset folder whose demonstrators to add")
    args = p.parse_args()
    columns = [study(s, args.variant, args.sampler) for s in args.studies]
    if args.demonstrators is not None:
        from weaklfd.metrics.demonstrators import demonstrator_agreement

        agree = demonstrator_agreement(args.demonstrators, "dabbing")
        shares = {f"single `{k}`": v["share"] for k, v in agree["labels"].items()}
        shares |= {f"composition `{k}` ({args.sampler})": v["share"] for k, v in agree["compositions"].items()}
        # not a study: its cells are the shares (no std), blank where the demonstrators have no counterpart
        columns.append((agree["rows"], {name: (shares.get(name, float("nan")), None, None) for name in columns[0][1]}))
        args.studies.append(Path(f"demonstrators of {args.demonstrators.name}"))
    def fmt(m: float, s: float | None, name: str) -> str:
        if m != m:  # nan: no value
            return ""
        digits = 4 if "MSE" in name else 3 if "variety" in name else 2
        return f"{m:.{digits}f}" if s is None else f"{m:.{digits}f} ({s:.{digits}f})"

    heads = [f"{s.name} ({n} seeds)" for s, (n, _) in zip(args.studies, columns)]
    if args.demonstrators is not None:
        heads[-1] = f"{args.studies[-1].name} ({columns[-1][0]} demos)"
    print("| " + " | ".join(["quantity", "target", heads[0], "met?", *heads[1:]]) + " |")
    print("|---" * (len(columns) + 3) + "|")
    for name, (m, s, target) in columns[0][1].items():
        cells = [fmt(*c[1][name][:2], name) for c in columns]
        met = "" if target is None else ("yes" if m >= target else "no")
        print("| " + " | ".join([name, "" if target is None else f">= {target}", cells[0], met, *cells[1:]]) + " |")


if __name__ == "__main__":
    main()
