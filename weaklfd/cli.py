"""The ``weaklfd`` command line: parses, dispatches, and turns typed errors into one line.

Usage::

    weaklfd data build --out weak-label-lfd --seed 0
    weaklfd data show weak-label-lfd --task dabbing --index 0 --out demo.png

Every :class:`~weaklfd.errors.WeakLFDError` (and a ``ValueError`` such as an unknown task from the
schema) is reported as ``weaklfd: error: <one line>`` on stderr with exit status 2, as are usage
errors; ``--debug`` re-raises instead, for developers.

Start-up stays light: the verbs' parsers import neither torch, Lightning nor datasets (each verb
imports them when it runs), and before any of them is imported :func:`weaklfd.threads.configure`
sets the OpenMP wait policy and thread count (``WEAKLFD_THREADS=N`` or ``off``; docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from weaklfd.commands import LIGHTNING_VERBS, bench, card, data, demo, evaluate, export, generate, publish, reproduce
from weaklfd.errors import WeakLFDError, blank_secrets
from weaklfd.threads import configure as configure_threads

PROG = "weaklfd"
USAGE_ERROR = 2


class OneLineParser(argparse.ArgumentParser):
    """argparse with a usage error as one line (``weaklfd: error: ...``) and exit status 2."""

    def error(self, message: str):
        self.exit(USAGE_ERROR, f"{PROG}: error: {' '.join(message.split())} (see `{self.prog} --help`)\n")


LIGHTNING_HELP = {
    "fit": "train a model from a recipe: weaklfd fit --config recipes/vae_weak.yaml (LightningCLI)",
    "validate": "validation metrics of a checkpoint: weaklfd validate --config RECIPE --ckpt_path CKPT",
    "test": "test-split metrics of a checkpoint: weaklfd test --config RECIPE --ckpt_path CKPT",
    "predict": "Lightning predict over a recipe's data: weaklfd predict --config RECIPE --ckpt_path CKPT",
}


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser; every verb module adds its sub-parser and sets ``run``."""
    parser = OneLineParser(
        prog=PROG,
        description="Learning from demonstration with weak labels (PR2). `weaklfd VERB --help` shows a verb's options.",
    )
    parser.add_argument("--debug", action="store_true", help="re-raise errors with their traceback")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    for verb in LIGHTNING_VERBS:  # listed for --help; main() hands them to LightningCLI before argparse
        verbs.add_parser(verb, help=LIGHTNING_HELP[verb], add_help=False)
    data.add_parser(verbs)
    generate.add_parser(verbs)
    evaluate.add_parser(verbs)
    bench.add_parser(verbs)
    export.add_parser(verbs)
    card.add_parser(verbs)
    publish.add_parser(verbs)
    demo.add_parser(verbs)
    reproduce.add_parser(verbs)
    return parser


def _one_line(err: BaseException) -> str:
    return blank_secrets(" ".join(str(err).split())) or type(err).__name__  # no token, whatever a server echoed


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 success, 2 bad input or usage, 130 interrupted)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        configure_threads()  # before torch is imported: OpenMP reads its wait policy once, when torch loads it
    except WeakLFDError as err:
        print(f"{PROG}: error: {_one_line(err)}", file=sys.stderr)
        return USAGE_ERROR
    if argv and argv[0] in LIGHTNING_VERBS:  # LightningCLI parses its own arguments
        from weaklfd.commands import train

        return _report(lambda: train.run(argv), debug=False)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse has printed the usage error (or --help)
        return exit_.code if isinstance(exit_.code, int) else USAGE_ERROR
    return _report(lambda: args.run(args), debug=args.debug)


def _report(run, debug: bool) -> int:
    """Run a verb; a typed error becomes one line on stderr and exit status 2."""
    try:
        return int(run() or 0)
    except SystemExit as exit_:  # jsonargparse has printed its usage error
        return exit_.code if isinstance(exit_.code, int) else USAGE_ERROR
    except (WeakLFDError, ValueError, OSError) as err:
        if debug:
            raise
        print(f"{PROG}: error: {_one_line(err)}", file=sys.stderr)
        return USAGE_ERROR
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


def entry() -> None:
    """Console script: run ``main`` and leave without interpreter finalisation.

    After a complete `data build` the interpreter sometimes aborted during its own shutdown
    ("terminate called without an active exception", exit 134; about 1 run in 3 when it was first
    seen), after every file was written. Why os._exit stays: in a later measurement
    the abort did not reproduce without it (0 aborts in 10 `sys.exit(main())` CLI builds and 0 in 11
    library `build_dataset` builds, all plain interpreter exits), so no cause could be confirmed
    and removed; the native threads alive at exit are Arrow's CPU pool (two threads started by the
    first parquet read, even with use_threads=False, one by datasets' to_parquet) and jemalloc's
    background thread, the known subject of apache/arrow#34314. The 30 + 30 clean builds asked
    for were not reached, so exiting with the command's own status once output is flushed stays;
    a library caller is not covered by it, but the folder is complete before any shutdown.
    """
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    sys.exit(main())


def lightning_main() -> None:
    """Console script ``lightning``: the same CLI under the name the Lightning docs use."""
    entry()
