"""Publish an export folder with its card to the Hugging Face Hub (``weaklfd publish``).

The folder is checked first (it loads as a :class:`~weaklfd.pretrained.WeakLabelModel`, its card
parses with ``ModelCard.load``), then the model repo is created if needed and the folder uploaded in
one commit. The token is read from ``HF_TOKEN`` or the logged-in token only, never from the command
line (a command line lands in shell history and ``ps``), and no message of ours contains it.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import huggingface_hub
from huggingface_hub import ModelCard

from weaklfd.errors import WeakLFDError
from weaklfd.hub import _LOGIN_HINT, _one_line, hub_errors
from weaklfd.pretrained import CONFIG_FILE, WEIGHTS_FILE, WeakLabelModel

CARD_FILE = "README.md"


def check_model_folder(model_dir: str | Path, card: str | Path | None = None) -> Path:
    """The card to publish with the folder: ``card`` if given, else the folder's README.md; both
    the model and the card must load."""
    model_dir = Path(model_dir)
    WeakLabelModel.from_pretrained(model_dir)  # PretrainedError if it is no complete export
    card_path = Path(card) if card is not None else model_dir / CARD_FILE
    if not card_path.is_file():
        raise WeakLFDError(
            f"no model card {card_path}: render one with `weaklfd card --model {model_dir} --metrics metrics.json "
            f"--out {model_dir / CARD_FILE}` or pass --card"
        )
    try:
        loaded = ModelCard.load(card_path)
    except Exception as err:  # huggingface_hub raises ValueError/yaml errors for a broken header
        raise WeakLFDError(f"the model card {card_path} does not parse: {_one_line(err)}") from None
    if loaded.data.library_name != "weaklfd":
        raise WeakLFDError(f"the model card {card_path} is not a weaklfd card (library_name {loaded.data.library_name!r})")
    return card_path


def push_model(model_dir: str | Path, repo_id: str, card: str | Path | None = None, private: bool = False) -> str:
    """Check an export folder, create the Hub model repo if needed and upload the folder and card.

    Args:
        model_dir: an export folder (``weaklfd export``).
        repo_id: ``user/name`` of the model repository.
        card: the card to publish as README.md; the folder's own README.md if None.
        private: create the repository as private (an existing one keeps its visibility).

    Returns:
        The URL of the model repository.

    Raises:
        PretrainedError: the folder is not a complete export (nothing is uploaded).
        WeakLFDError: no card, no token, no network / offline mode, or the Hub refused a request.
    """
    model_dir = Path(model_dir)
    card_path = check_model_folder(model_dir, card)
    token = huggingface_hub.get_token()
    if not token:
        raise WeakLFDError(f"no Hugging Face token to publish {repo_id} with ({_LOGIN_HINT})")
    api = huggingface_hub.HfApi(token=token)
    with tempfile.TemporaryDirectory(prefix="weaklfd-publish-") as tmp:
        stage = Path(tmp) / model_dir.name
        shutil.copytree(model_dir, stage, ignore=shutil.ignore_patterns(".*"))
        shutil.copyfile(card_path, stage / CARD_FILE)
        with hub_errors("publishing", repo_id, secret=token):
            repo_url = api.create_repo(repo_id, repo_type="model", exist_ok=True, private=private)
            api.upload_folder(
                folder_path=str(stage), repo_id=repo_id, repo_type="model",
                commit_message=f"weaklfd publish: {CONFIG_FILE}, {WEIGHTS_FILE} and the model card",
            )
    if isinstance(repo_url, str):  # RepoUrl is a str
        return str(repo_url)
    return f"{huggingface_hub.constants.ENDPOINT}/{repo_id}"
