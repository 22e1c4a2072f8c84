"""Give a checkpoint trained before the image_code_norm fix (commit 31fea87) the evaluation it would have had.

Training never read BatchNorm's moving average (training standardises over the batch), so a checkpoint
trained with ``image_code_norm: true`` before the fix has the weights the fixed code would have
reached. What differs is state computed in eval mode at the epoch's end: the code's evaluation
statistics and the label Gaussians fitted with them. This recomputes both, as the fixed code does
(``WeakLabelModule.refresh_image_code_statistics`` over the training samples of the run's own data
settings, then ``LabelGaussianCallback`` with the recipe's arguments), and writes OUT. It prints
the validation scene loss with the old and the new statistics.

    python results/conditioning/diagnosis/refresh_image_code_statistics.py CKPT OUT [--data weak-label-lfd]

SIMULATED data.
"""

from __future__ import annotations

import torch

from checkpoints_cli import callback_args, rewrite_args, run_datamodule  # beside this script
from weaklfd.callbacks import LabelGaussianCallback
from weaklfd.checkpoint import load_module
from weaklfd.nn.losses import scene_loss


@torch.no_grad()
def val_scene_loss(module, dm) -> float:
    module.eval()
    i = module.image_encoder(dm.val_set.images.float() / 255.0)
    return float(scene_loss(module.scene_head(i), dm.val_set.landmarks))


def main() -> None:
    args = rewrite_args(__doc__)
    config, dm = run_datamodule(args.ckpt, args.data)
    module = load_module(args.ckpt)
    before = val_scene_loss(module, dm)
    module.refresh_image_code_statistics(dm.train_set)
    after = val_scene_loss(module, dm)
    LabelGaussianCallback(**callback_args(config)).fit(module, dm.train_set)
    ckpt = torch.load(args.ckpt, map_location="cpu", weights_only=False)
    ckpt["state_dict"] = {k: v.detach().clone() for k, v in module.state_dict().items()}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    torch.save(ckpt, args.out)
    print(f"{args.ckpt}: validation scene loss {before:.4g} with the moving average, {after:.4g} with the training statistics -> {args.out}")


if __name__ == "__main__":
    main()
