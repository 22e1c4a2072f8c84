"""The training loop of every variant: a :class:`~weaklfd.model.WeakLabelNet` and its loss terms.

Variants are configuration (``recipes/*.yaml``): the network's regulariser (VAE ``GaussianKL``; AAE
``AdversarialUniform``, trained with two optimisers; GS ``GumbelSoftmaxGroups``) and the list of loss terms
(:mod:`weaklfd.losses`; a variant without weak labels lists no ``WeakLabels``). Each step sums the terms in the
listed order and logs each as ``stage/<term>``; a loss or weight that stops being finite ends the fit.
"""

from __future__ import annotations

import warnings
from typing import Any, Optional

import lightning as L
import numpy as np
import torch

from weaklfd.errors import CheckpointError, TrainingDiverged
from weaklfd.losses import Step, loss_terms
from weaklfd.losses.paper import WeakLabels
from weaklfd.model.config import Architecture, ModelConfig, json_ready
from weaklfd.model.network import WeakLabelNet
from weaklfd.schema import DEMO_ID, IMAGE, LABELS, TRAJECTORY

# the random streams of a step, by name; each number seeds its own generator (never renumber one)
STREAMS = {"train": 0, "val": 1, "test": 2, "disc": 3, "train_transport": 10, "val_transport": 11, "test_transport": 12,
           "train_transport_donor": 20, "val_transport_donor": 21, "test_transport_donor": 22}
DIVERGED_HINT = "any checkpoint written holds the last finite epoch"  # what both TrainingDiverged lines tell the user


def _key(term) -> str:
    """``PressTransport`` -> ``press_transport``: the term's name in the module's state."""
    name = type(term).__name__
    return "".join(f"_{ch.lower()}" if ch.isupper() and k else ch.lower() for k, ch in enumerate(name))


