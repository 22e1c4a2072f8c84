"""Typed errors of weaklfd: the CLI reports each as one line on stderr and exits with status 2."""

from __future__ import annotations


class WeakLFDError(Exception):
    """Base of every error caused by the user's input or environment (not by a bug in weaklfd)."""


class DatasetError(WeakLFDError, ValueError):
    """A dataset folder, its rows or the raw recordings it is built from are malformed."""


class TrainingDiverged(WeakLFDError, ArithmeticError):
    """A training step's loss, or the weights at an epoch's end, stopped being finite."""


class CheckpointError(WeakLFDError, ValueError):
    """A checkpoint file is missing, unreadable, not a weaklfd model, or of another task."""


class ConfigError(WeakLFDError, ValueError):
    """A model or loss configuration (a recipe's, a checkpoint's or an export's) that weaklfd cannot build."""


_SECRETS: set[str] = set()
_TOKEN_VARIABLES = ("HF_TOKEN", "HUGGING_FACE_HUB_TOKEN")


def register_secret(value: str | None) -> None:
    """Remember a token (``--token``) so that no error line of this process prints it."""
    if value and len(value) >= 6:
        _SECRETS.add(value)


def _known_secrets() -> set[str]:
    """Registered tokens, the Hub token variables and the Hub's stored token (read without importing huggingface_hub)."""
    import os
    from pathlib import Path

    found = set(_SECRETS) | {os.environ[k] for k in _TOKEN_VARIABLES if os.environ.get(k)}
    home = Path(os.environ.get("HF_HOME", Path.home() / ".cache" / "huggingface"))
    for path in (os.environ.get("HF_TOKEN_PATH"), home / "token"):
        try:
            token = Path(path).read_text(encoding="utf-8").strip() if path else ""
        except (OSError, UnicodeDecodeError):
            token = ""
        if token:
            found.add(token)
    return {s for s in found if len(s) >= 6}


def blank_secrets(text: str) -> str:
    """``text`` with every known token replaced by ``***`` (whatever a server's answer echoed)."""
    for secret in sorted(_known_secrets(), key=len, reverse=True):
        text = text.replace(secret, "***")
    return text


class EvaluationError(WeakLFDError, ValueError):
    """Bad evaluation settings (a non-positive sample count, ...)."""
