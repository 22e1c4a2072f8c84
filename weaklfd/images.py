"""Scene images: read a file or take an array or tensor, and check it is the 128x128 RGB a model reads."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch

from weaklfd.errors import WeakLFDError
from weaklfd.limits import check_image_header
from weaklfd.schema import IMAGE_SIZE


class ImageError(WeakLFDError, ValueError):
    """A scene image that is missing, unreadable, or not 128x128 RGB."""


def read_scene_image(path: str | Path) -> np.ndarray:
    """(128, 128, 3) uint8 RGB from an image file; ImageError otherwise."""
    path = Path(path)
    if not path.exists():
        raise ImageError(f"scene image {path} does not exist")
    check_image_header(path, "scene image")  # a regular file of bounded size and pixel count, before decoding
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ImageError(f"{path} is not an image OpenCV can read")
    if image.shape[:2] != (IMAGE_SIZE, IMAGE_SIZE):
        raise ImageError(f"scene image {path} is {image.shape[1]}x{image.shape[0]}, expected {IMAGE_SIZE}x{IMAGE_SIZE}")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def to_image_tensor(image) -> tuple[torch.Tensor, np.ndarray]:
    """A scene as (3, 128, 128) float in [0, 1] and as (128, 128, 3) uint8 RGB.

    Accepts an image file path, a PIL image, an (H, W, 3) uint8 array or a (3, H, W) float tensor.
    """
    if isinstance(image, (str, Path)):
        rgb = read_scene_image(image)
    elif isinstance(image, torch.Tensor):
        if image.ndim != 3 or image.shape[0] != 3:
            raise ImageError(f"a scene tensor must be (3, H, W) in [0, 1], got {tuple(image.shape)}")
        rgb = (image.detach().cpu().clamp(0, 1) * 255).round().to(torch.uint8).permute(1, 2, 0).numpy()
    else:
        rgb = np.asarray(image.convert("RGB") if hasattr(image, "convert") else image)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ImageError(f"a scene must be (H, W, 3) uint8 RGB, got shape {rgb.shape} and dtype {rgb.dtype}")
    if rgb.shape[:2] != (IMAGE_SIZE, IMAGE_SIZE):
        raise ImageError(f"the scene is {rgb.shape[1]}x{rgb.shape[0]}, expected {IMAGE_SIZE}x{IMAGE_SIZE}")
    rgb = np.ascontiguousarray(rgb)
    return torch.from_numpy(rgb.copy()).permute(2, 0, 1).float() / 255.0, rgb
