"""The result of one generation call: trajectories with their scene, JSON/NPZ/PNG writers and verdicts.

:meth:`weaklfd.pretrained.WeakLabelModel.generate` returns a :class:`GeneratedTrajectories`; a
notebook then calls ``out.to_json("t.json")``, ``out.plot()`` or ``out.verdicts()``. The JSON has the
shape ``weaklfd generate`` writes (what a joint-trajectory controller replays: joint names, and per
trajectory the points' positions, efforts and time from start), plus each trajectory's heuristic
verdict.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from PIL import Image

from weaklfd.atomic import atomic_path
from weaklfd.conditioning import draws_note
from weaklfd.errors import WeakLFDError
from weaklfd.metrics import HeuristicLabeler
from weaklfd.metrics import heuristics as h
from weaklfd.metrics.segmentation import object_centroids
from weaklfd.plots import JudgedPoints, trajectories_figure
from weaklfd.schema import JOINT_NAMES, task_schema


def _write_atomic(path: Path, write) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        write(tmp)
    return path


def scene_landmarks(image: np.ndarray, task: str) -> np.ndarray | None:
    """(n_objects, 2) pixel centres of the task's objects by colour segmentation; None if one is not found."""
    try:
        return object_centroids(image, task_schema(task).objects)
    except ValueError:  # no pixels of that colour: an uploaded scene without the object
        return None


