"""Sizes checked before anything is allocated: counts a user asks for, files and images a user hands in.

Each limit is far above what the project's work needs (the paper's protocol draws 1,000 trajectories
per scene and label; a model file is a few MB; a scene is 128x128) and far below what a 4 GB process
can hold, so a typo such as ``--num 1000000`` or a decompression bomb is refused with one line that
names the limit instead of running into the memory limit.
"""

from __future__ import annotations

import math
import os
import stat
import warnings
from pathlib import Path

from weaklfd.errors import WeakLFDError

MAX_GENERATE = 1_000  # trajectories of one generate call (CLI and API), one float16 export check per scene and label
MAX_EVALUATE = 10_000  # trajectories per test scene and label in an evaluation (the paper's: 1,000)
MAX_DEMOS_PER_LABEL = 500  # simulated train demonstrations per label (the paper's: 10 dabbing, 20 pouring)
MAX_SCENE_REFERENCE = 20_000  # simulated demonstrations of the reference in a build's test scenes (the default: about 1,000)
MAX_DEVICES = 64  # Lightning devices of one fit
MAX_MODEL_BYTES = 2 << 30  # a checkpoint or model.safetensors (the project's are 1-40 MB)
MAX_JSON_BYTES = 16 << 20  # config.json, robot.json, stats.json, metrics.json, a card
MAX_RAW_BYTES = 256 << 20  # one raw recording's trajectory file
MAX_IMAGE_BYTES = 64 << 20  # an image file
MAX_IMAGE_PIXELS = 4096 * 4096  # width x height of an image, checked from its header before decoding
RATE_HZ = (1e-3, 1e5)  # control rates that map steps to seconds


class LimitError(WeakLFDError, ValueError):
    """A count or size beyond what weaklfd allocates."""


def check_count(value, name: str, maximum: int, minimum: int = 1) -> int:
    """``value`` as an int in [minimum, maximum]; LimitError naming ``name`` and the range otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, str)) and not hasattr(value, "__index__"):
        raise LimitError(f"{name} must be an integer from {minimum} to {maximum}, got {value!r}")
    try:
        number = int(str(value).strip()) if isinstance(value, str) else int(value)
    except ValueError:
        raise LimitError(f"{name} must be an integer from {minimum} to {maximum}, got {value!r}") from None
    if not minimum <= number <= maximum:
        raise LimitError(f"{name} must be an integer from {minimum} to {maximum}, got {number}")
    return number


def check_rate_hz(value) -> float:
    """A control rate in Hz within :data:`RATE_HZ`."""
    low, high = RATE_HZ
    try:
        rate = float(value)
    except (TypeError, ValueError):
        rate = math.nan
    if not low <= rate <= high:  # NaN fails both
        raise LimitError(f"--rate-hz must be a positive number from {low:g} to {high:g}, got {value!r}")
    return rate


def check_fraction(value, name: str) -> float:
    """A finite number in [0, 1]."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not 0.0 <= number <= 1.0:
        raise LimitError(f"{name} must be a number from 0 to 1, got {value!r}")
    return number


def check_file(path: str | Path, limit: int, what: str) -> Path:
    """``path`` as a regular file (a link to one is fine) of at most ``limit`` bytes; LimitError otherwise.

    A device (``/dev/zero``), a FIFO or a folder is refused here, before anything reads it."""
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise LimitError(f"{what} {path} does not exist") from None
    except OSError as err:
        raise LimitError(f"{what} {path} cannot be read ({err.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise LimitError(f"{what} {path} is {kind}")
    if info.st_size > limit:
        raise LimitError(f"{what} {path} is {info.st_size / 2**20:.0f} MiB; the limit is {limit / 2**20:.0f} MiB")
    return path


def check_image_header(path: str | Path, what: str = "image") -> tuple[int, int]:
    """(width, height) of an image file from its header (Pillow reads no pixels for this), refused
    beyond :data:`MAX_IMAGE_BYTES` or :data:`MAX_IMAGE_PIXELS` (Pillow's decompression-bomb guard)."""
    from PIL import Image, UnidentifiedImageError

    path = check_file(path, MAX_IMAGE_BYTES, what)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            previous, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, MAX_IMAGE_PIXELS
            try:
                with Image.open(path) as image:
                    size = image.size
            finally:
                Image.MAX_IMAGE_PIXELS = previous
    except (Image.DecompressionBombError, Image.DecompressionBombWarning):
        raise LimitError(f"{what} {path} declares more than {MAX_IMAGE_PIXELS} pixels (a decompression bomb?); "
                         f"the limit is {int(math.sqrt(MAX_IMAGE_PIXELS))}x{int(math.sqrt(MAX_IMAGE_PIXELS))}") from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError):
        return (0, 0)  # not an image Pillow knows: the caller's decoder reports it
    if size[0] * size[1] > MAX_IMAGE_PIXELS:
        raise LimitError(f"{what} {path} is {size[0]}x{size[1]}; the limit is {MAX_IMAGE_PIXELS} pixels")
    return size


def read_json_file(path: str | Path, what: str):
    """A JSON file of at most :data:`MAX_JSON_BYTES`, parsed strictly (no NaN, no Infinity)."""
    import json

    path = check_file(path, MAX_JSON_BYTES, what)
    try:
        text = path.read_text(encoding="utf-8")
        return json.loads(text, parse_constant=_no_constant)
    except UnicodeDecodeError as err:
        raise LimitError(f"{what} {path} is not UTF-8 text ({err.reason} at byte {err.start})") from None
    except json.JSONDecodeError as err:
        raise LimitError(f"{what} {path} is not valid JSON ({err.msg}, line {err.lineno})") from None
    except _Constant as err:
        raise LimitError(f"{what} {path} holds {err}, which strict JSON does not allow") from None


class _Constant(ValueError):
    pass


def _no_constant(name: str):
    raise _Constant(name)
