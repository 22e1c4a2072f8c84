"""The paper's colour-segmentation landmark heuristic (Appendix, spatial labels).

"The position of the cube is inferred as the center of mass of all red pixels detected": pixels
are classified by HSV thresholds (hue near the colour's, saturated and bright enough) and the
landmark is the mean (u, v) of the detected pixels, with pixel (0, 0)'s centre at (0, 0).
"""

from __future__ import annotations

import cv2
import numpy as np

# OpenCV hue is degrees / 2, in [0, 180); red sits at the wrap-around
HUE_CENTERS: dict[str, int] = {"red": 0, "blue": 114}


def _check_image(image: np.ndarray) -> None:
    if not isinstance(image, np.ndarray) or image.ndim != 3 or image.shape[-1] != 3 or image.dtype != np.uint8:
        shape = getattr(image, "shape", None)
        dtype = getattr(image, "dtype", type(image).__name__)
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got shape {shape} and dtype {dtype}")


def color_mask(
    image: np.ndarray,
    color: str = "red",
    min_saturation: int = 110,
    min_value: int = 35,
    hue_tolerance: int = 10,
) -> np.ndarray:
    """Pixels of a colour by HSV thresholds.

    Args:
        image: (H, W, 3) uint8 RGB image.
        color: ``red`` or ``blue``.
        min_saturation: least HSV saturation (0-255) of a detected pixel.
        min_value: least HSV value (0-255) of a detected pixel.
        hue_tolerance: largest circular distance (OpenCV hue units, degrees / 2) from the colour's hue.

    Returns:
        (H, W) bool mask.
    """
    _check_image(image)
    if color not in HUE_CENTERS:
        raise ValueError(f"unknown color {color!r}; colors are: {', '.join(HUE_CENTERS)}")
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)  # (H, W, 3) uint8, hue in [0, 180)
    hue = hsv[..., 0].astype(np.int16)
    dist = np.abs(hue - HUE_CENTERS[color])
    dist = np.minimum(dist, 180 - dist)  # red wraps around 0/180
    return (dist <= hue_tolerance) & (hsv[..., 1] >= min_saturation) & (hsv[..., 2] >= min_value)


def object_centroid(
    image: np.ndarray,
    color: str = "red",
    min_pixels: int = 3,
    min_saturation: int = 110,
    min_value: int = 35,
    hue_tolerance: int = 10,
) -> np.ndarray:
    """Centre of mass of a colour's pixels: the paper's landmark position.

    Args:
        image: (H, W, 3) uint8 RGB image.
        color: ``red`` or ``blue``.
        min_pixels: fewer detected pixels than this raise ValueError.
        min_saturation: see :func:`color_mask`.
        min_value: see :func:`color_mask`.
        hue_tolerance: see :func:`color_mask`.

    Returns:
        (2,) float32 pixel (u, v) = (column, row).
    """
    mask = color_mask(image, color, min_saturation=min_saturation, min_value=min_value, hue_tolerance=hue_tolerance)
    rows, cols = np.nonzero(mask)
    if len(rows) < min_pixels:
        raise ValueError(
            f"no {color} pixels found in the image ({len(rows)} detected, at least {min_pixels} needed)"
        )
    return np.array([cols.mean(), rows.mean()], dtype=np.float32)


def object_color(name: str) -> str:
    """The colour an object is segmented by: the first word of its schema name (red_cube -> red)."""
    return name.split("_")[0]


def object_centroids(image: np.ndarray, objects) -> np.ndarray:
    """(n_objects, 2) float32 centres (u, v) of the named objects (a schema's ``objects``) in one image.

    Raises:
        ValueError: an object's colour is not found (as :func:`object_centroid`).
    """
    return np.stack([object_centroid(image, object_color(name)) for name in objects])


def centroid_errors(images, object_px, colors: tuple[str, ...]) -> np.ndarray:
    """(N, n_objects) px distance between each image's colour centroid and the stored object pixel.

    Args:
        images: N (H, W, 3) uint8 RGB images.
        object_px: (N, n_objects, 2) pixels (u, v) of the objects' projected centres.
        colors: the colour of each object, in ``object_px`` row order.

    Returns:
        (N, n_objects) float64 errors; NaN where a colour is not found at all.
    """
    px = np.asarray(object_px, dtype=np.float64)
    out = np.full(px.shape[:2], np.nan)
    for i, image in enumerate(images):
        for k, color in enumerate(colors):
            try:
                out[i, k] = float(np.linalg.norm(object_centroid(np.asarray(image), color) - px[i, k]))
            except ValueError as err:
                if "no " not in str(err):
                    raise
    return out
