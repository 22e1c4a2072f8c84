"""Publish an export folder with its card to the Hugging Face Hub (``weaklfd publish``).

The folder is checked first (it loads as a :class:`~weaklfd.pretrained.WeakLabelModel`, it holds no
symbolic link, its card parses with ``ModelCard.load`` and names this folder's weights and config by
their sha256), then the model repo is created if needed and the folder uploaded in one commit. The token is read from ``HF_TOKEN`` or the logged-in token only, never from the command
line (a command line lands in shell history and ``ps``), and no message of ours contains it.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import huggingface_hub
from huggingface_hub import ModelCard

from weaklfd.errors import WeakLFDError
from weaklfd.hub import _LOGIN_HINT, _one_line, hub_errors
from weaklfd.model_card import CARD_KEY, card_identity
from weaklfd.pretrained import CONFIG_FILE, WEIGHTS_FILE, WeakLabelModel

CARD_FILE = "README.md"


class PublishError(WeakLFDError, ValueError):
    """An export folder that is not published as it is: a symbolic link in it, or a card of another model."""


def check_no_links(model_dir: Path) -> None:
    """Refuse a folder with a symbolic link anywhere in it: an upload would carry the file it points to,
    which may lie outside the folder."""
    if model_dir.is_symlink():
        raise PublishError(f"{model_dir} is a symbolic link: publish the folder it points to")
    for root, dirs, files in os.walk(model_dir, followlinks=False):
        for name in dirs + files:
            path = Path(root) / name
            if path.is_symlink():
                raise PublishError(f"{path} is a symbolic link (to {os.readlink(path)}): publish copies, not links")


def check_card_names_model(card_path: Path, loaded: ModelCard, model_dir: Path) -> None:
    """Refuse a card that does not name this folder's model: its metadata's ``weaklfd`` block must hold
    the sha256 of the folder's model.safetensors and config.json (``weaklfd card`` / ``weaklfd export`` write it)."""
    named = loaded.data.to_dict().get(CARD_KEY)
    if not isinstance(named, dict) or not named.get("weights_sha256"):
        raise PublishError(f"the model card {card_path} does not name the model's weights (no {CARD_KEY}.weights_sha256 in its "
                           f"metadata): render it with `weaklfd card --model {model_dir} ...`")
    actual = card_identity(model_dir)
    for key, what in (("weights_sha256", WEIGHTS_FILE), ("config_sha256", CONFIG_FILE)):
        if named.get(key) != actual[key]:
            raise PublishError(f"the model card {card_path} is of another model: it names {what} sha256 "
                               f"{str(named.get(key))[:12]}..., the folder's is {str(actual[key])[:12]}...")


def check_model_folder(model_dir: str | Path, card: str | Path | None = None) -> Path:
    """The card to publish with the folder: ``card`` if given, else the folder's README.md; the model must
    load, the folder hold no symbolic link, and the card parse and name this model."""
    model_dir = Path(model_dir)
    WeakLabelModel.from_pretrained(model_dir)  # PretrainedError if it is no complete export
    check_no_links(model_dir)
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
    check_card_names_model(card_path, loaded, model_dir)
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
        PublishError: a symbolic link in the folder, or a card that does not name this model.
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
        shutil.copytree(model_dir, stage, symlinks=True, ignore=shutil.ignore_patterns(".*"))  # links were refused above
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
