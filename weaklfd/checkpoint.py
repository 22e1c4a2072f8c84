"""Reading weaklfd checkpoints safely: one typed error for a missing, corrupt or foreign file.

The file's bytes are read once, unpickled with ``weights_only=True`` (tensors and plain containers,
never code), and the model is built from that same checked dict (:func:`weaklfd.pretrained.load_model`):
nothing opens the path a second time, so a file swapped after the check (a flipped symlink) cannot run code.
"""

from __future__ import annotations

import io
from pathlib import Path

import torch

from weaklfd.errors import CheckpointError
from weaklfd.limits import MAX_MODEL_BYTES, LimitError, check_file

__all__ = ["CheckpointError", "read_checkpoint"]

COUNTERS = ("epoch", "global_step")  # a checkpoint's progress, integers when Lightning wrote it


def _one_line(err: BaseException, limit: int = 200) -> str:
    return " ".join(str(err).split())[:limit] or type(err).__name__


def read_checkpoint(path: str | Path, task: str | None = None) -> dict:
    """Load a checkpoint's dict on the CPU (tensors only, no code) and check it is a weaklfd model.

    Args:
        path: the .ckpt file.
        task: when given, the task the checkpoint must have been trained on.

    Raises:
        CheckpointError: missing, unreadable, corrupt, not a weaklfd checkpoint, its epoch or global_step
            not an integer, or of another task.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():  # a device (/dev/zero), a FIFO or a huge file is refused before reading
        try:
            check_file(path, MAX_MODEL_BYTES, "checkpoint")
        except LimitError as err:
            raise CheckpointError(str(err)) from None
    try:
        with open(path, "rb") as f:  # one open: every later step uses these bytes
            data = f.read()
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {path} does not exist") from None
    except IsADirectoryError:
        raise CheckpointError(f"checkpoint {path} is a folder, not a file") from None
    except OSError as err:
        raise CheckpointError(f"checkpoint {path} cannot be read ({_one_line(err)})") from None
    try:
        ckpt = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises RuntimeError, UnpicklingError, EOFError, ... for bad files
        raise CheckpointError(f"checkpoint {path} is corrupt or not a PyTorch checkpoint ({type(err).__name__})") from None
    hparams = ckpt.get("hyper_parameters") if isinstance(ckpt, dict) else None
    if not isinstance(hparams, dict) or not isinstance(ckpt.get("state_dict"), dict) or "task" not in hparams:
        raise CheckpointError(f"checkpoint {path} is not a weaklfd model checkpoint (no task in its hyper-parameters)")
    for key in COUNTERS:  # Lightning resumes the loops from them: text or a float would fail later, or silently
        value = ckpt.get(key)
        if key in ckpt and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
            raise CheckpointError(f"checkpoint {path}: its {key} is {value!r}, not a non-negative integer")
    if task is not None and hparams["task"] != task:
        raise CheckpointError(f"checkpoint {path} is a {hparams['task']} model, not {task}")
    return ckpt
