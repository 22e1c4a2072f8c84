"""Demonstrations as tensors: validation and decoding of a split, the split by demonstration, and
the Dataset that yields clean and augmented copies.
"""

from __future__ import annotations

import math
from typing import Callable

import datasets
import numpy as np
import torch
from torch import Tensor
from torch.utils.data import Dataset

from datamodules.normalization import EFFORTS, POSITIONS, ChannelNormalizer
from datamodules.transforms import TrajectoryTransform
from weaklfd.metrics.segmentation import object_centroid, object_color
from weaklfd.schema import DEMO_ID, IMAGE, IMAGE_SIZE, LABELS, LANDMARKS, LENGTH, N_JOINTS, T_STEPS, TRAJECTORY, TaskSchema

# (image uint8 (3, H, W), trajectory (T, C), landmarks (n, 2), generator) -> the same three, turned or moved
SceneTransform = Callable[[Tensor, Tensor, Tensor, torch.Generator], tuple[Tensor, Tensor, Tensor]]
REQUIRED_COLUMNS = ("demo_id", "image", POSITIONS, EFFORTS, "length", "group", "label")  # never sim_*


def split_by_demo(labels: Tensor, val_fraction: float, seed: int) -> tuple[Tensor, Tensor]:
    """Stratified train/val split of demonstrations (rows), never of augmented copies.

    For each label with n demonstrations, ``floor(val_fraction * n + 0.5)`` go to val, at least 1
    when n >= 2 and val_fraction > 0, and never all of them.

    Args:
        labels: flat label index of each demonstration (N,).
        val_fraction: share of each label's demonstrations held out, in [0, 1).
        seed: seed of the permutation that picks them.

    Returns:
        Sorted row indices of the train and of the val demonstrations.
    """
    if not 0 <= val_fraction < 1:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    gen = torch.Generator().manual_seed(seed)
    val: list[Tensor] = []
    for label in torch.unique(labels).tolist():  # sorted, so the draw order is fixed
        rows = torch.nonzero(labels == label).flatten()
        n = len(rows)
        n_val = math.floor(val_fraction * n + 0.5)  # half up, not Python's banker's round
        if val_fraction > 0 and n >= 2:
            n_val = min(max(n_val, 1), n - 1)
        else:
            n_val = 0
        val.append(rows[torch.randperm(n, generator=gen)[:n_val]])
    val_rows = torch.sort(torch.cat(val)).values if val else torch.empty(0, dtype=torch.long)
    is_val = torch.zeros(len(labels), dtype=torch.bool)
    is_val[val_rows] = True
    return torch.nonzero(~is_val).flatten(), val_rows


class DemoDataset(Dataset):
    """``copies`` samples per demonstration: copy 0 clean, the others augmented on the fly.

    Sample ``i`` is copy ``i % copies`` of demonstration ``i // copies``; its augmentation draws from
    a generator seeded by ``(seed, i)``, so the copies are the same in every epoch and worker, and each is made
    once and kept (a pan-rotated scene takes milliseconds to warp; 900 samples keep about 55 MB).

    Args:
        images: uint8 (N, 3, H, W).
        trajectories: normalised float32 (N, T, 14).
        labels: per-group targets (N, G), -1 where a group is unlabelled.
        lengths: true lengths (N,).
        demo_ids: source demonstration ids (N,).
        copies: samples per demonstration, >= 1.
        transform: augmentation of copies 1..copies-1; ``None`` repeats the clean sample.
        seed: base seed of the per-sample generators.
        landmarks: (N, n_objects, 2) segmented object centres in [-1, 1] (NaN where not found);
            None: all NaN (a model's scene loss then ignores them).
        scene_transform: augmentation of the image, trajectory and landmarks together, applied to
            copies 1..copies-1 after ``transform`` (e.g. :class:`~datamodules.scene_transforms.PanRotation`);
            ``None``: the scene is left as recorded.
    """

    def __init__(
        self,
        images: Tensor,
        trajectories: Tensor,
        labels: Tensor,
        lengths: Tensor,
        demo_ids: Tensor,
        copies: int = 1,
        transform: TrajectoryTransform | None = None,
        seed: int = 0,
        landmarks: Tensor | None = None,
        scene_transform: SceneTransform | None = None,
    ) -> None:
        if copies < 1:
            raise ValueError(f"copies must be >= 1, got {copies}")
        self.landmarks = torch.full((len(demo_ids), 1, 2), float("nan")) if landmarks is None else landmarks
        self.images, self.trajectories, self.labels = images, trajectories, labels
        self.lengths, self.demo_ids = lengths, demo_ids
        self.copies, self.transform, self.seed = copies, transform, seed
        self.scene_transform = scene_transform
        self._made: dict[int, tuple] = {}  # augmented copies, kept: each is the same in every epoch (its own seed)

    def __len__(self) -> int:
        return len(self.demo_ids) * self.copies

    def __getitem__(self, index: int) -> dict[str, Tensor]:
        demo, copy = divmod(index, self.copies)
        traj, length = self.trajectories[demo], int(self.lengths[demo])  # (T, 14)
        image, landmarks = self.images[demo], self.landmarks[demo]
        if copy > 0 and (self.transform is not None or self.scene_transform is not None):
            if index not in self._made:
                state = np.random.SeedSequence([self.seed, index]).generate_state(1, np.uint64)[0]
                generator = torch.Generator().manual_seed(int(state))
                if self.transform is not None:
                    traj, length = self.transform(traj, length, generator)
                if self.scene_transform is not None:
                    image, traj, landmarks = self.scene_transform(image, traj, landmarks, generator)
                self._made[index] = (image, traj, length, landmarks)
            image, traj, length, landmarks = self._made[index]
        return {
            IMAGE: image.float() / 255.0,  # (3, H, W) in [0, 1]
            TRAJECTORY: traj.float(),  # (T, 14)
            LABELS: self.labels[demo],  # (G,)
            LENGTH: torch.tensor(length, dtype=torch.long),
            DEMO_ID: self.demo_ids[demo],
            LANDMARKS: landmarks,  # (n_objects, 2)
        }


