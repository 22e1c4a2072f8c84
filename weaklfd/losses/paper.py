"""The paper's loss (eq. 5): alpha * MSE + beta * R + gamma * sum_j 1[y_j present] CE_j."""

from __future__ import annotations

import torch
from torch import nn

from weaklfd.errors import ConfigError
from weaklfd.losses.base import LossTerm, Step
from weaklfd.metrics.label_accuracy import LabelAccuracy
from weaklfd.nn.heads import LabelHeads, masked_cross_entropy
from weaklfd.schema import LABELS, TRAJECTORY

STAGES = ("train", "val", "test")


class Reconstruction(LossTerm):
    """alpha * MSE: the squared error summed over the T x 14 normalised values, averaged over the batch.

    Args:
        weight: alpha (paper: 1).
    """

    name = "mse"
    summary = "MSE"

    def forward(self, step: Step):
        mse = (step.out["recon"] - step.batch[TRAJECTORY]).pow(2).sum(dim=(1, 2)).mean()
        return [self.weight * mse], {self.name: mse}


class LatentRegularization(LossTerm):
    """beta * R: the regulariser's KL to the prior (VAE, GS), or the encoder's loss against the AAE's
    discriminator, which this term owns and trains (:meth:`discriminator_loss`).

    Args:
        weight: beta (paper: 0.1).
        unaligned: the KL weight of the latent axes tied to no concept group (None: ``weight``); larger is a
            tighter bottleneck there, so what the labels' axes and the image code carry is not duplicated.
        discriminator_hidden: widths of the AAE discriminator's hidden layers.
    """

    name = "reg"
    summary = "regulariser"

    def __init__(self, weight: float = 0.1, unaligned: float | None = None, discriminator_hidden: tuple[int, ...] = (64, 64)):
        super().__init__(weight)
        if unaligned is not None and not (self.weight > 0 and float(unaligned) >= 0):
            raise ConfigError(f"LatentRegularization: unaligned needs weight > 0 and unaligned >= 0, got {weight}, {unaligned}")
        self.unaligned = None if unaligned is None else float(unaligned)
        self.discriminator_hidden = tuple(int(h) for h in discriminator_hidden)

    def init_args(self) -> dict:
        return {"weight": self.weight, "unaligned": self.unaligned, "discriminator_hidden": list(self.discriminator_hidden)}

    def setup(self, net) -> None:
        super().setup(net)
        config = net.config
        if self.unaligned is not None:
            weights = torch.full((config.latent_dim,), self.unaligned / self.weight)
            weights[list(config.group_axes)] = 1.0
            net.regularizer.set_axis_weights(weights)
        if net.regularizer.adversarial:
            layers, d = [], config.latent_dim
            for h in self.discriminator_hidden:
                layers += [nn.Linear(d, h), nn.LeakyReLU(0.2)]
                d = h
            self.discriminator = nn.Sequential(*layers, nn.Linear(d, 1))
        self._prior = net.regularizer.prior

    def forward(self, step: Step):
        out = step.out
        if hasattr(self, "discriminator"):  # the encoder's adversarial loss: make c pass for a prior sample
            logits = self.discriminator(out["c"])
            reg = nn.functional.binary_cross_entropy_with_logits(logits, torch.ones_like(logits))
        else:
            reg = step.net.regularizer.penalty(out["mean"], out["logvar"], out)
        return [self.weight * reg], {self.name: reg}

    def discriminator_loss(self, c: torch.Tensor, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """BCE of telling prior samples (1) from encoded c (0), and the discriminator's accuracy."""
        real = self._prior(c.shape[0], generator).to(c)
        logits = self.discriminator(torch.cat([real, c.detach()]))
        target = torch.cat([torch.ones(len(real), 1), torch.zeros(len(c), 1)]).to(logits)
        loss = nn.functional.binary_cross_entropy_with_logits(logits, target)
        return loss, ((logits > 0).to(target) == target).float().mean()


class WeakLabels(LossTerm):
    """gamma * CE: one linear head per concept group on its latent axis, p(y_j | c_j), trained on the weak
    labels; averaged over the samples that carry a label. Under GS with ``label_logits`` the categoricals'
    logits q(y_j | x, i) get the labels' cross-entropy too. Logs the heads' accuracy as ``stage/acc``.

    Args:
        weight: gamma (paper: 10; a variant without weak labels lists no WeakLabels term).
    """

    name = "ce"
    summary = "weak-label cross-entropy"

    def setup(self, net) -> None:
        super().setup(net)
        self.heads = LabelHeads(list(net.config.group_sizes), list(net.config.group_axes))
        self.metrics = nn.ModuleDict({f"{s}_acc": LabelAccuracy(net.schema) for s in STAGES})
        self._group_logits = bool(getattr(net.regularizer, "label_logits", False))

    def forward(self, step: Step):
        logits = self.heads(step.out["c"])
        labels = step.batch[LABELS]
        ce = masked_cross_entropy(logits, labels)
        if self._group_logits and "group_logits" in step.out:  # GS: supervise q(y_j | x, i) itself
            ce = ce + masked_cross_entropy(step.out["group_logits"], labels)
        self.metrics[f"{step.stage}_acc"].update(torch.stack([lg.argmax(-1) for lg in logits], dim=1), labels)
        return [self.weight * ce], {self.name: ce}

    def epoch_logs(self, stage: str) -> dict[str, torch.Tensor]:
        metric = self.metrics[f"{stage}_acc"]
        per_label = {f"acc/{k}": v for k, v in metric.as_dict(metric.compute()).items() if v == v}  # drop NaN
        metric.reset()
        return {**per_label, "acc": torch.tensor(list(per_label.values())).mean()} if per_label else {}
