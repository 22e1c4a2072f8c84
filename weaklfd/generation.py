"""Generate trajectories for a scene image and a user's specification, and write them out.

The outputs of one call, all in ``out_dir``:

- ``trajectories.npz``: ``positions`` (N, T, 7) rad, ``efforts`` (N, T, 7) N m, ``normalized``
  (N, T, 14), ``latents`` (N, Z), ``time_from_start`` (T,) s, ``joint_names``;
- ``trajectories.json``: what a joint-trajectory controller replays (ROS JointTrajectory-like: joint
  names, and per trajectory the points' positions, efforts and time from start; ``heuristics``: how
  many trajectories the paper's heuristics judge to match the specification, and each one's mismatches);
- ``trajectories.png``: the scene with the projected tool paths, and the joint rows.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import cv2
import numpy as np
import torch

from weaklfd.atomic import atomic_files
from weaklfd.checkpoint import load_module
from weaklfd.errors import WeakLFDError
from weaklfd.plots import plot_trajectories
from weaklfd.schema import IMAGE_SIZE, JOINT_NAMES
from weaklfd.spec import parse_spec, spec_to_indices

MAX_NUM = 1000  # trajectories per call: 1000 x 240 steps is ~50 MB of JSON; more is a batch job, not a CLI call


class ImageError(WeakLFDError, ValueError):
    """A scene image that is missing, unreadable, or not 128x128 RGB."""


def read_scene_image(path: str | Path) -> np.ndarray:
    """(128, 128, 3) uint8 RGB from an image file; ImageError otherwise."""
    path = Path(path)
    if not path.is_file():
        raise ImageError(f"scene image {path} does not exist")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ImageError(f"{path} is not an image OpenCV can read")
    if image.shape[:2] != (IMAGE_SIZE, IMAGE_SIZE):
        raise ImageError(f"scene image {path} is {image.shape[1]}x{image.shape[0]}, expected {IMAGE_SIZE}x{IMAGE_SIZE}")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)



def generate_files(
    ckpt: str | Path,
    image_path: str | Path,
    spec: str,
    num: int = 5,
    out_dir: str | Path = "generated",
    seed: int = 0,
    rate_hz: float = 10.0,
    sampler: str | None = None,
    spread: float = 1.0,
    emphasis: float = 1.0,
) -> tuple[dict[str, Path], list[tuple[bool, str]] | None]:
    """Load a model, read the scene and the specification, generate ``num`` trajectories, write them.

    Everything is checked before anything is written.

    Returns:
        the written files by kind (``npz``, ``json``, ``png``), and the heuristics' verdict per
        trajectory (does it match the specification, and the mismatching groups, as
        :func:`weaklfd.evaluation.judge`); None where the scene shows no landmark to judge by.

    Args:
        ckpt: a weaklfd checkpoint.
        image_path: the scene, a 128x128 RGB image.
        spec: the user's words, e.g. "press hard and slowly left of the cube".
        num: trajectories to generate.
        out_dir: folder for the outputs (created if missing).
        seed: seed of the latent draws.
        rate_hz: control rate that maps steps to time from start (the paper gives none).
        sampler: how a composition is sampled (:data:`weaklfd.conditioning.SAMPLERS`); None: the default.
        spread: scale of the latent draws around their Gaussians' means (1: the paper; 0: the means).
        emphasis: how far each specified label is pushed along its axis (1: the paper; :mod:`weaklfd.conditioning`).
    """
    from weaklfd.conditioning import check_emphasis, check_spread, resolve_sampler
    from weaklfd.figures import draws_note

    sampler = resolve_sampler(sampler, "--sampler")
    spread = check_spread(spread, "--spread")
    emphasis = check_emphasis(emphasis, "--emphasis")
    if not 1 <= num <= MAX_NUM:
        raise WeakLFDError(f"--num must be between 1 and {MAX_NUM}, got {num}")
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise WeakLFDError(f"--rate-hz must be a positive number, got {rate_hz}")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise WeakLFDError(f"--out {out_dir} exists and is not a folder")
    module = load_module(ckpt)
    image = read_scene_image(image_path)
    words = parse_spec(spec, module.schema)
    indices = spec_to_indices(words, module.schema)
    out = module.generate(torch.from_numpy(image).permute(2, 0, 1).float() / 255.0, indices, num, seed, sampler=sampler, spread=spread, emphasis=emphasis)
    positions, efforts = out["positions"].numpy(), out["efforts"].numpy()
    time_s = np.arange(positions.shape[1]) / rate_hz

    created = not out_dir.exists()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise WeakLFDError(f"cannot create --out {out_dir} ({' '.join(str(err).split())})") from None
    paths = {k: out_dir / f"trajectories.{k}" for k in ("npz", "json", "png")}
    arrays = dict(positions=positions, efforts=efforts, normalized=out["normalized"].numpy(), latents=out["c"].numpy())
    record = {
        "task": module.schema.task,
        "spec": spec,
        "labels": words,
        "seed": seed,
        "sampler": sampler,
        "spread": spread,
        "emphasis": emphasis,
        "rate_hz": rate_hz,
        "joint_names": list(JOINT_NAMES),
        "units": {"positions": "rad", "efforts": "N m", "time_from_start": "s"},
        "trajectories": [
            {"points": [
                {"positions": p.round(6).tolist(), "efforts": e.round(4).tolist(), "time_from_start": round(float(t), 6)}
                for p, e, t in zip(pos, eff, time_s)
            ]}
            for pos, eff in zip(positions, efforts)
        ],
    }
    try:  # the heuristics need the landmark in the image; a scene without one is drawn unmarked
        from weaklfd.evaluation import judge

        verdicts = judge(module, image, out["positions"], out["efforts"], indices) if indices else None
    except ValueError:
        verdicts = None
    if verdicts is not None:
        record["heuristics"] = {"matched": sum(ok for ok, _ in verdicts), "of": len(verdicts), "mismatches": [note for _, note in verdicts]}
    title = f"{module.schema.task}: \"{spec}\" -> " + ", ".join(f"{g}={l}" for g, l in words.items()) + f" ({num} samples{draws_note(record)})"
    try:
        with atomic_files(list(paths.values())) as (npz, js, png):  # all three files or none
            np.savez(npz, **arrays, time_from_start=time_s, joint_names=np.array(JOINT_NAMES))
            js.write_text(json.dumps(record))
            plot_trajectories(image, positions, efforts, title=title, out_path=png, verdicts=verdicts)
    except OSError as err:
        if created:
            _remove_if_empty(out_dir)
        raise WeakLFDError(f"cannot write the outputs in {out_dir} ({' '.join(str(err).split())})") from None
    except BaseException:
        if created:
            _remove_if_empty(out_dir)
        raise
    return paths, verdicts


def verdict_line(verdicts: list[tuple[bool, str]]) -> str:
    """One line of what the heuristics judged: how many trajectories match, and how often each mismatch occurs.

    Example:
        >>> verdict_line([(True, ""), (False, "force=soft"), (False, "force=soft, speed=fast")])
        'heuristics: 1/3 match the specification; judged otherwise: force=soft 2, speed=fast 1'
    """
    counts = Counter(part for ok, note in verdicts if not ok for part in note.split(", ") if part)
    line = f"heuristics: {sum(ok for ok, _ in verdicts)}/{len(verdicts)} match the specification"
    return line + ("; judged otherwise: " + ", ".join(f"{k} {n}" for k, n in counts.most_common()) if counts else "")


def _remove_if_empty(folder: Path) -> None:
    try:
        folder.rmdir()
    except OSError:
        pass