def _array(ds: datasets.Dataset, column: str, shape: tuple[int, ...], split: str) -> np.ndarray:
    """One column as an (N, *shape) array; ValueError naming the column if it does not fit."""
    values = ds.with_format("numpy", columns=[column])[:][column]
    try:  # ragged rows come back as a list or an object array
        ok = isinstance(values, np.ndarray) and values.dtype != object
        arr = values if ok else np.stack([np.asarray(v) for v in values])
    except ValueError:
        raise ValueError(f"{split} column {column!r} has rows of different shapes; expected {shape} per row") from None
    if arr.shape[1:] != shape:
        raise ValueError(f"{split} column {column!r} has per-row shape {arr.shape[1:]}, expected {shape}")
    return arr


def segment_landmarks(images: np.ndarray, schema: TaskSchema) -> Tensor:
    """(N, H, W, 3) uint8 -> (N, n_objects, 2) object centres by colour segmentation (the heuristics'
    landmark, so it exists for imported recordings too), scaled to [-1, 1]; NaN where not found."""
    colors = [object_color(name) for name in schema.objects]
    out = torch.full((len(images), len(colors), 2), float("nan"))
    size = torch.tensor([images.shape[2], images.shape[1]], dtype=torch.float32)  # (W, H)
    for n, image in enumerate(images):
        for k, color in enumerate(colors):
            try:
                out[n, k] = torch.from_numpy(object_centroid(image, color)) / (size - 1) * 2 - 1
            except ValueError:  # the object is hidden or absent: no target for this row
                pass
    return out


def decode_split(ds: datasets.Dataset, schema: TaskSchema, normalizer: ChannelNormalizer, split: str) -> dict[str, Tensor]:
    """Validate one split and decode it into tensors (images once, here, not per item)."""
    missing = [c for c in REQUIRED_COLUMNS if c not in ds.column_names]
    if missing:
        raise ValueError(f"{split} split lacks column(s) {', '.join(missing)}; it needs {', '.join(REQUIRED_COLUMNS)}")
    for column, names in (("label", list(schema.labels)), ("group", [g.name for g in schema.groups])):
        feature = ds.features[column]
        if isinstance(feature, datasets.ClassLabel) and feature.names != names:
            raise ValueError(f"{split} column {column!r} has classes {feature.names}, expected {schema.task}'s {names}")
    ds = ds.cast_column("image", datasets.Image(mode="RGB")) if isinstance(ds.features["image"], datasets.Image) else ds
    images = _array(ds, "image", (IMAGE_SIZE, IMAGE_SIZE, 3), split)  # (N, H, W, 3)
    positions = _array(ds, POSITIONS, (T_STEPS, N_JOINTS), split)  # (N, T, 7)
    efforts = _array(ds, EFFORTS, (T_STEPS, N_JOINTS), split)  # (N, T, 7)
    lengths, demo_ids = (torch.as_tensor(_array(ds, c, (), split), dtype=torch.long) for c in ("length", "demo_id"))
    label, group = (torch.as_tensor(_array(ds, c, (), split), dtype=torch.long) for c in ("label", "group"))
    if bool(((lengths < 1) | (lengths > T_STEPS)).any()):
        raise ValueError(f"{split} column 'length' has values outside 1..{T_STEPS}")
    if bool(((label < 0) | (label >= len(schema.labels))).any()):
        raise ValueError(f"{split} column 'label' has values outside 0..{len(schema.labels) - 1}")
    # flat label index -> (its group, its index within the group)
    label_group = torch.tensor([schema.group_index(schema.group_of(w).name) for w in schema.labels])
    label_within = torch.tensor([schema.group_of(w).labels.index(w) for w in schema.labels])
    if not torch.equal(label_group[label], group):
        raise ValueError(f"{split} column 'group' disagrees with the group of 'label' in some rows")
    targets = torch.full((len(label), len(schema.groups)), -1, dtype=torch.long)  # (N, G)
    targets[torch.arange(len(label)), group] = label_within[label]
    trajectories = normalizer.normalize(torch.from_numpy(positions).float(), torch.from_numpy(efforts).float())
    return {
        "images": torch.from_numpy(images).permute(0, 3, 1, 2).contiguous(),  # (N, 3, H, W) uint8
        "trajectories": trajectories,  # (N, T, 14)
        "labels": targets,
        "lengths": lengths,
        "demo_ids": demo_ids,
        "flat_labels": label,
        "landmarks": segment_landmarks(images, schema),  # (N, n_objects, 2)
    }
