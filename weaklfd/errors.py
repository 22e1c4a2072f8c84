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
