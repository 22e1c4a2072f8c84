"""Choose the sampler's ``spread`` and ``emphasis`` on TRAINING scenes, before the held-out ones are looked at.

For each checkpoint and each (spread, emphasis) of a grid, trajectories are generated for every single
label and every force x duration x speed composition (product sampler) on ``--scenes`` training scenes
(spaced evenly through the training split) and judged by the heuristics, as ``weaklfd evaluate`` does
on the held-out scenes. Printed per setting, as the mean over the checkpoints: the lowest single-label
and the lowest composition accuracy, the composition mean, the variety (std across draws) and how far
the generated trajectories leave the demonstrations' range (share of normalised values beyond
+-1.1: the channels are scaled to [-1, 1] over the training set). The chosen setting is the one with
the highest lowest accuracy over all 18; ties go to the smaller emphasis, then the larger spread.

    python results/conditioning/emphasis/choose_draws.py CKPT [CKPT ...] --data /work/data-n50 [--num 100] [--scenes 5]

SIMULATED data.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
import torch

from weaklfd.checkpoint import load_module
from weaklfd.evaluation import composition_scores, held_out_scenes, load_demos, make_labeler, single_label_scores
from weaklfd.schema import COMPOSED_GROUPS

SPREADS = (1.0, 0.5)
EMPHASES = (1.0, 1.25, 1.5, 1.75, 2.0)
OUT_OF_RANGE = 1.1


@torch.no_grad()
def score(module, labeler, scenes, num: int, spread: float, emphasis: float) -> dict:
    single = single_label_scores(module, labeler, scenes, num, 0, spread=spread, emphasis=emphasis)
    comps = composition_scores(module, labeler, scenes, num, 0, sampler="product", spread=spread, emphasis=emphasis)
    groups = [module.schema.group_index(n) for n in COMPOSED_GROUPS[module.schema.task]]
    beyond = []
    for combo in itertools.product(*(range(len(module.schema.groups[j].labels)) for j in groups)):
        gen = module.generate(scenes[0].image, dict(zip(groups, combo)), num, seed=1, spread=spread, emphasis=emphasis)
        beyond.append(float((gen["normalized"].abs() > OUT_OF_RANGE).float().mean()))
    return {
        "single": {k: v["acc_mean"] for k, v in single.items()},
        "composition": {k: v["acc_mean"] for k, v in comps.items()},
        "variety": float(np.mean([v["variety"] for v in single.values()])),
        "beyond": float(np.mean(beyond)),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ckpts", nargs="+")
    p.add_argument("--data", required=True)
    p.add_argument("--num", type=int, default=100)
    p.add_argument("--scenes", type=int, default=5)
    args = p.parse_args()
    torch.set_num_threads(1)
    rows = {}
    for ckpt in args.ckpts:
        module = load_module(ckpt)
        module.eval()
        labeler = make_labeler(module)
        train = load_demos(args.data, module.schema, "train", module.channel_min, module.channel_max)
        scenes = held_out_scenes(train, module.schema)
        scenes = [scenes[k] for k in np.linspace(0, len(scenes) - 1, args.scenes).round().astype(int)]
        for spread, emphasis in itertools.product(SPREADS, EMPHASES):
            rows.setdefault((spread, emphasis), []).append(score(module, labeler, scenes, args.num, spread, emphasis))
            r = rows[(spread, emphasis)][-1]
            print(f"  {ckpt}: spread {spread:g} emphasis {emphasis:g}: single min {min(r['single'].values()):.2f}, "
                  f"composition min {min(r['composition'].values()):.2f}", flush=True)
    print(f"\ntraining scenes: {args.scenes}, {args.num} draws each; mean over {len(args.ckpts)} checkpoint(s)")
    print("spread emphasis | single min (label) | composition min (combination) mean | variety | beyond +-1.1")
    best = None
    for (spread, emphasis), rs in rows.items():
        single = {k: np.mean([r["single"][k] for r in rs]) for k in rs[0]["single"]}
        comp = {k: np.mean([r["composition"][k] for r in rs]) for k in rs[0]["composition"]}
        worst_s, worst_c = min(single, key=single.get), min(comp, key=comp.get)
        low = min(single[worst_s], comp[worst_c])
        print(f"{spread:6g} {emphasis:8g} | {single[worst_s]:.3f} ({worst_s}) | {comp[worst_c]:.3f} ({worst_c}) "
              f"{np.mean(list(comp.values())):.3f} | {np.mean([r['variety'] for r in rs]):.3f} | {np.mean([r['beyond'] for r in rs]):.4f}")
        key = (round(low, 3), -emphasis, spread)
        if best is None or key > best[0]:
            best = (key, spread, emphasis)
    print(f"chosen: spread {best[1]:g}, emphasis {best[2]:g} (lowest accuracy {best[0][0]:.3f})")


if __name__ == "__main__":
    main()
