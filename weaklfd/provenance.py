"""Where a result comes from: a checkpoint's content hash and the variant its hyper-parameters name.

One definition for ``metrics.json`` (:mod:`weaklfd.evaluation`), exports and cards
(:mod:`weaklfd.pretrained`) and the study (:mod:`weaklfd.reproduce`), so they agree on both.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

FAMILIES = {"GaussianKL": "vae", "AdversarialUniform": "aae", "GumbelSoftmaxGroups": "gs"}  # regulariser -> variant


def sha256_file(path: str | Path) -> str:
    """Hex SHA-256 of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def variant_name(hparams: dict) -> str:
    """``vae``, ``aae`` or ``gs`` from the regulariser (another class: its name, lower-cased),
    ``_weak`` when trained with labels (gamma > 0).

    Example:
        >>> variant_name({"regularizer": {"class_path": "weaklfd.nn.GaussianKL"}, "gamma": 300.0})
        'vae_weak'
        >>> variant_name({"regularizer": {"class_path": "mine.MyPrior"}, "gamma": 0})
        'myprior'
    """
    name = str((hparams.get("regularizer") or {}).get("class_path", "")).rpartition(".")[2]
    family = FAMILIES.get(name, name.lower() or "unknown")
    return family + ("_weak" if float(hparams.get("gamma", 0.0)) > 0 else "")
