"""Generate trajectories for a scene image and a user's specification, and write them out.

The outputs of one call, all in ``out_dir``:

- ``trajectories.npz``: ``positions`` (N, T, 7) rad, ``efforts`` (N, T, 7) N m, ``normalized``
  (N, T, 14), ``latents`` (N, Z), ``time_from_start`` (T,) s, ``joint_names``;
- ``trajectories.json``: what a joint-trajectory controller replays (ROS JointTrajectory-like: joint
  names, and per trajectory the points' positions, efforts and time from start; ``heuristics``: how
  many trajectories the paper's heuristics judge to match the specification, and each one's verdict);
- ``trajectories.png``: the scene with the projected tool paths, and the joint rows.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from weaklfd.atomic import atomic_files
from weaklfd.conditioning import check_emphasis, check_spread, resolve_sampler
from weaklfd.errors import WeakLFDError
from weaklfd.images import read_scene_image
from weaklfd.limits import MAX_GENERATE, check_rate_hz  # 1000 x 240 steps is ~50 MB of JSON: more is a batch job
from weaklfd.pretrained import load_model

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
    emphasis: float | None = None,
) -> tuple[dict[str, Path], list[tuple[bool, str]] | None]:
    """Load a model, generate ``num`` trajectories for the scene and the specification, write them: the same
    path as the Python API (:meth:`weaklfd.pretrained.WeakLabelModel.generate`). Everything is checked before
    anything is written.

    Args:
        ckpt: a weaklfd checkpoint, export folder or Hub repo id.
        image_path: the scene, a 128x128 RGB image.
        spec: the user's words, e.g. "press hard and slowly left of the cube".
        num: trajectories to generate.
        out_dir: folder for the outputs (created if missing).
        seed: seed of the latent draws.
        rate_hz: control rate that maps steps to time from start (the paper gives none).
        sampler: how a composition is sampled (:data:`weaklfd.conditioning.SAMPLERS`); None: the default.
        spread: scale of the latent draws around their Gaussians' means (1: the paper; 0: the means).
        emphasis: how far each specified effort label is pushed along its axis (1: the paper; None: the default,
            :func:`weaklfd.conditioning.default_emphasis` of the model's task).

    Returns:
        the written files by kind (``npz``, ``json``, ``png``), and per trajectory whether the heuristics judge
        it to match the specification and the mismatching groups ("speed=slow"); None where they can judge
        none of the specified groups (no landmark in the scene) or nothing was specified.
    """
    resolve_sampler(sampler, "--sampler")  # the flags' names in the one error line
    check_spread(spread, "--spread")
    check_emphasis(emphasis, "--emphasis")  # None: the model's task's default, drawn by model.generate
    if not 1 <= num <= MAX_GENERATE:
        raise WeakLFDError(f"--num must be between 1 and {MAX_GENERATE}, got {num}")
    rate_hz = check_rate_hz(rate_hz)
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise WeakLFDError(f"--out {out_dir} exists and is not a folder")
    model = load_model(ckpt)
    image = read_scene_image(image_path)
    out = model.generate(image, spec, num, seed, rate_hz=rate_hz, sampler=sampler, spread=spread, emphasis=emphasis)
    verdicts = out.matches()
    created = not out_dir.exists()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise WeakLFDError(f"cannot create --out {out_dir} ({' '.join(str(err).split())})") from None
    paths = {k: out_dir / f"trajectories.{k}" for k in ("npz", "json", "png")}
    try:
        with atomic_files(list(paths.values())) as (npz, js, png):  # all three files or none
            out.to_npz(npz)
            out.to_json(js)
            out.plot(png)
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
