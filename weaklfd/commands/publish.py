"""``weaklfd publish``: push an export folder with its model card to the Hugging Face Hub.

    weaklfd publish --model models/dabbing --repo-id you/weaklfd-dabbing [--card model_cards/dabbing-vae_weak.md]

The card (the folder's README.md, which `weaklfd export` writes) must name the folder's weights and
config by their sha256, and the folder must hold no symbolic link; otherwise nothing is uploaded.
The token comes from HF_TOKEN or `hf auth login`, never from the command line.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("publish", help="push an export folder and its card to the Hugging Face Hub")
    p.add_argument("--model", required=True, type=Path, help="an export folder (weaklfd export)")
    p.add_argument("--repo-id", required=True, help="user/name of the model repository")
    p.add_argument("--card", type=Path, default=None, help="the card to publish as README.md (default: the folder's README.md); it must name this model")
    p.add_argument("--private", action="store_true", help="create the repository as private")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from weaklfd.publish import push_model

    url = push_model(args.model, args.repo_id, card=args.card, private=args.private)
    Console().print(f"published {args.model} to {url}")
    return 0
