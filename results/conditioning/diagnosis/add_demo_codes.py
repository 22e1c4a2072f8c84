"""Give a checkpoint saved before the mixture sampler (session 30) the demonstration codes it would have kept.

``LabelGaussianCallback.fit`` now also keeps the mean code and the weak labels of every demonstration the
label Gaussians are fitted to (the ``mixture`` sampler's data). This runs the same fit on the run's own
training split (its config.yaml's data settings) with the recipe's callback arguments, checks that the
label Gaussians it refits are the stored ones (it prints the largest difference), keeps the stored
Gaussians, adds the codes, and writes OUT. Nothing else in the checkpoint changes.

    python results/conditioning/diagnosis/add_demo_codes.py CKPT OUT [--data weak-label-lfd]

SIMULATED data.
"""

from __future__ import annotations

import torch

from checkpoints_cli import callback_args, rewrite_args, run_datamodule  # beside this script
from weaklfd.callbacks import LabelGaussianCallback
from weaklfd.checkpoint import load_module


def main() -> None:
    args = rewrite_args(__doc__)
    config, dm = run_datamodule(args.ckpt, args.data)
    module = load_module(args.ckpt)
    stored = {k: v.clone() for k, v in module.state_dict().items() if k.startswith("gauss_")}
    LabelGaussianCallback(**callback_args(config)).fit(module, dm.train_set)
    diff = max(float((module.state_dict()[k] - v).abs().max()) for k, v in stored.items())
    ckpt = torch.load(args.ckpt, map_location="cpu", weights_only=False)
    ckpt["state_dict"] = {**ckpt["state_dict"], "demo_codes": module.demo_codes.clone(), "demo_labels": module.demo_labels.clone()}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    torch.save(ckpt, args.out)
    print(f"{args.ckpt}: {len(module.demo_codes)} demonstration codes; refitted label Gaussians differ from the stored by at most {diff:.3g} -> {args.out}")


if __name__ == "__main__":
    main()
