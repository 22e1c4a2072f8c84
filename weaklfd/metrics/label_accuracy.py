"""Single-label conditioning scores (paper, "Conditioning on a Single Label").

``HeuristicLabeler`` turns trajectories into the heuristic class of every concept group; the
metrics then score those classes against the conditioned-on labels: accuracy per label, and for the
spatial labels the mean distance (normalised pixels) between the dab and the landmark over the
misclassified trajectories. Logic is functional (``_x_update`` -> sufficient statistics,
``_x_compute`` -> values); the Metric classes only hold summed states, so they work under DDP.
"""

from __future__ import annotations

import torch
from torch import Tensor
from torchmetrics import Metric

from weaklfd.metrics import heuristics as h
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import TaskSchema, task_schema

SPATIAL = "spatial"  # LabelGroup.modality of the groups the landmark MAE is reported for


def label_index(schema: TaskSchema, modality: str | None = None) -> Tensor:
    """(G, L) flat label id of each (group, class): ids count over the groups of ``modality`` (all
    groups if None) in schema order; -1 for other groups and for padding where a group has < L labels."""
    width = max(len(g.labels) for g in schema.groups)
    index = torch.full((len(schema.groups), width), -1, dtype=torch.long)
    next_id = 0
    for j, group in enumerate(schema.groups):
        if modality is None or group.modality == modality:
            index[j, : len(group.labels)] = torch.arange(next_id, next_id + len(group.labels))
            next_id += len(group.labels)
    return index


def label_words(schema: TaskSchema, modality: str | None = None) -> tuple[str, ...]:
    """The label words in flat-id order of ``label_index(schema, modality)``."""
    return tuple(w for g in schema.groups if modality is None or g.modality == modality for w in g.labels)


def _per_label_ids(target: Tensor, flat_index: Tensor) -> Tensor:
    """(B, G) targets (-1 = none) -> (B, G) flat label ids, -1 where unspecified or not indexed."""
    if target.ndim != 2 or target.shape[1] != flat_index.shape[0]:
        raise ValueError(f"expected targets of shape (B, {flat_index.shape[0]}), got {tuple(target.shape)}")
    if bool((target >= flat_index.shape[1]).any()) or bool((target < -1).any()):
        raise ValueError(f"target classes must lie in -1..{flat_index.shape[1] - 1}")
    groups = torch.arange(flat_index.shape[0], device=target.device).expand_as(target)  # (B, G)
    ids = flat_index.to(target.device)[groups, target.clamp(min=0)]
    return torch.where(target >= 0, ids, torch.full_like(ids, -1))


def _sum_per_label(ids: Tensor, values: Tensor, num_labels: int) -> Tensor:
    """Sum ``values`` (B, G) into (num_labels,) bins by flat id, skipping ids < 0."""
    keep = ids >= 0
    out = torch.zeros(num_labels, dtype=torch.float32, device=ids.device)
    return out.scatter_add_(0, ids[keep], values[keep].to(out.dtype))


def _ratio(num: Tensor, den: Tensor) -> Tensor:
    """num / den, NaN where den == 0 (a label never seen)."""
    return torch.where(den > 0, num / den, torch.full_like(num, float("nan")))


def _as_dict(words: tuple[str, ...], values: Tensor) -> dict[str, float]:
    if values.shape != (len(words),):
        raise ValueError(f"expected {len(words)} values, got shape {tuple(values.shape)}")
    return dict(zip(words, values.tolist()))