class WeakLabelModule(L.LightningModule):
    """Image-conditioned trajectory model with weakly supervised latent axes, and how it is trained.

    Args:
        task: the dataset config (linked from the DataModule).
        group_sizes: labels per concept group (linked from the DataModule).
        group_axes: the latent axis tied to each group (linked from the DataModule).
        trajectory_shape: (T, channels) of the normalised trajectories (linked from the DataModule).
        network: the architecture (:class:`~weaklfd.model.config.Architecture`).
        losses: the loss terms, each ``{class_path: weaklfd.losses.<Term>, init_args: {weight: ...}}``
            (:mod:`weaklfd.losses`); None: the paper's (reconstruction, regulariser, weak labels).
        lr: Adam learning rate of the autoencoder.
        betas: Adam betas.
        eps: Adam epsilon.
        weight_decay: Adam weight decay.
        discriminator_lr: Adam learning rate of the AAE's discriminator.
        noise_seed: seed of the reparameterisation, Gumbel, prior and permutation draws of training.
    """

    def __init__(
        self,
        task: str = "dabbing",
        group_sizes: list[int] = (2, 2, 2, 2, 2),
        group_axes: list[int] = (0, 1, 2, 3, 4),
        trajectory_shape: tuple[int, int] = (240, 14),
        network: Optional[Architecture] = None,
        losses: Optional[list[dict[str, Any]]] = None,
        lr: float = 1e-3,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
        weight_decay: float = 0.0,
        discriminator_lr: float = 1e-3,
        noise_seed: int = 0,
    ):
        super().__init__()
        config = ModelConfig.build(network, task=task, group_sizes=group_sizes, group_axes=group_axes, trajectory_shape=trajectory_shape)
        self.net = WeakLabelNet(config)
        terms = loss_terms(losses)
        for term in terms:
            term.setup(self.net)
        self.losses = torch.nn.ModuleDict({_key(t): t for t in terms})
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*is an instance of `nn.Module`")
            self.save_hyperparameters()
        # checkpoints hold plain data, never objects
        self.hparams["network"] = config.architecture().to_dict()
        self.hparams["losses"] = [t.spec() for t in terms]
        for name in ("group_sizes", "group_axes", "trajectory_shape", "betas"):
            self.hparams[name] = json_ready(self.hparams[name])
        self.automatic_optimization = not self.net.regularizer.adversarial
        self._epoch_sums: dict[str, tuple[torch.Tensor, torch.Tensor]] = {}  # key -> (sum of value * batch, batch count)

    @property
    def schema(self):
        return self.net.schema

    @property
    def weak_labels(self) -> WeakLabels | None:
        """The weak-label term (its heads), or None for a variant trained without labels."""
        term = self.losses["weak_labels"] if "weak_labels" in self.losses else None
        return term if term is not None and term.weight > 0 else None

    # ----------------------------------------------------------------------------- one step
    def _noise(self, stream: str, batch_idx: int) -> torch.Generator:
        """The generator of one stream of a step's draws: a pure function of (seed, stream, step, batch, rank),
        so ``--ckpt_path last`` continues exactly the same random stream."""
        key = [self.hparams.noise_seed, STREAMS[stream], self.global_step, batch_idx, self.global_rank]
        return torch.Generator().manual_seed(int(np.random.SeedSequence(key).generate_state(1, np.uint64)[0] >> 1))

    def _losses(self, batch: dict, stage: str, batch_idx: int = 0) -> tuple[torch.Tensor, dict, torch.Tensor]:
        """The step's loss, the values to log, and c."""
        out = self.net(batch[IMAGE], batch[TRAJECTORY], self._noise(stage, batch_idx), self.global_step)
        step = Step(self.net, batch, out, stage, lambda name: self._noise(f"{stage}_{name}", batch_idx))
        loss, logs = None, {}
        for term in self.losses.values():
            parts, values = term(step)
            for part in parts:
                loss = part if loss is None else loss + part
            logs.update({f"{stage}/{k}": v for k, v in values.items()})
        logs[f"{stage}/loss"] = loss
        if len(out["i"]) > 1:  # a constant image code (the model ignores the scene) shows as ~0
            logs[f"{stage}/image_code_std"] = out["i"].detach().std(0).mean()
        if "tau" in out:
            logs[f"{stage}/tau"] = torch.tensor(out["tau"])
        return loss, logs, out["c"]

    def training_step(self, batch: dict, batch_idx: int):
        loss, logs, c = self._losses(batch, "train", batch_idx)
        self._check_finite(loss)
        if self.net.regularizer.adversarial:
            opt_ae, opt_disc = self.optimizers()
            opt_ae.zero_grad()
            self.manual_backward(loss)
            opt_ae.step()
            disc_loss, disc_acc = self.losses["latent_regularization"].discriminator_loss(c, self._noise("disc", batch_idx))
            self._check_finite(disc_loss, "discriminator loss")
            opt_disc.zero_grad()
            self.manual_backward(disc_loss)
            opt_disc.step()
            logs.update({"train/disc_loss": disc_loss, "train/disc_acc": disc_acc})
        self._accumulate(logs, len(batch[LABELS]))
        return loss

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        self._accumulate(self._losses(batch, "val", batch_idx)[1], len(batch[LABELS]))

    def test_step(self, batch: dict, batch_idx: int) -> None:
        self._accumulate(self._losses(batch, "test", batch_idx)[1], len(batch[LABELS]))

    def predict_step(self, batch: dict, batch_idx: int) -> dict[str, torch.Tensor]:
        """A batch's reconstruction and codes, on the CPU (``weaklfd predict`` writes them to predictions.pt).

        Returns ``reconstruction`` (B, T, C) normalised, its joint ``positions`` and ``efforts`` (B, T, 7),
        the image code ``i`` (B, I), the posterior ``mean`` and ``logvar`` and its draw ``c`` (B, Z), and the
        batch's ``labels`` (B, G) and ``demo_id`` (B,). The draw comes from the test stream: the same every run.
        """
        out = self.net(batch[IMAGE], batch[TRAJECTORY], self._noise("test", batch_idx), self.global_step)
        positions, efforts = self.net.denormalize(out["recon"])
        values = {"reconstruction": out["recon"], "positions": positions, "efforts": efforts,
                  **{k: out[k] for k in ("i", "mean", "logvar", "c")}, "labels": batch[LABELS], "demo_id": batch[DEMO_ID]}
        return {k: v.detach().cpu() for k, v in values.items()}

    def _check_finite(self, loss: torch.Tensor, what: str = "loss") -> None:
        """Stop a diverged fit at once rather than train on NaN: the checkpoints keep the last finite epoch."""
        if not bool(torch.isfinite(loss)):
            raise TrainingDiverged(
                f"training diverged: the {what} is {float(loss.detach())} at epoch {self.current_epoch}, step {self.global_step}; "
                f"{DIVERGED_HINT} (lower --model.lr, or try another seed)"
            )

    # ----------------------------------------------------------------------------- logging
    def _accumulate(self, logs: dict, batch_size: int) -> None:
        """Sum a step's values for their epoch means: the float32 sum of value * batch size over the int64 sum of
        batch sizes that ``self.log(..., on_epoch=True)`` computes, without its per-step bookkeeping (about a
        tenth of a training step here: ``weaklfd bench train``)."""
        for key, value in logs.items():
            value = value.detach() if isinstance(value, torch.Tensor) else torch.tensor(value)
            if value.dtype not in (torch.float32, torch.float64):
                value = value.to(torch.get_default_dtype())
            total, count = self._epoch_sums.get(key, (torch.tensor(0.0), torch.tensor(0)))
            self._epoch_sums[key] = (total + value * batch_size, count + batch_size)

    def _log_epoch(self, stage: str) -> None:
        prefix = f"{stage}/"
        means = {k: total / count for k, (total, count) in self._epoch_sums.items() if k.startswith(prefix)}
        for key in means:
            del self._epoch_sums[key]
        for term in self.losses.values():
            means.update({f"{prefix}{k}": v for k, v in term.epoch_logs(stage).items()})
        if means:
            self.log_dict(means, prog_bar=False, on_epoch=True, on_step=False)

    def on_train_epoch_end(self) -> None:
        # before the checkpoint callbacks (Lightning runs them after this hook): no NaN weights in last.ckpt
        bad = next((name for name, p in self.named_parameters() if not bool(torch.isfinite(p).all())), None)
        if bad is not None:
            raise TrainingDiverged(f"training diverged: {bad} is not finite at the end of epoch {self.current_epoch}; {DIVERGED_HINT}")
        self._log_epoch("train")

    def on_validation_epoch_end(self) -> None:
        self._log_epoch("val")

    def on_test_epoch_end(self) -> None:
        self._log_epoch("test")

    # ----------------------------------------------------------------------------- image-code statistics
    def _refresh_image_code_statistics(self) -> None:
        """``image_code_norm``'s evaluation statistics from the whole training set, once per step count."""
        trainer = self._trainer
        if not self.net.config.image_code_norm or trainer is None or trainer.state.fn != "fit":
            return
        if getattr(self, "_image_code_statistics_step", None) == self.global_step:
            return
        dataset = getattr(trainer.train_dataloader, "dataset", None)
        if dataset is None and trainer.datamodule is not None:
            dataset = getattr(trainer.datamodule, "train_set", None)
        if dataset is not None:
            self.net.refresh_image_code_statistics(dataset)
            self._image_code_statistics_step = self.global_step

    def on_train_batch_end(self, outputs, batch, batch_idx: int) -> None:
        if self.trainer.is_last_batch or 0 < self.trainer.max_steps <= self.global_step:  # before validation and checkpoints
            self._refresh_image_code_statistics()

    def on_validation_epoch_start(self) -> None:  # a validation that is not at an epoch's end
        self._refresh_image_code_statistics()

    # ----------------------------------------------------------------------------- optimisers and state
    def optimised_parameters(self) -> list[list[torch.nn.Parameter]]:
        """The parameters of each optimiser: the autoencoder's, then the discriminator's (AAE only). Lists in the
        modules' order, never a set: a resumed fit matches the saved optimiser state to them by position."""
        reg = self.losses["latent_regularization"] if "latent_regularization" in self.losses else None
        disc = list(reg.discriminator.parameters()) if reg is not None and hasattr(reg, "discriminator") else []
        ids = {id(p) for p in disc}
        ae = [p for p in self.parameters() if id(p) not in ids]
        return [ae, disc] if disc else [ae]

    def configure_optimizers(self):
        hp = self.hparams
        ae, *disc = self.optimised_parameters()
        # fused: one kernel for every parameter's update instead of a Python loop of ~10 ops per tensor
        fused = all(p.device.type in ("cpu", "cuda") for p in self.parameters())
        opt = torch.optim.Adam(ae, lr=hp.lr, betas=tuple(hp.betas), eps=hp.eps, weight_decay=hp.weight_decay, fused=fused)
        if not disc:
            return opt
        return opt, torch.optim.Adam(disc[0], lr=hp.discriminator_lr, betas=tuple(hp.betas), eps=hp.eps, fused=fused)

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        task = checkpoint.get("hyper_parameters", {}).get("task")
        if task is not None and task != self.hparams.task:
            raise CheckpointError(f"the checkpoint is a {task} model; this run is {self.hparams.task}")
        for k, (params, opt) in enumerate(zip(self.optimised_parameters(), checkpoint.get("optimizer_states", []))):
            state = opt.get("state", {})
            bad = [i for i, p in enumerate(params) if "exp_avg" in state.get(i, {}) and tuple(state[i]["exp_avg"].shape) != tuple(p.shape)]
            if bad:
                raise CheckpointError(
                    f"the checkpoint's optimiser {k} state does not fit its parameters ({len(bad)} of {len(params)} tensors have other "
                    "shapes): it cannot be resumed; start the fit afresh or load its weights only"
                )

    def setup(self, stage: str) -> None:
        datamodule = getattr(self.trainer, "datamodule", None)
        if datamodule is not None and stage == "fit":  # keep the data's channel ranges with the weights
            self.net.channel_min.copy_(datamodule.normalizer.minimum)
            self.net.channel_max.copy_(datamodule.normalizer.maximum)

    def load_state_dict(self, state_dict, strict: bool = True, assign: bool = False):
        """As torch's, with the network's demonstration codes taking the stored size."""
        net = self.net.prepare_state({k[4:]: v for k, v in state_dict.items() if k.startswith("net.")})
        return super().load_state_dict({**state_dict, **{f"net.{k}": v for k, v in net.items()}}, strict=strict, assign=assign)
