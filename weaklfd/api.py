"""Helpers of the public API (``from weaklfd import ...``) that take a task name where the library takes a schema."""

from __future__ import annotations

from pathlib import Path

from datamodules.datamodule import load_local
from datamodules.validate import validate_dataset_dir
from weaklfd.schema import TaskSchema, task_schema
from weaklfd.spec import parse_spec as _parse


def parse_spec(text: str, task: str | TaskSchema = "dabbing") -> dict[str, str]:
    """Read a specification as group -> label word.

    Args:
        text: e.g. ``"press softly and slowly behind the cube"``.
        task: ``dabbing``, ``pouring``, or a :class:`~weaklfd.schema.TaskSchema`.

    Example:
        >>> parse_spec("press softly and slowly behind the cube")
        {'depth': 'behind', 'force': 'soft', 'speed': 'slow'}
        >>> parse_spec("pour partially into the blue cup", "pouring")
        {'cup': 'blue_cup', 'amount': 'partially'}
    """
    return _parse(text, task if isinstance(task, TaskSchema) else task_schema(task))


def load_dataset_folder(path: str | Path = "weak-label-lfd", task: str = "dabbing", split: str | None = None):
    """A weak-label-lfd dataset folder (``weaklfd data build``), checked, as Hugging Face datasets.

    Args:
        path: the dataset folder.
        task: its config: ``dabbing`` or ``pouring``.
        split: ``train`` or ``test``; every split (a DatasetDict) if None.
    """
    validate_dataset_dir(path, task)
    return load_local(path, task, split=split)