# ---------------------------------------------------------------------------------------- labeler
class HeuristicLabeler:
    """The heuristic class of every concept group of trajectories (appendix B heuristics).

    Args:
        task: ``dabbing`` or ``pouring``.
        efforts_min: (7,) per-channel effort minimum over the train split (N m).
        efforts_max: (7,) per-channel effort maximum over the train split (N m).
        thresholds: heuristic thresholds; the task's defaults if None.
        arm: forward kinematics; a default ``PR2Arm()`` if None.
        camera: the camera the scene image was taken with; a default ``Kinect2Camera()`` if None.
        rim_z: pouring: height (m, base_link) of the cups' rim, onto which the pour point is dropped.

    Example:
        >>> lab = HeuristicLabeler("dabbing", torch.full((7,), -50.0), torch.full((7,), 50.0))
        >>> q = torch.tensor([0.1319, 0.7610, 0.3354, -1.2417, -0.2664, -4.2743, -0.2193]).expand(2, 240, 7)
        >>> efforts = torch.zeros(2, 240, 7)
        >>> efforts[1, 20:120, 1] = 40.0  # a long, fast, hard press on the shoulder-lift joint
        >>> uv = lab.camera.project(lab.arm.tool_position(q[0, 0]))[0]
        >>> object_px = (uv + torch.tensor([[-10.0, 5.0], [10.0, -5.0]]))[:, None]  # (B, 1, 2)
        >>> lab(q, efforts, object_px)  # lateral, depth, force, duration, speed
        tensor([[1, 1, 0, 1, 1],
                [0, 0, 1, 1, 1]])
        >>> lab.landmark_error(q, object_px).round(decimals=4)
        tensor([0.0873, 0.0873], dtype=torch.float64)
    """

    def __init__(
        self,
        task: str,
        efforts_min: Tensor,
        efforts_max: Tensor,
        thresholds: h.DabbingThresholds | h.PouringThresholds | None = None,
        arm: PR2Arm | None = None,
        camera: Kinect2Camera | None = None,
        rim_z: float = 0.80,
    ) -> None:
        self.schema = task_schema(task)
        expected = h.DabbingThresholds if task == "dabbing" else h.PouringThresholds
        thresholds = expected() if thresholds is None else thresholds
        if not isinstance(thresholds, expected):
            raise TypeError(f"{task} needs {expected.__name__}, got {type(thresholds).__name__}")
        lo = torch.as_tensor(efforts_min, dtype=torch.float64).flatten()
        hi = torch.as_tensor(efforts_max, dtype=torch.float64).flatten()
        if lo.shape != (7,) or hi.shape != (7,) or bool((hi < lo).any()):
            raise ValueError("efforts_min/max must be (7,) with max >= min per channel")
        self.thresholds, self.rim_z = thresholds, rim_z
        self.center = (lo + hi) / 2
        half = (hi - lo) / 2
        self.half_range = torch.where(half > 0, half, torch.ones_like(half))  # constant channel -> 0, as the DataModule
        self.arm = PR2Arm() if arm is None else arm
        self.camera = Kinect2Camera() if camera is None else camera

    def normalize_efforts(self, efforts: Tensor) -> Tensor:
        """(B, T, 7) N m -> (B, T, 7) in [-1, 1] over the train range: 2 (x - min) / (max - min) - 1."""
        return (efforts.to(torch.float64) - self.center) / self.half_range

    def __call__(self, positions: Tensor, efforts: Tensor, object_px: Tensor) -> Tensor:
        """(B, T, 7) rad, (B, T, 7) N m, (B, n_objects, 2) px -> (B, G) long classes in schema group order."""
        device = positions.device
        # kinematics and camera live on the CPU in float64; classes go back to the input's device
        q, tau = positions.detach().cpu().to(torch.float64), efforts.detach().cpu()
        obj = object_px.detach().cpu().to(torch.float64)
        th = self.thresholds
        if self.schema.task == "dabbing":
            dab, cube = h.dab_pixels(q, self.arm, self.camera), obj[:, 0]
            tau_n = self.normalize_efforts(tau)
            classes = {
                "lateral": h.lateral_class(dab, cube),
                "depth": h.depth_class(dab, cube),
                "force": h.force_class(tau_n, th),
                "duration": h.duration_class(tau_n, th),
                "speed": h.speed_class(tau_n, th),
            }
        else:
            classes = {
                "cup": h.cup_class(q, obj, self.arm, self.camera, self.rim_z, th),
                "side": h.side_class(q, self.arm, th),
                "amount": h.amount_class(q, self.arm, th),
            }
        return torch.stack([classes[g.name] for g in self.schema.groups], dim=1).to(device)  # (B, G)

    def landmark_error(self, positions: Tensor, object_px: Tensor) -> Tensor:
        """(B, T, 7) rad, (B, n_objects, 2) px -> (B,) distance from the dab pixel to the cube pixel,
        in normalised pixel coordinates (u / width, v / height). Dabbing only."""
        if self.schema.task != "dabbing":
            raise ValueError(f"landmark_error is defined for dabbing (dab vs cube) only, not {self.schema.task!r}")
        q = positions.detach().cpu().to(torch.float64)
        dab = h.dab_pixels(q, self.arm, self.camera)  # (B, 2)
        size = torch.tensor([self.camera.width, self.camera.height], dtype=torch.float64)
        err = ((dab - object_px.detach().cpu().to(torch.float64)[:, 0]) / size).norm(dim=-1)
        return err.to(positions.device)


