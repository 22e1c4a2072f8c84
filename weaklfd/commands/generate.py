"""``weaklfd generate``: trajectories for a scene and a specification, as NPZ, JSON and PNG.

    weaklfd generate --ckpt runs/vae_weak/version_0/checkpoints/last.ckpt --image scene.png \
        --spec "press hard and slowly left of the cube" --num 5 --out generated/
"""

from __future__ import annotations

import argparse


from weaklfd.console import cli_console
from weaklfd.commands.data import seed_type


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("generate", help="generate trajectories from a label or a composition of labels")
    p.add_argument("--ckpt", required=True, help="a weaklfd checkpoint (.ckpt) or an export folder (weaklfd export, e.g. models/dabbing)")
    p.add_argument("--image", required=True, help="the scene: a 128x128 RGB image")
    p.add_argument("--spec", required=True, help='what to do, e.g. "press softly and slowly behind the cube"')
    p.add_argument("--num", type=int, default=5, help="trajectories to generate, 1 .. 1000 (default 5)")
    p.add_argument("--out", default="generated", help="output folder (default generated/)")
    p.add_argument("--seed", type=seed_type, default=0, help="seed of the latent draws, 0 .. 2**32-1")
    p.add_argument("--sampler", default=None, help="how a composition of labels is sampled: paper (Algorithm 2), "
                   "conditional, product, marginal or mixture (default: the project's measured choice for the task: "
                   "marginal for dabbing, mixture for pouring)")
    p.add_argument("--spread", default="1", help="scale of the latent draws around their Gaussians' means: 1 (default) "
                   "the paper's sampling, 0 the label's typical trajectories only (one per combination of the how labels left out)")
    p.add_argument("--emphasis", default=None, help="how far each specified effort label (force, duration, speed) is pushed along its concept axis away from the group's other labels: 1 the paper's sampling; default (measured) 1.25, a quarter as far again, for dabbing and 1.5 for pouring's amount; pouring's cup and side and dabbing's where are not pushed")
    p.add_argument("--rate-hz", type=float, default=10.0, help="control rate in Hz that maps steps to time from start, 0.001 .. 100000 (default 10.0)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from weaklfd.generation import generate_files, verdict_line

    paths, verdicts = generate_files(args.ckpt, args.image, args.spec, args.num, args.out, args.seed, args.rate_hz, sampler=args.sampler, spread=args.spread,
                           emphasis=args.emphasis)
    console = cli_console()
    for kind, path in paths.items():
        console.print(f"wrote {kind}: {path}")
    if verdicts is not None:  # the paper's appendix-B heuristics, as the evaluation judges
        console.print(verdict_line(verdicts), highlight=False, soft_wrap=True)
    return 0
