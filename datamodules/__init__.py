"""Dataset build/import, augmentation transforms and the LightningDataModule of weak-label-lfd."""

from datamodules.datamodule import WeakLabelDataModule
from datamodules.normalization import ChannelNormalizer
from datamodules.scene_transforms import PanRotation
from datamodules.transforms import GaussianNoise, LeftSlide, RandomChoice, gaussian_noise, left_slide

__all__ = [
    "ChannelNormalizer",
    "GaussianNoise",
    "LeftSlide",
    "PanRotation",
    "RandomChoice",
    "WeakLabelDataModule",
    "gaussian_noise",
    "left_slide",
]
