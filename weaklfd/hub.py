"""Publish a dataset folder to the Hugging Face Hub (``weaklfd data push``).

Nothing here runs at import time or in the default tests: the Hub is contacted only by
:func:`push_dataset`, and every failure of that contact becomes one :class:`WeakLFDError` line.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import huggingface_hub
from huggingface_hub.errors import HfHubHTTPError, HFValidationError, LocalTokenNotFoundError

from datamodules.validate import validate_dataset_dir
from weaklfd.errors import WeakLFDError, blank_secrets, register_secret

_LOGIN_HINT = "set HF_TOKEN or run `hf auth login`, and check the network"


def _one_line(err: BaseException, limit: int = 240) -> str:
    text = blank_secrets(" ".join(str(err).split())) or type(err).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _transport_errors() -> tuple[type[BaseException], ...]:
    """Network failures of whichever HTTP client huggingface_hub uses (all OSError or httpx-like)."""
    errors: list[type[BaseException]] = [OSError]  # ConnectionError, requests' errors, OfflineModeIsEnabled
    for module in ("httpx2", "httpx"):
        try:
            errors.append(importlib.import_module(module).TransportError)
        except (ImportError, AttributeError):
            continue
    return tuple(errors)


@contextmanager
def hub_errors(action: str, repo_id: str, secret: str | None = None) -> Iterator[None]:
    """Every Hub failure inside the block as one WeakLFDError line (``action``: "pushing",
    "publishing"), with ``secret`` (a token) blanked from the messages should a library echo it."""
    register_secret(secret)

    def text(err: BaseException) -> str:
        return _one_line(err)  # every known token blanked (weaklfd.errors.blank_secrets)

    try:
        yield
    except HFValidationError as err:
        raise WeakLFDError(f"invalid Hub repo id {repo_id!r}: {text(err)}") from None
    except LocalTokenNotFoundError as err:
        raise WeakLFDError(f"no Hugging Face token: {text(err)} ({_LOGIN_HINT})") from None
    except HfHubHTTPError as err:
        status = getattr(getattr(err, "response", None), "status_code", None)
        raise WeakLFDError(
            f"the Hugging Face Hub refused {action} {repo_id}" + (f" (HTTP {status})" if status else "")
            + f": {text(err)} ({_LOGIN_HINT})"
        ) from None
    except _transport_errors() as err:
        raise WeakLFDError(f"cannot reach the Hugging Face Hub: {text(err)} ({_LOGIN_HINT})") from None


def push_dataset(path: str | Path, repo_id: str, token: str | None = None, private: bool = False) -> str:
    """Validate a dataset folder, create the Hub dataset repo if needed and upload the folder.

    Args:
        path: the dataset folder (README.md, configs, parquet files, stats).
        repo_id: ``user/name`` of the dataset repository.
        token: a Hub token with write access; the logged-in token or ``HF_TOKEN`` if None.
        private: create the repository as private (an existing one keeps its visibility).

    Returns:
        The URL of the dataset repository.

    Raises:
        DatasetError: the folder is not a valid dataset folder (nothing is uploaded).
        WeakLFDError: no token, no network / offline mode, or the Hub refused a request.
    """
    validate_dataset_dir(path)
    token = token or huggingface_hub.get_token()
    if not token:
        raise WeakLFDError(f"no Hugging Face token to push {repo_id} with ({_LOGIN_HINT})")
    api = huggingface_hub.HfApi(token=token)
    with hub_errors("pushing", repo_id, secret=token):
        repo_url = api.create_repo(repo_id, repo_type="dataset", exist_ok=True, private=private)
        api.upload_folder(folder_path=str(path), repo_id=repo_id, repo_type="dataset")
    if isinstance(repo_url, str):  # RepoUrl is a str
        return str(repo_url)
    return f"{huggingface_hub.constants.ENDPOINT}/datasets/{repo_id}"
