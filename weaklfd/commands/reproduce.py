"""``weaklfd reproduce``: the paper's study (train every variant and seed, evaluate, tables, figures).

    weaklfd reproduce --task dabbing --out results/dabbing --epochs 100 --seeds 0 1 2
    weaklfd reproduce --task dabbing --out results/dabbing --epochs 100 --no-train    # re-summarise only
    weaklfd reproduce --task dabbing --out results/dabbing --epochs 100 --reevaluate  # evaluate again

A finished run is reused, an interrupted one resumed from its last.ckpt, a current evaluation
reused; see ``weaklfd.reproduce``.
"""

from __future__ import annotations

import argparse
import os

from weaklfd.limits import check_count


def add_parser(verbs: argparse._SubParsersAction) -> None:
    from weaklfd.provenance import VARIANTS

    p = verbs.add_parser("reproduce", help="the paper's study: train, evaluate, tables.md, metrics.json, figures")
    p.add_argument("--task", default="dabbing", choices=("dabbing", "pouring"), help="the task's study (default dabbing)")
    p.add_argument("--out", default=None, help="study folder (default results/<task>)")
    p.add_argument("--epochs", default="100", help="training epochs of every run, 1 .. 10000 (default 100, the paper's)")
    p.add_argument("--seeds", nargs="+", default=["0"], help="training seeds, each 0 .. 2**32-1 (default 0)")
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS, metavar="VARIANT",
                   help=f"recipes to run (default all: {' '.join(VARIANTS)})")
    p.add_argument("--data", default="weak-label-lfd", help="dataset folder (default weak-label-lfd)")
    p.add_argument("--num", default="1000", help="evaluation trajectories per scene and label, 1 .. 10000 (default 1000, the paper's)")
    p.add_argument("--eval-seed", default="0", help="seed of the evaluation's latent draws, 0 .. 2**32-1 (default 0)")
    p.add_argument("--spread", default="1", help="scale of the evaluation's latent draws around their Gaussians' means "
                   "(1, the default: the paper's sampling)")
    p.add_argument("--emphasis", default=None, help="how far the evaluation pushes each specified effort label along its "
                   "axis away from its group's other labels (1: the paper's sampling; default the project's measured choice, "
                   "1.25 for dabbing and 1.5 for pouring)")
    cpus = os.cpu_count() or 1
    # measured on the 2-core machine: two 1-thread trainings side by side beat one 2-thread training
    p.add_argument("--jobs", default=str(max(1, min(2, cpus))), help=f"runs at the same time, 1 .. 64 (default {max(1, min(2, cpus))}: one per core, at most two)")
    p.add_argument("--threads", default=None, help="torch threads per run (default: cores / jobs)")
    p.add_argument("--recipes", default=None, help="recipes folder (default ./recipes)")
    p.add_argument("--no-train", action="store_true", help="only evaluate and summarise the runs that are finished")
    p.add_argument("--reevaluate", action="store_true", help="evaluate again even where metrics.json is current (a recorded run, one without its checkpoint, is trained again)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from rich.console import Console

    from weaklfd.limits import MAX_EVALUATE
    from weaklfd.reproduce import reproduce

    seed_max = 2**32 - 1

    console = Console(soft_wrap=True)  # log paths stay on one line
    jobs = check_count(args.jobs, "--jobs", 64)
    threads = check_count(args.threads, "--threads", 1024) if args.threads is not None else max(1, (os.cpu_count() or 1) // jobs)
    reproduce(
        task=args.task, out=args.out or f"results/{args.task}", epochs=check_count(args.epochs, "--epochs", 10_000),
        seeds=[check_count(s, "--seeds", seed_max, minimum=0) for s in args.seeds], variants=args.variants, data=args.data,
        num=check_count(args.num, "--num", MAX_EVALUATE), eval_seed=check_count(args.eval_seed, "--eval-seed", seed_max, minimum=0),
        parallel=jobs,
        threads=threads, recipes_dir=args.recipes, train=not args.no_train, reevaluate=args.reevaluate,
        figures=not args.no_figures, report=lambda line: console.print(line, highlight=False), spread=args.spread,
        emphasis=args.emphasis,
    )
    return 0
