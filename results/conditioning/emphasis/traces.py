"""What emphasis does to a composition: the press signal of `hard long fast` draws, emphasis 1 against 1.5.

Draws 30 trajectories of the composition (product sampler, ``--spread``) on the first held-out scene
at each emphasis and plots the two heuristic joints' efforts (normalised) over time, shoulder lift
above and upper-arm roll below, with the training demonstrations the simulator intended hard, long
and fast in grey, the speed heuristic's step 80 and the soft/hard thresholds (``DabbingThresholds``:
hard when the lift exceeds 0.5 or the roll falls below -0.5). Prints the heuristics' verdicts.

    python results/conditioning/emphasis/traces.py CKPT --data /work/data-n50 --out FIG.png [--spread 0.5]

SIMULATED data.
"""

from __future__ import annotations

import argparse

import torch
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from weaklfd.checkpoint import load_module
from weaklfd.evaluation import held_out_scenes, load_demos, make_labeler
from weaklfd.metrics import heuristics as h

TH = h.DabbingThresholds()
COMBO = {"force": 1, "duration": 1, "speed": 1}  # hard long fast


@torch.no_grad()
def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ckpt")
    p.add_argument("--data", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--spread", type=float, default=0.5)
    args = p.parse_args()
    m = load_module(args.ckpt)
    m.eval()
    s, lab = m.schema, make_labeler(m)
    spec = {s.group_index(g): l for g, l in COMBO.items()}
    scene = held_out_scenes(load_demos(args.data, s, "test", m.channel_min, m.channel_max), s)[0]
    train = load_demos(args.data, s, "train", m.channel_min, m.channel_max)
    intended = torch.from_numpy((train.true_labels[:, list(spec)] == list(spec.values())).all(1))
    demo_e = lab.normalize_efforts(m.denormalize(train.trajectories[intended])[1])
    fig = Figure(figsize=(10, 6.4))
    FigureCanvasAgg(fig)
    grid = fig.subplots(2, 2, sharex=True, sharey="row")
    joints = ((h.SHOULDER_LIFT, TH.soft_lift_max, "shoulder lift"), (h.UPPER_ARM_ROLL, TH.soft_roll_min, "upper-arm roll"))
    for col, emphasis in enumerate((1.0, 1.5)):
        gen = m.generate(scene.image, spec, 30, seed=0, sampler="product", spread=args.spread, emphasis=emphasis)
        e = lab.normalize_efforts(gen["efforts"])
        pred = lab(gen["positions"].double(), gen["efforts"], scene.landmarks[None].expand(30, -1, -1))[:, list(spec)]
        ok = (pred == torch.tensor(list(spec.values()))).all(1)
        print(f"emphasis {emphasis:g}: all three {float(ok.float().mean()):.2f}; hard {float((pred[:, 0] == 1).float().mean()):.2f}, "
              f"long {float((pred[:, 1] == 1).float().mean()):.2f}, fast {float((pred[:, 2] == 1).float().mean()):.2f}; "
              f"peak step median {float(h.steps_to_peak(e).median()):.0f}, held steps median {float(h.held_steps(e).median()):.0f}")
        for (joint, threshold, name), ax in zip(joints, grid[:, col]):
            for row in demo_e[:, :, joint]:
                ax.plot(row.numpy(), color="0.8", lw=0.6)
            for row, good in zip(e[:, :, joint], ok):
                ax.plot(row.numpy(), color="tab:blue" if good else "tab:red", lw=0.8)
            ax.axvline(TH.slow_steps, color="k", ls=":", lw=0.8)
            ax.axhline(threshold, color="k", ls="--", lw=0.6)
            if col == 0:
                ax.set_ylabel(f"{name} effort (normalised)")
        grid[0, col].set_title(f"hard long fast, spread {args.spread:g}, emphasis {emphasis:g}: {float(ok.float().mean()):.2f} match", fontsize=9)
        grid[1, col].set_xlabel("step")
    fig.suptitle("SIMULATED: blue judged hard+long+fast, red not; grey: training demos intended so; dotted: step 80; dashed: the hard thresholds", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
