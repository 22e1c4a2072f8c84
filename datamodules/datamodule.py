"""The LightningDataModule over a weak-label-lfd dataset folder (or hub repo) of one task.

Usage::

    dm = WeakLabelDataModule(path="weak-label-lfd", task="dabbing")
    dm.prepare_data()  # builds the folder with datamodules.build if it is missing
    dm.setup("fit")
    batch = next(iter(dm.train_dataloader()))  # {IMAGE: (B, 3, 128, 128), TRAJECTORY: (B, 240, 14), ...}
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import datasets
import lightning as L
import torch
from huggingface_hub import DatasetCard, hf_hub_download
from torch import Tensor
from torch.utils.data import DataLoader

from datamodules.build import build_dataset
from datamodules.demos import DemoDataset, decode_split, split_by_demo
from datamodules.normalization import ChannelNormalizer
from datamodules.scene_transforms import PAN_CHANNEL, PanRotation
from datamodules.transforms import GaussianNoise, LeftSlide, RandomChoice
from datamodules.validate import validate_columns, validate_dataset_dir
from weaklfd.errors import DatasetError
from weaklfd.robot.metadata import load_metadata
from weaklfd.schema import METADATA_FILE, N_JOINTS, T_STEPS, TaskSchema, task_schema

_HUB_ID = re.compile(r"^[A-Za-z0-9][\w.-]*/[\w.-]+$")


def is_hub_id(path: str) -> bool:
    """``owner/name`` that is not an existing local path: read from the Hugging Face hub."""
    return not Path(path).expanduser().exists() and _HUB_ID.match(path) is not None


def local_data_files(folder: Path, task: str) -> dict[str, str] | None:
    """The ``data_files`` of config ``task`` in ``folder/README.md``, as absolute split -> glob.

    Passed to ``load_dataset`` so that its cache key holds the files' paths and mtimes: with the
    README's relative patterns alone, datasets (5.2) reuses the arrow cache of any folder of the
    same name, even after the folder was rebuilt with other data.
    """
    readme = folder / "README.md"
    if not readme.is_file():
        return None
    configs = DatasetCard.load(readme).data.to_dict().get("configs") or []
    for cfg in configs:
        entries = cfg.get("data_files") if cfg.get("config_name") == task else None
        if isinstance(entries, list) and all(isinstance(e, dict) and {"split", "path"} <= set(e) for e in entries):
            return {e["split"]: str(folder.resolve() / e["path"]) for e in entries}  # absolute: load_dataset would prefix a relative folder again
    return None  # let load_dataset resolve (and report) it


def load_local(folder: str | Path, task: str, split: str | None = None):
    """``datasets.load_dataset`` of a local weak-label-lfd folder, with its data files made absolute
    (see :func:`local_data_files`) so a rebuilt folder is never served from a stale cache.

    Raises:
        DatasetError: the folder is missing, or ``datasets`` cannot read it (one line naming it).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise DatasetError(f"dataset folder {folder} does not exist")
    try:
        return datasets.load_dataset(str(folder), task, split=split, data_files=local_data_files(folder, task))
    except (datasets.exceptions.DatasetGenerationError, datasets.exceptions.DatasetNotFoundError, FileNotFoundError) as err:
        cause = err.__cause__ or err
        raise DatasetError(f"{folder}: datasets cannot load config {task!r} ({type(cause).__name__}: {' '.join(str(cause).split())[:200]})") from None


class EpochShuffle(torch.utils.data.Sampler):
    """A permutation that is a pure function of (seed, epoch), so a resumed run sees the same order.

    Lightning calls ``set_epoch`` on the train sampler at every epoch (as for DistributedSampler,
    which replaces this one under DDP and is seeded the same way).
    """

    def __init__(self, n: int, seed: int = 0):
        self.n, self.seed, self.epoch = n, seed, 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return self.n

    def __iter__(self):
        generator = torch.Generator().manual_seed(self.seed * 1_000_003 + self.epoch)
        return iter(torch.randperm(self.n, generator=generator).tolist())


