"""The network's configuration: the architecture only (no loss weights, no optimiser), checked on creation.

A recipe writes :class:`Architecture` under ``model.network``; the data's sizes (task, concept groups and
their latent axes, trajectory shape) are linked from the DataModule, and the two together are the
:class:`ModelConfig` an export's ``config.json`` holds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Union

from weaklfd.errors import ConfigError
from weaklfd.schema import TASKS

IMAGE_ENCODERS = ("conv", "keypoints")
# the latent families a config may name: looked up by name, never imported from the config
REGULARIZERS = ("weaklfd.nn.GaussianKL", "weaklfd.nn.AdversarialUniform", "weaklfd.nn.GumbelSoftmaxGroups")
MAX_WIDTH = 4096  # any dimension above this is refused before a tensor is allocated


def regularizer_spec(value: Union[str, dict, None]) -> dict:
    """``{"class_path", "init_args"}`` of a regulariser given as a class path, a dict, or None (the VAE's)."""
    if value is None:
        value = REGULARIZERS[0]
    if isinstance(value, str):
        value = {"class_path": value}
    if not isinstance(value, dict):
        raise ConfigError(f"regularizer must be a class path or {{class_path, init_args}}, got {type(value).__name__}")
    path = value.get("class_path")
    short = {p.rpartition(".")[2]: p for p in REGULARIZERS}
    path = short.get(path, path)
    path = {f"weaklfd.nn.regularizers.{k}": v for k, v in short.items()}.get(path, path)
    if path not in REGULARIZERS:
        raise ConfigError(f"unknown regularizer {value.get('class_path')!r}; one of {', '.join(REGULARIZERS)}")
    init_args = value.get("init_args") or {}
    if not isinstance(init_args, dict):
        raise ConfigError(f"the regularizer's init_args must be a mapping, got {type(init_args).__name__}")
    return {"class_path": path, "init_args": dict(init_args)}


def _positive_int(name: str, value: Any, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= MAX_WIDTH:
        raise ConfigError(f"{name} must be an integer in [{low}, {MAX_WIDTH}], got {value!r}")
    return value


@dataclass
class Architecture:
    """The network a recipe chooses (``model.network``).

    Args:
        latent_dim: |c| (paper: 8).
        image_code_dim: |i| (paper: 4).
        trajectory_code_dim: |tau| (paper: 32).
        image_encoder: ``conv`` (the paper's five convolutions) or ``keypoints`` (a spatial softmax that
            reads object positions, :class:`~weaklfd.nn.keypoints.KeypointImageEncoder`).
        image_code_norm: standardise the image code (a BatchNorm without affine parameters); evaluated with
            the statistics of the whole training set at the epoch's final weights.
        image_code_detached: the posterior and the decoder read i without a gradient back into the image
            encoder, which then learns from the scene loss alone (``SceneLandmarks``): i is where the objects are,
            and nothing the trajectory terms would rather have it carry.
        keypoint_norm: the ``keypoints`` encoder normalises its first two convolutions' maps (GroupNorm, 4 groups):
            regressing the two cups' positions alone it left chance in each of 6 initialisations; without it 2 of 6
            stayed there.
        keypoint_pool: the ``keypoints`` encoder reads the scene average-pooled by this factor (1: at 128x128; 2: its
            convolutions cost a quarter, the keypoint maps 16x16).
        decoder_width: channels of the TCN decoder's hidden blocks (paper: 20).
        time_features: Fourier features of time fed to the decoder (paper: 0, the time channel only).
        regularizer: the latent family: ``weaklfd.nn.GaussianKL`` (VAE), ``weaklfd.nn.AdversarialUniform``
            (AAE) or ``weaklfd.nn.GumbelSoftmaxGroups`` (GS), as a class path or ``{class_path, init_args}``.
    """

    latent_dim: int = 8
    image_code_dim: int = 4
    trajectory_code_dim: int = 32
    image_encoder: str = "conv"
    image_code_norm: bool = False
    image_code_detached: bool = False
    keypoint_norm: bool = False
    keypoint_pool: int = 1
    decoder_width: int = 20
    time_features: int = 0
    regularizer: Union[str, dict, None] = field(default_factory=lambda: {"class_path": REGULARIZERS[0], "init_args": {}})

    def __post_init__(self) -> None:
        for name in ("latent_dim", "image_code_dim", "trajectory_code_dim", "decoder_width"):
            _positive_int(name, getattr(self, name))
        _positive_int("time_features", self.time_features, low=0)
        if self.image_encoder not in IMAGE_ENCODERS:
            raise ConfigError(f"image_encoder must be one of {', '.join(IMAGE_ENCODERS)}, got {self.image_encoder!r}")
        if self.keypoint_pool not in (1, 2, 4) or isinstance(self.keypoint_pool, bool):
            raise ConfigError(f"keypoint_pool must be 1, 2 or 4, got {self.keypoint_pool!r}")
        if self.keypoint_pool != 1 and self.image_encoder != "keypoints":
            raise ConfigError(f"keypoint_pool needs image_encoder: keypoints, got {self.image_encoder!r}")
        if self.keypoint_norm is True and self.image_encoder != "keypoints":
            raise ConfigError(f"keypoint_norm needs image_encoder: keypoints, got {self.image_encoder!r}")
        for name in ("image_code_norm", "image_code_detached", "keypoint_norm"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} must be true or false, got {getattr(self, name)!r}")
        self.regularizer = regularizer_spec(self.regularizer)

    @property
    def family(self) -> str:
        """The regulariser's class name (GaussianKL, AdversarialUniform, GumbelSoftmaxGroups)."""
        return self.regularizer["class_path"].rpartition(".")[2]

    def to_dict(self) -> dict:
        return json_ready(dataclasses.asdict(self))

    @classmethod
    def from_dict(cls, values: dict) -> "Architecture":
        """Built from a mapping; one ConfigError line for a key it does not have."""
        if isinstance(values, cls):
            return values
        if not isinstance(values, dict):
            raise ConfigError(f"a model configuration must be a mapping, got {type(values).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ConfigError(f"unknown model setting {unknown[0]!r}; settings: {', '.join(sorted(names))}")
        return cls(**values)


@dataclass
class ModelConfig(Architecture):
    """The architecture and the data's sizes: everything needed to build the network (an export's config).

    Args:
        task: ``dabbing`` or ``pouring``.
        group_sizes: labels per concept group.
        group_axes: the latent axis tied to each group.
        trajectory_shape: (T, channels) of the normalised trajectories.
    """

    task: str = "dabbing"
    group_sizes: tuple = (2, 2, 2, 2, 2)
    group_axes: tuple = (0, 1, 2, 3, 4)
    trajectory_shape: tuple = (240, 14)

    def __post_init__(self) -> None:
        super().__post_init__()

        if self.task not in TASKS:
            raise ConfigError(f"task must be one of {', '.join(TASKS)}, got {self.task!r}")
        try:
            self.group_sizes = tuple(_positive_int("group size", int(k), low=2) for k in self.group_sizes)
            self.group_axes = tuple(_positive_int("group axis", int(a), low=0) for a in self.group_axes)
            self.trajectory_shape = tuple(_positive_int("trajectory size", int(n)) for n in self.trajectory_shape)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"group_sizes, group_axes and trajectory_shape must be lists of integers ({err})") from None
        if len(self.group_sizes) != len(self.group_axes) or len(set(self.group_axes)) != len(self.group_axes):
            raise ConfigError(f"{len(self.group_sizes)} groups need as many distinct axes, got {list(self.group_axes)}")
        if max(self.group_axes, default=0) >= self.latent_dim:
            raise ConfigError(f"group axes {list(self.group_axes)} do not fit in a latent of {self.latent_dim} dimensions")
        if len(self.trajectory_shape) != 2:
            raise ConfigError(f"trajectory_shape must be (T, channels), got {list(self.trajectory_shape)}")

    @classmethod
    def build(cls, network: "Architecture | dict | None", **data) -> "ModelConfig":
        """The architecture of a recipe plus the data's sizes."""
        arch = Architecture.from_dict(network or {}) if not isinstance(network, Architecture) else network
        return cls(**{**dataclasses.asdict(arch), **data})

    def architecture(self) -> Architecture:
        """The part a recipe writes."""
        names = {f.name for f in dataclasses.fields(Architecture)}
        return Architecture(**{k: v for k, v in dataclasses.asdict(self).items() if k in names})


def json_ready(value):
    """Tuples as lists, recursively (what JSON and a YAML recipe hold)."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    return value
