"""Issue 8's targets, study by study: mean (std) over seeds of every targeted figure, and whether it is met.

Reads ``<study>/eval/<variant>/seed_*/metrics.json`` (written by ``weaklfd reproduce``) and prints a
markdown table, one column per study, the first study's column marked met or not. Values: each
seed's accuracy averaged over the held-out scenes, then mean (population std) over the seeds.

    python results/conditioning/targets.py results/conditioning/more_scenes results/conditioning/more_scenes_clean \
        [--variant vae_weak] [--sampler product]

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
    rows = {f"single `{k}`": (v["acc_mean"], TARGETS["single"]) for k, v in metrics["single"].items()}
    compositions = metrics["composition_by_sampler"][sampler]
    rows |= {f"composition `{k}` ({sampler})": (v["acc_mean"], TARGETS["composition"]) for k, v in compositions.items()}
    rows[f"**mean of the {len(compositions)}** ({sampler})"] = (statistics.fmean(v["acc_mean"] for v in compositions.values()), None)
    rows["mean of the 8 (Algorithm 2)"] = (statistics.fmean(v["acc_mean"] for v in metrics["composition_by_sampler"]["paper"].values()), None)
    rows |= {f"axis purity `{k}`": (v, TARGETS["purity"]) for k, v in metrics["disentanglement"]["axis_purity"].items()}
    rows["scene-following correlation"] = (metrics["scene_following"]["corr"], TARGETS["scene"])
    rows["image-code std over training scenes"] = (metrics["image_code_std"], None)
    rows["held-out reconstruction MSE"] = (metrics["reconstruction_mse"], None)
    return rows


def study(folder: Path, variant: str, sampler: str) -> tuple[int, dict[str, tuple[float, float, float | None]]]:
    files = sorted((folder / "eval" / variant).glob("seed_*/metrics.json"))
    if not files:
        raise SystemExit(f"{folder}: no eval/{variant}/seed_*/metrics.json")
    per_seed = [rows_of(json.loads(f.read_text()), sampler) for f in files]
    out = {}
    for name, (_, target) in per_seed[0].items():
        values = [r[name][0] for r in per_seed]
        out[name] = (statistics.fmean(values), statistics.pstdev(values) if len(values) > 1 else 0.0, target)
    return len(files), out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("studies", nargs="+", type=Path)
    p.add_argument("--variant", default="vae_weak")
    p.add_argument("--sampler", default="product")
    args = p.parse_args()
    columns = [study(s, args.variant, args.sampler) for s in args.studies]
    fmt = lambda m, s, name: f"{m:.4f} ({s:.4f})" if "MSE" in name else f"{m:.2f} ({s:.2f})"
    heads = [f"{s.name} ({n} seeds)" for s, (n, _) in zip(args.studies, columns)]
    print(f"| quantity | target | {heads[0]} | met? | " + " | ".join(heads[1:]) + " |")
    print("|---|---|---|---|" + "---|" * (len(columns) - 1))
    for name, (m, s, target) in columns[0][1].items():
        cells = [fmt(*c[1][name][:2], name) for c in columns]
        met = "" if target is None else ("yes" if m >= target else "no")
        print(f"| {name} | {'' if target is None else f'>= {target}'} | {cells[0]} | {met} | " + " | ".join(cells[1:]) + " |")


if __name__ == "__main__":
    main()