# ------------------------------------------------------------------------------ label accuracy
def _label_accuracy_update(pred: Tensor, target: Tensor, num_labels: int, flat_index: Tensor) -> tuple[Tensor, Tensor]:
    """(B, G) predicted and target classes (-1 = unspecified) -> correct, total (num_labels,):
    each specified target is one trial for its label, correct where pred equals it."""
    if pred.shape != target.shape:
        raise ValueError(f"pred {tuple(pred.shape)} and target {tuple(target.shape)} differ in shape")
    ids = _per_label_ids(target, flat_index)  # (B, G)
    total = _sum_per_label(ids, torch.ones_like(target), num_labels)
    correct = _sum_per_label(ids, (pred == target).long(), num_labels)
    return correct, total


def _label_accuracy_compute(correct: Tensor, total: Tensor) -> Tensor:
    """(num_labels,) accuracy per label, NaN where a label had no trial."""
    return _ratio(correct, total)


def label_accuracy(pred: Tensor, target: Tensor, schema: TaskSchema) -> Tensor:
    """Accuracy per label (flat order of ``schema.labels``) of heuristic classes vs targets.

    Args:
        pred: (B, G) heuristic classes.
        target: (B, G) conditioned-on classes, -1 where a group was not conditioned on.
        schema: the task schema.

    Example:
        >>> from weaklfd.schema import POURING  # labels: red_cup blue_cup behind sideways fully partially
        >>> pred = torch.tensor([[0, 1, 1], [1, 1, 0], [1, 0, 0]])
        >>> target = torch.tensor([[0, -1, -1], [0, -1, -1], [-1, 0, -1]])
        >>> label_accuracy(pred, target, POURING)
        tensor([0.5000,    nan, 1.0000,    nan,    nan,    nan])
    """
    correct, total = _label_accuracy_update(pred, target, len(schema.labels), label_index(schema))
    return _label_accuracy_compute(correct, total)


class LabelAccuracy(Metric):
    """Accuracy per label of the heuristic classes of generated trajectories (paper, Tables 1-2).

    Args:
        schema: the task schema; values come in the flat order of ``schema.labels``.
        kwargs: torchmetrics ``Metric`` options (``dist_sync_on_step``, ...).

    Example:
        >>> from weaklfd.schema import DABBING
        >>> acc = LabelAccuracy(DABBING)
        >>> acc.update(torch.tensor([[0, 1, 0, 0, 0]]), torch.tensor([[0, -1, -1, -1, -1]]))
        >>> acc.update(torch.tensor([[1, 1, 0, 0, 0]]), torch.tensor([[0, -1, 1, -1, -1]]))
        >>> acc.as_dict(acc.compute())
        {'left': 0.5, 'right': nan, 'front': nan, 'behind': nan, 'soft': nan, 'hard': 0.0, 'short': nan, 'long': nan, 'slow': nan, 'fast': nan}
    """

    is_differentiable = False
    higher_is_better = True
    full_state_update = False
    correct: Tensor
    total: Tensor

    def __init__(self, schema: TaskSchema, **kwargs) -> None:
        super().__init__(**kwargs)
        self.schema = schema
        self.labels = label_words(schema)
        self.register_buffer("flat_index", label_index(schema), persistent=False)
        self.add_state("correct", default=torch.zeros(len(self.labels)), dist_reduce_fx="sum")
        self.add_state("total", default=torch.zeros(len(self.labels)), dist_reduce_fx="sum")

    def update(self, pred: Tensor, target: Tensor) -> None:
        correct, total = _label_accuracy_update(pred, target, len(self.labels), self.flat_index)
        self.correct += correct
        self.total += total

    def compute(self) -> Tensor:
        return _label_accuracy_compute(self.correct, self.total)

    def as_dict(self, values: Tensor) -> dict[str, float]:
        """(num_labels,) -> {label word: value}, for logging ``stage/acc/<label>``."""
        return _as_dict(self.labels, values)


