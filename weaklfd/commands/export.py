"""``weaklfd export``: a Lightning checkpoint as safetensors + config.json + its model card, without optimiser state.

    weaklfd export --ckpt runs/vae_weak/version_0/checkpoints/last.ckpt --out models/dabbing --data weak-label-lfd \
        --metrics EVAL_DIR/metrics.json
    weaklfd export --ckpt CKPT --out models/dabbing --dtype float16 --data weak-label-lfd   # checked against CKPT

The folder's README.md is the model card (``weaklfd.model_card``), with the numbers of ``--metrics`` when
given and "Not measured" without; ``weaklfd publish`` uploads it and checks that it names these weights.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from weaklfd.console import cli_console


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("export", help="export a checkpoint as model.safetensors + config.json (from_pretrained loads it)")
    p.add_argument("--ckpt", required=True, type=Path, help="a weaklfd checkpoint (.ckpt)")
    p.add_argument("--out", required=True, type=Path, help="the export folder to create")
    p.add_argument("--dtype", choices=("float32", "float16"), default="float32", help="weights dtype (default float32; float16: half the size, checked)")
    p.add_argument("--data", type=Path, default=None, help="dataset folder: its test scenes go to examples/ and into the float16 check")
    p.add_argument("--check-num", default=20, help="float16 check: trajectories per test scene and label, 1 .. 1000 (default 20)")
    p.add_argument("--min-agreement", default=0.99, help="float16 check: least share of equal heuristic labels, 0 .. 1 (default 0.99)")
    p.add_argument("--metrics", type=Path, default=None, help="metrics.json of `weaklfd evaluate --out DIR` for the card (default: nothing measured)")
    p.add_argument("--dataset-id", default="weak-label-lfd", help="the dataset's Hub id (user/weak-label-lfd) for the card's metadata (default weak-label-lfd)")
    p.add_argument("--load-id", default=None, help="what the card tells users to load: a Hub repo id or a plain path (default: the --out folder)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing export folder")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from weaklfd.model_card import check_load_id, default_load_id, load_metrics, write_card
    from weaklfd.pretrained import export_checkpoint
    from weaklfd.publish import CARD_FILE

    if args.metrics is not None:
        load_metrics(args.metrics)  # a broken metrics.json is refused before anything is exported
    load_id = check_load_id(args.load_id) if args.load_id is not None else default_load_id(args.out)

    def card(stage: Path) -> Path:
        """The card of what was just exported, written into the staging folder: no export without its card, and a
        refused card leaves an existing export as it was. --data is the scenes' folder here: used for the card's
        effort model only if it is the training data."""
        return write_card(stage, args.metrics, stage / CARD_FILE, args.dataset_id, load_id, args.data, strict_data=False)

    result = export_checkpoint(args.ckpt, args.out, args.dtype, args.data, args.check_num, args.min_agreement, args.overwrite,
                               finish=card)
    console = cli_console()
    console.print(f"exported {args.ckpt} to {result['path']}: model.safetensors {result['bytes'] / 1e6:.2f} MB ({result['dtype']}), "
                  f"folder {result['total_bytes'] / 1e6:.2f} MB")
    console.print(f"wrote the model card {result['path'] / CARD_FILE}"
                  + ("" if args.metrics is not None else " (nothing measured: give --metrics to fill its tables)"))
    check = result.get("check")
    if check:
        console.print(f"float16 check: the same heuristic label as the checkpoint in {check['agreement']:.4f} of "
                      f"{check['classes_compared']} labels ({check['trajectories']} trajectories on {check['scenes']} test scenes); "
                      f"largest differences {check['max_abs_position_rad']:.2e} rad, {check['max_abs_effort_nm']:.2e} N m")
    return 0
