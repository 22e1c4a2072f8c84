"""Compositions that add a spatial label to the three effort labels, for the committed hub model.

The evaluation's compositions are the issue's 8 force x duration x speed combinations; a user's
"press hard, long and fast left of the cube" adds a spatial label. For every spatial label (left,
right, front, behind) and every effort combination (32 four-label specifications), ``num`` draws in
each held-out test scene, judged by the heuristics, for each sampler; beside them the same effort
combinations without the spatial label. A diagnosis, not part of the package. SIMULATED data.

    python results/dabbing_press10/hub_model/spatial_compositions.py [--model models/dabbing] [--num 20]
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from weaklfd import WeakLabelModel
from weaklfd.conditioning import SAMPLERS
from weaklfd.schema import COMPOSED_GROUPS


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default="models/dabbing")
    p.add_argument("--num", type=int, default=20)
    args = p.parse_args()
    model = WeakLabelModel.from_pretrained(args.model)
    scenes = sorted(Path(args.model, "examples").glob("*.png"))
    schema = model.schema
    spatial = [(g.name, lab) for g in schema.groups if g.modality == "spatial" for lab in g.labels]
    composed = COMPOSED_GROUPS[schema.task]  # the evaluation's composed groups: force, duration, speed
    efforts = [dict(zip(composed, labs)) for labs in itertools.product(*(schema.groups[schema.group_index(n)].labels for n in composed))]
    print(f"model {args.model}, {len(scenes)} held-out scenes x {args.num} draws per specification; share whose every label matches")
    print(f"{'sampler':12s} {'effort only':>11s} " + " ".join(f"{'+' + lab:>8s}" for _, lab in spatial) + f" {'all 32':>7s}")
    for sampler in SAMPLERS:
        def share(spec: dict[str, str]) -> float:  # mean over the scenes of the share that matches every label
            return float(np.mean([model.generate(str(s), spec, num=args.num, seed=k, sampler=sampler).accuracy() for k, s in enumerate(scenes)]))
        effort_only = np.mean([share(e) for e in efforts])
        per_spatial = [np.mean([share({g: lab, **e}) for e in efforts]) for g, lab in spatial]
        print(f"{sampler:12s} {effort_only:11.2f} " + " ".join(f"{v:8.2f}" for v in per_spatial) + f" {np.mean(per_spatial):7.2f}")


if __name__ == "__main__":
    main()