@dataclass
class GeneratedTrajectories:
    """N generated trajectories for one scene and one specification.

    Attributes:
        task: ``dabbing`` or ``pouring``.
        spec: the specification as the user wrote it.
        labels: group -> label it was read as.
        image: (128, 128, 3) uint8 RGB scene.
        positions: (N, T, 7) joint angles, rad.
        efforts: (N, T, 7) joint efforts, N m.
        normalized: (N, T, 14) the decoder's output in [-1, 1].
        latents: (N, Z) the latent draws.
        effort_min: (7,) the training data's effort minimum per joint (N m), for the heuristics.
        effort_max: (7,) the training data's effort maximum per joint (N m).
        seed: seed of the latent draws.
        rate_hz: control rate that maps steps to time from start.
        sampler: how a composition was sampled (:data:`weaklfd.conditioning.SAMPLERS`).
        spread: the latent draws' spread (1: the paper's).
        emphasis: the specified labels' emphasis (1: the paper's).
    """

    task: str
    spec: str
    labels: dict[str, str]
    image: np.ndarray
    positions: np.ndarray
    efforts: np.ndarray
    normalized: np.ndarray
    latents: np.ndarray
    effort_min: np.ndarray
    effort_max: np.ndarray
    seed: int = 0
    rate_hz: float = 10.0
    sampler: str | None = None
    spread: float = 1.0
    emphasis: float = 1.0
    _classes: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)  # heuristic_classes, once

    def __len__(self) -> int:
        return len(self.positions)

    @property
    def time_from_start(self) -> np.ndarray:
        """(T,) seconds of every step at ``rate_hz``."""
        return np.arange(self.positions.shape[1]) / self.rate_hz

    # ----------------------------------------------------------------------------- verdicts
    def heuristic_classes(self) -> np.ndarray:
        """(N, G) heuristic class of every group per trajectory (appendix B heuristics); -1 for
        spatial groups when the scene's object cannot be segmented. Computed once (verdicts, the JSON record and
        the picture all read it)."""
        if self._classes is not None:
            return self._classes.copy()
        schema = task_schema(self.task)
        landmarks = scene_landmarks(self.image, self.task)
        found = landmarks is not None
        if landmarks is None:
            landmarks = np.zeros((len(schema.objects), 2), np.float32)
        labeler = HeuristicLabeler(self.task, torch.from_numpy(self.effort_min), torch.from_numpy(self.effort_max))
        object_px = torch.from_numpy(landmarks).double()[None].expand(len(self), -1, -1)
        classes = labeler(torch.from_numpy(self.positions).double(), torch.from_numpy(self.efforts).double(), object_px).numpy()
        if not found:
            for j, group in enumerate(schema.groups):
                if group.name in ("lateral", "depth", "cup"):  # judged against the segmented objects
                    classes[:, j] = -1
        self._classes = classes
        return classes.copy()

    def verdicts(self) -> list[dict]:
        """Per trajectory, for every specified group: the wanted label, the heuristic's label and
        whether they match (``ok`` is None where the heuristic cannot judge, e.g. no cube found)."""
        schema = task_schema(self.task)
        classes = self.heuristic_classes()
        rows = []
        for k in range(len(self)):
            row = {}
            for name, wanted in self.labels.items():
                j = schema.group_index(name)
                c = int(classes[k, j])
                seen = schema.groups[j].labels[c] if c >= 0 else None
                row[name] = {"wanted": wanted, "heuristic": seen, "ok": None if seen is None else seen == wanted}
            rows.append(row)
        return rows

    def accuracy(self) -> float | None:
        """Fraction of trajectories whose heuristic labels match every specified label that the
        heuristics can judge (None if they can judge none, e.g. only spatial labels and no cube)."""
        rows = [[v["ok"] for v in row.values() if v["ok"] is not None] for row in self.verdicts()]
        judged = [all(oks) for oks in rows if oks]
        return sum(judged) / len(judged) if judged else None

    def matches(self) -> list[tuple[bool, str]] | None:
        """Per trajectory: whether the heuristics find every specified group they can judge as specified, and the
        mismatching groups ("speed=slow, force=soft"); None where they can judge none (no landmark, or no label)."""
        rows = self.verdicts()
        if not rows or all(v["ok"] is None for row in rows for v in row.values()):
            return None
        return [(all(v["ok"] is not False for v in row.values()), ", ".join(f"{g}={v['heuristic']}" for g, v in row.items() if v["ok"] is False))
                for row in rows]

    def unjudged(self) -> list[str]:
        """Specified groups the heuristics cannot judge on this scene (its object was not found)."""
        rows = self.verdicts()
        return [name for name in self.labels if rows and rows[0][name]["ok"] is None]

    # ----------------------------------------------------------------------------- writers
    def record(self) -> dict:
        """The JSON record: what ``weaklfd generate`` writes, plus each trajectory's verdict."""
        time_s = self.time_from_start
        verdicts = self.verdicts()
        matches = self.matches()
        return {
            "task": self.task,
            "spec": self.spec,
            "labels": self.labels,
            "seed": self.seed,
            "sampler": self.sampler,
            "spread": self.spread,
            "emphasis": self.emphasis,
            "rate_hz": self.rate_hz,
            **({"heuristics": {"matched": sum(ok for ok, _ in matches), "of": len(matches), "mismatches": [n for _, n in matches]}}
               if matches is not None else {}),
            "joint_names": list(JOINT_NAMES),
            "units": {"positions": "rad", "efforts": "N m", "time_from_start": "s"},
            "trajectories": [
                {
                    "heuristic": verdict,
                    "points": [
                        {"positions": p.round(6).tolist(), "efforts": e.round(4).tolist(), "time_from_start": round(float(t), 6)}
                        for p, e, t in zip(pos, eff, time_s)
                    ],
                }
                for pos, eff, verdict in zip(self.positions, self.efforts, verdicts)
            ],
        }

    def to_json(self, path: str | Path | None = None) -> str | Path:
        """The JSON text; written to ``path`` (atomically) and the path returned when one is given."""
        try:
            text = json.dumps(self.record(), allow_nan=False)  # strict JSON: a reader of JSON need not know NaN
        except ValueError:
            raise WeakLFDError("the generated trajectories hold NaN or inf; nothing is written (the model's "
                               "output overflowed)") from None
        if path is None:
            return text
        return _write_atomic(Path(path), lambda p: p.write_text(text))

    def to_npz(self, path: str | Path) -> Path:
        """``positions``, ``efforts``, ``normalized``, ``latents``, ``time_from_start``, ``joint_names``."""
        arrays = dict(positions=self.positions, efforts=self.efforts, normalized=self.normalized, latents=self.latents)
        return _write_atomic(Path(path), lambda p: np.savez(p, **arrays, time_from_start=self.time_from_start, joint_names=np.array(JOINT_NAMES)))

    def title(self) -> str:
        accuracy = self.accuracy()
        verdict = "" if accuracy is None else f"; heuristics agree for {round(accuracy * len(self))}/{len(self)}"
        labels = ", ".join(f"{g}={l}" for g, l in self.labels.items())

        note = draws_note({"spread": self.spread, "emphasis": self.emphasis})
        return f'{self.task}: "{self.spec}" -> {labels} ({len(self)} samples, seed {self.seed}{note}{verdict})'

    def judged_points(self) -> JudgedPoints:
        """Where the heuristics judge each trajectory's spatial label, as :func:`~weaklfd.plots.plot_trajectories`
        marks it: dabbing's dab (the tool's lowest point); pouring's pour point (the tool in its held tilt)
        dropped to the cups' rim height, the height at which :func:`~weaklfd.metrics.heuristics.cup_class`
        compares it with the cups, with the tool itself above it. The objects are the segmented centres the
        heuristics compare with."""
        labeler = HeuristicLabeler(self.task, torch.from_numpy(self.effort_min), torch.from_numpy(self.effort_max))
        camera = labeler.camera  # the verdicts' own camera
        q = torch.from_numpy(self.positions).double()  # (N, T, 7)
        landmarks = scene_landmarks(self.image, self.task)
        objects = {} if landmarks is None else {name: (float(u), float(v)) for name, (u, v) in zip(task_schema(self.task).objects, landmarks)}
        if self.task == "dabbing":
            return JudgedPoints(h.dab_pixels(q, labeler.arm, camera).numpy(), "dab point (the tool's lowest point)", objects=objects)
        tool = h.pour_at(q, labeler.arm, labeler.thresholds)[:, :3, 3]  # (N, 3) the tool in the pour
        rim = tool.clone()
        rim[:, 2] = labeler.rim_z
        return JudgedPoints(camera.project(rim)[0].numpy(), f"pour point (held tilt), at the rim height {labeler.rim_z:g} m",
                            tool_points=camera.project(tool)[0].numpy(), objects=objects)

    def figure(self):
        """The matplotlib Figure :meth:`plot` draws: the scene with the projected tool paths and the joint
        rows. Where the heuristics can judge the specification, each sample is numbered from 1 at its
        judged point (:meth:`judged_points`), a green circle where it meets every specified label and a
        red cross where it misses one, with a legend and the misses listed under the scene."""
        marks = self.matches()
        judged = self.judged_points() if marks is not None else None
        return trajectories_figure(self.image, self.positions, self.efforts, title=self.title(), verdicts=marks, judged=judged)

    def plot(self, path: str | Path | None = None):
        """:meth:`figure` as a PIL image (shown by a notebook); also written as a PNG to ``path`` (atomically)
        when one is given."""
        buffer = io.BytesIO()
        self.figure().savefig(buffer, format="png", dpi=100)
        if path is not None:
            _write_atomic(Path(path), lambda p: p.write_bytes(buffer.getvalue()))
        buffer.seek(0)
        with Image.open(buffer) as im:
            return im.copy()