# ------------------------------------------------------------------- misclassified landmark MAE
def _misclassified_landmark_mae_update(
    error: Tensor, pred: Tensor, target: Tensor, num_labels: int, flat_index: Tensor
) -> tuple[Tensor, Tensor]:
    """(B,) landmark errors, (B, G) classes -> error_sum, count (num_labels,) over the trajectories
    misclassified in an indexed (spatial) group, binned by the conditioned-on label."""
    if pred.shape != target.shape or error.shape != target.shape[:1]:
        raise ValueError(f"expected error (B,), pred and target (B, G); got {tuple(error.shape)}, {tuple(pred.shape)}, {tuple(target.shape)}")
    ids = _per_label_ids(target, flat_index)  # (B, G)
    ids = torch.where(pred != target, ids, torch.full_like(ids, -1))  # only the misclassified
    error_sum = _sum_per_label(ids, error[:, None].expand_as(ids), num_labels)
    count = _sum_per_label(ids, torch.ones_like(ids), num_labels)
    return error_sum, count


def _misclassified_landmark_mae_compute(error_sum: Tensor, count: Tensor) -> Tensor:
    """(num_labels,) mean error, NaN where a label had no misclassified trajectory."""
    return _ratio(error_sum, count)


def misclassified_landmark_mae(error: Tensor, pred: Tensor, target: Tensor, schema: TaskSchema) -> Tensor:
    """Mean landmark error of the misclassified trajectories per spatial label.

    Args:
        error: (B,) ``HeuristicLabeler.landmark_error`` of each trajectory.
        pred: (B, G) heuristic classes.
        target: (B, G) conditioned-on classes, -1 where a group was not conditioned on.
        schema: the task schema; values come in the order of ``label_words(schema, "spatial")``.

    Example:
        >>> from weaklfd.schema import DABBING  # spatial labels: left right front behind
        >>> error = torch.tensor([0.1, 0.3, 0.2])
        >>> pred = torch.tensor([[1, 0, 0, 0, 0], [1, 0, 0, 0, 0], [0, 1, 0, 0, 0]])
        >>> target = torch.tensor([[0, -1, -1, -1, -1], [0, -1, -1, -1, -1], [-1, 1, -1, -1, -1]])
        >>> misclassified_landmark_mae(error, pred, target, DABBING)
        tensor([0.2000,    nan,    nan,    nan])
    """
    num_labels = len(label_words(schema, SPATIAL))
    sums, count = _misclassified_landmark_mae_update(error, pred, target, num_labels, label_index(schema, SPATIAL))
    return _misclassified_landmark_mae_compute(sums, count)


class MisclassifiedLandmarkMAE(Metric):
    """Mean landmark error (normalised pixels) of the misclassified trajectories, per spatial label.

    Args:
        schema: the task schema; values come in the order of ``label_words(schema, "spatial")``.
        kwargs: torchmetrics ``Metric`` options.

    Example:
        >>> from weaklfd.schema import DABBING
        >>> mae = MisclassifiedLandmarkMAE(DABBING)
        >>> mae.update(torch.tensor([0.1, 0.4]), torch.tensor([[1, 1, 0, 0, 0], [0, 0, 0, 0, 0]]),
        ...            torch.tensor([[0, -1, -1, -1, -1], [-1, 1, -1, -1, -1]]))
        >>> mae.compute()
        tensor([0.1000,    nan,    nan, 0.4000])
        >>> list(mae.as_dict(mae.compute()))
        ['left', 'right', 'front', 'behind']
    """

    is_differentiable = False
    higher_is_better = False
    full_state_update = False
    error_sum: Tensor
    count: Tensor

    def __init__(self, schema: TaskSchema, **kwargs) -> None:
        super().__init__(**kwargs)
        self.schema = schema
        self.labels = label_words(schema, SPATIAL)
        self.register_buffer("flat_index", label_index(schema, SPATIAL), persistent=False)
        self.add_state("error_sum", default=torch.zeros(len(self.labels)), dist_reduce_fx="sum")
        self.add_state("count", default=torch.zeros(len(self.labels)), dist_reduce_fx="sum")

    def update(self, error: Tensor, pred: Tensor, target: Tensor) -> None:
        sums, count = _misclassified_landmark_mae_update(error, pred, target, len(self.labels), self.flat_index)
        self.error_sum += sums
        self.count += count

    def compute(self) -> Tensor:
        return _misclassified_landmark_mae_compute(self.error_sum, self.count)

    def as_dict(self, values: Tensor) -> dict[str, float]:
        """(num_spatial_labels,) -> {label word: value}, for logging ``stage/mae/<label>``."""
        return _as_dict(self.labels, values)
