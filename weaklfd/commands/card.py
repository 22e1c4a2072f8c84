"""``weaklfd card``: a model card with measured results, from an export folder and a metrics.json.

    weaklfd card --model models/dabbing --metrics results/dabbing/hub_model/metrics.json --out model_cards/dabbing-vae_weak.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("card", help="render a model card (YAML metadata + model-index + prose) from metrics.json")
    p.add_argument("--model", required=True, type=Path, help="an export folder (weaklfd export)")
    p.add_argument("--metrics", required=True, type=Path, help="metrics.json of `weaklfd evaluate --out DIR`")
    p.add_argument("--out", required=True, type=Path, help="the card to write, e.g. model_cards/dabbing-vae_weak.md or DIR/README.md")
    p.add_argument("--dataset-id", default="weak-label-lfd", help="the dataset's Hub id (user/weak-label-lfd) for the metadata (default weak-label-lfd)")
    p.add_argument("--load-id", default=None, help="what the card tells users to load: a Hub repo id or a plain path (default: the --model folder)")
    p.add_argument("--data", type=Path, default=None, help="the training data's folder, whose robot.json says how its efforts were simulated "
                   "(default: the folder the export records, if it is here unchanged)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from huggingface_hub import ModelCard

    from weaklfd.model_card import write_card

    out = write_card(args.model, args.metrics, args.out, args.dataset_id, args.load_id, args.data)
    results = ModelCard.load(out).data.eval_results or []
    Console().print(f"wrote {out}: {len(results)} evaluation results in its model-index")
    return 0
