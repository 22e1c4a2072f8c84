"""The command line the diagnosis scripts share: ``script.py CKPT [CKPT ...] [--data DIR]``, one torch thread."""

from __future__ import annotations

import argparse
from pathlib import Path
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


def share_in_scenes(module, labeler, scenes, draw: Callable[[], torch.Tensor], spec: dict[int, int]) -> float:
    """The share of the latents ``draw()`` gives in each scene (a fresh draw per scene), decoded there and
    judged as every label of ``spec`` (group -> label), averaged over the scenes."""
    import numpy as np

    hits = []
    for sc in scenes:
        z = draw()
        y = judged(module, labeler, module.decode(z, module.image_encoder(sc.image[None]).expand(len(z), -1)), sc.landmarks[None].expand(len(z), -1, -1))
        hits.append(np.all([y[:, j].numpy() == l for j, l in spec.items()], axis=0).mean())
    return float(np.mean(hits))


def run_datamodule(ckpt, data: str | None = None):
    """``(config, datamodule)`` of the run a checkpoint belongs to: its config.yaml (two folders up) and the
    WeakLabelDataModule of its data settings, set up for fitting; ``data`` replaces the dataset folder."""
    import yaml

    from datamodules import WeakLabelDataModule

    config = yaml.safe_load((Path(ckpt).parents[1] / "config.yaml").read_text())
    settings = dict(config["data"])
    if data is not None:
        settings["path"] = data
    dm = WeakLabelDataModule(**settings)
    dm.setup("fit")
    return config, dm


def callback_args(config: dict) -> dict:
    """The LabelGaussianCallback's arguments in a run's config.yaml."""
    return next(c.get("init_args", {}) for c in config["trainer"]["callbacks"] if c["class_path"].endswith("LabelGaussianCallback"))


def rewrite_args(doc: str) -> argparse.Namespace:
    """``script.py CKPT OUT [--data DIR]`` (the scripts that write a changed copy of a checkpoint), one torch thread."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("ckpt", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("--data", default=None, help="dataset folder (default: the run's config.yaml data.path)")
    args = p.parse_args()
    torch.set_num_threads(1)
    return args
