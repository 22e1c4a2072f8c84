"""The command line the diagnosis scripts share: ``script.py CKPT [CKPT ...] [--data DIR]``, one torch thread."""

from __future__ import annotations

import argparse
from collections.abc import Callable

import torch


def run(diagnose: Callable[[str, str], None], doc: str) -> None:
    """Parse ``CKPT ... --data DIR`` and call ``diagnose(ckpt, data)`` for each checkpoint."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("ckpt", nargs="+")
    p.add_argument("--data", default="weak-label-lfd")
    args = p.parse_args()
    torch.set_num_threads(1)
    for ckpt in args.ckpt:
        diagnose(ckpt, args.data)


def load(ckpt: str, data: str, *splits: str) -> tuple:
    """``(module in eval mode, its schema, its heuristics, *demos)``: one ``load_demos`` per split, in the module's ranges."""
    from weaklfd.checkpoint import load_module
    from weaklfd.evaluation import load_demos, make_labeler

    m = load_module(ckpt)
    m.eval()
    return (m, m.schema, make_labeler(m), *(load_demos(data, m.schema, split, m.channel_min, m.channel_max) for split in splits))


def judged(module, labeler, trajectories: torch.Tensor, landmarks: torch.Tensor) -> torch.Tensor:
    """(N, G) heuristic labels of normalised trajectories (N, T, 14), judged against ``landmarks`` (N, objects, 2)."""
    positions, efforts = module.denormalize(trajectories)
    return labeler(positions.double(), efforts, landmarks)
