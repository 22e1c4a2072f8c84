"""Where a result comes from: a checkpoint's content hash and the variant its hyper-parameters name.

One definition for ``metrics.json`` (:mod:`weaklfd.evaluation`), exports and cards
(:mod:`weaklfd.pretrained`) and the study (:mod:`weaklfd.reproduce`), so they agree on both.

The CLI's parsers read :data:`VARIANTS` from here, so this module imports torch and Lightning only
inside :func:`environment` (importing them cost about 6 s of every ``weaklfd --help`` on the
2-core machine).
"""

from __future__ import annotations

import hashlib
import platform
from importlib import metadata
from pathlib import Path

VARIANTS: tuple[str, ...] = ("vae", "vae_weak", "aae", "aae_weak", "gs", "gs_weak")
PAPER_NAMES = {"vae": "VAE", "vae_weak": "VAE-weak", "aae": "AAE", "aae_weak": "AAE-weak", "gs": "GS", "gs_weak": "GS-weak"}
FAMILIES = {"GaussianKL": "vae", "AdversarialUniform": "aae", "GumbelSoftmaxGroups": "gs"}  # regulariser -> variant


def sha256_file(path: str | Path) -> str:
    """Hex SHA-256 of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def variant_name(hparams: dict) -> str:
    """``vae``, ``aae`` or ``gs`` from the regulariser, ``_weak`` when trained with weak labels, from a module's
    hyper-parameters (``network`` and ``losses``; or the flat ones of a file written before they were split).

    Example:
        >>> variant_name({"network": {"regularizer": {"class_path": "weaklfd.nn.GaussianKL"}},
        ...               "losses": [{"class_path": "weaklfd.losses.WeakLabels", "init_args": {"weight": 300.0}}]})
        'vae_weak'
        >>> variant_name({"regularizer": {"class_path": "weaklfd.nn.AdversarialUniform"}, "gamma": 0})
        'aae'
    """
    if "network" in hparams or "losses" in hparams:
        regularizer = (hparams.get("network") or {}).get("regularizer") or {"class_path": "GaussianKL"}
        losses = hparams.get("losses")
        losses = [{"class_path": "WeakLabels", "init_args": {"weight": 10.0}}] if losses is None else losses
        weak = any(str(t.get("class_path", "")).endswith("WeakLabels") and float((t.get("init_args") or {}).get("weight", 1.0)) > 0
                   for t in losses if isinstance(t, dict))
    else:
        regularizer, weak = hparams.get("regularizer") or {}, float(hparams.get("gamma", 0.0)) > 0
    name = str(regularizer.get("class_path", "") if isinstance(regularizer, dict) else regularizer).rpartition(".")[2]
    return FAMILIES.get(name, name.lower() or "unknown") + ("_weak" if weak else "")


def data_fingerprint(data: str | Path, task: str) -> dict:
    """``{"path", "sha256": {file: hex}}`` of one task's files in a local dataset folder (its parquet
    splits and JSON metadata), so a result names the exact data it was computed from."""
    folder = Path(data) / task
    files = sorted(p for p in folder.glob("*") if p.suffix in (".parquet", ".json")) if folder.is_dir() else []
    return {"path": str(data), "sha256": {p.name: sha256_file(p) for p in files}}


def package_version(name: str, missing: str | None = None) -> str | None:
    """The installed distribution's version, or ``missing`` where it is not installed.

    Example:
        >>> package_version("no-such-distribution", "unknown")
        'unknown'
    """
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return missing


# what builds the data or the model besides torch: their versions go into metrics.json too (read from
# the installed distributions, nothing imported)
PACKAGES = ("datasets", "pyarrow", "pillow", "opencv-python-headless", "pytorch-kinematics", "torchmetrics",
            "scikit-learn")


def environment() -> dict:
    """The library versions and CPU kernel level a result was computed with. The same seed and data
    give the same digits only where these match: a fresh machine and venv gave another epoch-0 loss
    (1321.02 against 1301.29) for the same recipe, seed and data bytes, and another fresh venv built
    other training-split bytes from the same simulator seed (docs/data.md)."""
    import lightning  # heavy: only where a record is written, not for the CLI's parsers
    import numpy
    import torch

    return {
        "python": platform.python_version(), "torch": torch.__version__, "lightning": lightning.__version__,
        "numpy": numpy.__version__, "machine": platform.machine(), "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "packages": {name: package_version(name) for name in PACKAGES},
    }