class WeakLabelDataModule(L.LightningDataModule):
    """Weakly labelled demonstrations of one task: image, normalised trajectory, one label each.

    Train: ``copies`` samples per train demonstration (copy 0 clean, the others Gaussian noise OR a
    left slide, and with ``pan_rotation`` the scene and arm turned about the shoulder-pan axis),
    fixed across epochs. The train/val split is by source demonstration, stratified by
    label, so no demonstration has copies on both sides (the paper split the augmented samples,
    which leaks). Val: the clean val demonstrations only, once each, without augmentation.
    Test: the ``test`` split, clean.

    Args:
        path: local dataset folder (built if missing) or hub repo id ``owner/name``; a relative
            path that looks like ``owner/name`` is read as a repo id, write ``./a/b`` for a folder.
        task: dataset config, ``dabbing`` or ``pouring``.
        batch_size: samples per batch.
        copies: samples per train demonstration, the first the clean original (paper: 10).
        noise_std: std of the Gaussian noise augmentation, in normalised units.
        max_shift: largest left slide of the slide augmentation, in steps.
        val_fraction: share of each label's demonstrations held out for validation.
        seed: seed of the split, the augmentations and the train shuffling.
        num_workers: DataLoader worker processes.
        pan_rotation: largest turn (rad) of the scene augmentation
            (:class:`~datamodules.scene_transforms.PanRotation`: the table, its objects and the arm
            turned together about the shoulder-pan axis, the image warped to match), applied to the
            augmented copies; 0 (the paper): off. Needs the dataset's ``robot.json`` (its camera).
        build_seed: seed of ``datamodules.build.build_dataset`` if the folder must be built.
    """

    def __init__(
        self,
        path: str = "weak-label-lfd",
        task: str = "dabbing",
        batch_size: int = 8,
        copies: int = 10,
        noise_std: float = 0.01,
        max_shift: int = 20,
        val_fraction: float = 0.1,
        seed: int = 0,
        num_workers: int = 0,
        pan_rotation: float = 0.0,
        build_seed: int = 0,
    ) -> None:
        super().__init__()
        self.save_hyperparameters()
        self._schema = task_schema(task)
        if copies < 1:
            raise ValueError(f"copies must be >= 1, got {copies}")
        if not 0 <= val_fraction < 1:
            raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
        if not 0 <= pan_rotation < math.pi / 2:
            raise ValueError(f"pan_rotation must be in [0, pi/2) rad, got {pan_rotation}")
        self.transform = RandomChoice([GaussianNoise(noise_std), LeftSlide(max_shift)])
        self._normalizer: ChannelNormalizer | None = None
        self._validated: Path | None = None
        self.train_set: DemoDataset | None = None
        self.val_set: DemoDataset | None = None
        self.test_set: DemoDataset | None = None

    # -- label schema, readable right after construction (for link_arguments) --
    @property
    def schema(self) -> TaskSchema:
        return self._schema

    @property
    def num_groups(self) -> int:
        return len(self._schema.groups)

    @property
    def group_sizes(self) -> list[int]:
        return [len(g.labels) for g in self._schema.groups]

    @property
    def group_axes(self) -> list[int]:
        return [g.axis for g in self._schema.groups]

    @property
    def trajectory_shape(self) -> tuple[int, int]:
        return (T_STEPS, 2 * N_JOINTS)

    @property
    def normalizer(self) -> ChannelNormalizer:
        if self._normalizer is None:
            raise RuntimeError("the normaliser is read from stats.json in setup(); call setup() first")
        return self._normalizer

    def normalize(self, positions: Tensor, efforts: Tensor) -> Tensor:
        """Positions, efforts (..., T, 7) -> trajectory (..., T, 14) in [-1, 1]."""
        return self.normalizer.normalize(positions, efforts)

    def denormalize(self, trajectory: Tensor) -> tuple[Tensor, Tensor]:
        """Trajectory (..., T, 14) -> positions (rad), efforts (N m), each (..., T, 7)."""
        return self.normalizer.denormalize(trajectory)

    # -- data --
    def _local(self) -> Path | None:
        path = self.hparams.path
        return None if is_hub_id(path) else Path(path).expanduser()

    def prepare_data(self) -> None:
        """Build a missing local folder (all tasks, so one folder serves both configs)."""
        local = self._local()
        if local is not None and not local.exists():
            build_dataset(local, seed=self.hparams.build_seed)

    def validate(self) -> None:
        """Check an existing local folder as `weaklfd data show` does (card, files, stats, every row).

        A missing folder is left to :meth:`prepare_data` (it builds it); setup() validates it then.
        A hub dataset is checked in setup(), split by split, once downloaded.

        Raises:
            DatasetError: one line naming the file, row and problem.
        """
        local = self._local()
        if local is not None and self._validated != local and self.validate_folder(str(local), self.hparams.task):
            self._validated = local

    @staticmethod
    def validate_folder(path: str, task: str) -> bool:
        """:func:`datamodules.validate.validate_dataset_dir` of ``path`` when it is an existing local
        folder; returns whether it checked one (False for a hub id or a folder still to build)."""
        if is_hub_id(path) or not Path(path).expanduser().exists():
            return False
        validate_dataset_dir(Path(path).expanduser(), task)
        return True

    def _task_file(self, name: str) -> Path:
        """``<task>/<name>`` of the dataset: in the local folder, or downloaded from the Hub."""
        task, local = self.hparams.task, self._local()
        if local is None:
            try:
                return Path(hf_hub_download(self.hparams.path, f"{task}/{name}", repo_type="dataset"))
            except Exception as err:  # offline, unknown repo, no network: huggingface_hub raises many types
                raise DatasetError(
                    f"{self.hparams.path}: no local folder of that name, and the Hub dataset repo of that name cannot be"
                    f" read ({type(err).__name__}); for a folder write ./{self.hparams.path}"
                ) from None
        return local / task / name

    def _scene_transform(self) -> PanRotation | None:
        """The :class:`PanRotation` of ``pan_rotation`` with the dataset's camera, or None when off."""
        if self.hparams.pan_rotation == 0:
            return None
        try:
            meta = load_metadata(self._task_file(METADATA_FILE))
        except (DatasetError, FileNotFoundError, ValueError) as err:  # DatasetError: a Hub repo without the file
            raise DatasetError(
                f"pan_rotation needs the dataset's camera: {err}; give the recordings a {METADATA_FILE}"
                " (datamodules/RAW_LAYOUT.md) or pass --data.pan_rotation 0"
            ) from None
        span = float(self._normalizer.maximum[PAN_CHANNEL] - self._normalizer.minimum[PAN_CHANNEL])
        return PanRotation.from_metadata(meta, span, self.hparams.pan_rotation)

    def setup(self, stage: str | None = None) -> None:
        if self.train_set is not None:  # Lightning calls setup once per stage; decode once
            return
        local, task = self._local(), self.hparams.task
        if local is not None and not local.exists():
            raise DatasetError(f"dataset folder {local} does not exist; call prepare_data() to build it")
        self.validate()
        stats = self._task_file("stats.json")
        if not stats.exists():
            raise DatasetError(f"normalisation stats {stats} not found; is {task!r} built in this folder?")
        self._normalizer = ChannelNormalizer.from_stats_file(stats)
        if not all(bool(torch.isfinite(t).all()) for t in (self._normalizer.minimum, self._normalizer.maximum)):
            raise DatasetError(f"{stats}: min/max hold NaN or inf")
        if local is None:
            splits = datasets.load_dataset(self.hparams.path, task)
            for name in splits:  # a hub dataset gets the row checks a local folder gets in validate()
                validate_columns(splits[name], self._schema, where=f"{self.hparams.path} ({task}/{name})")
        else:
            splits = load_local(local, task)
        if "train" not in splits:
            raise DatasetError(f"dataset {self.hparams.path} ({task}) has no train split; splits: {list(splits)}")
        decoded = {name: decode_split(splits[name], self._schema, self._normalizer, name) for name in splits}
        for name, part in decoded.items():
            if not bool(torch.isfinite(part["trajectories"]).all()):  # never train on NaN/inf
                raise DatasetError(f"dataset {self.hparams.path} ({task}/{name}): normalised trajectories hold NaN or inf")

        train = decoded["train"]
        flat = train.pop("flat_labels")
        # deviation: split demonstrations, not the paper's augmented samples, so val is unseen data
        train_rows, val_rows = split_by_demo(flat, self.hparams.val_fraction, self.hparams.seed)
        fit_part = {k: v[train_rows] for k, v in train.items()}
        val_part = {k: v[val_rows] for k, v in train.items()}
        self.train_set = DemoDataset(
            **fit_part, copies=self.hparams.copies, transform=self.transform, seed=self.hparams.seed,
            scene_transform=self._scene_transform(),
        )
        self.val_set = DemoDataset(**val_part)
        if "test" in decoded:
            decoded["test"].pop("flat_labels")
            self.test_set = DemoDataset(**decoded["test"])

    def _loader(self, dataset: DemoDataset | None, name: str, shuffle: bool = False) -> DataLoader:
        if dataset is None:
            raise RuntimeError(f"no {name} set: call setup() first (or the dataset has no {name} split)")
        return DataLoader(
            dataset,
            batch_size=self.hparams.batch_size,
            sampler=EpochShuffle(len(dataset), self.hparams.seed) if shuffle else None,
            num_workers=self.hparams.num_workers,
            persistent_workers=self.hparams.num_workers > 0,
        )

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_set, "train", shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.val_set, "val")

    def test_dataloader(self) -> DataLoader:
        return self._loader(self.test_set, "test")

    def predict_dataloader(self) -> DataLoader:
        """The test split, clean and in order (``weaklfd predict``)."""
        return self._loader(self.test_set, "test")
