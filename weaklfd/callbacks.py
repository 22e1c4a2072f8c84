"""Training callbacks: fit the label Gaussians at the end of every training epoch."""

from __future__ import annotations

import lightning as L
import numpy as np
import torch

from weaklfd.conditioning import fit_label_gaussians
from weaklfd.evaluation import make_labeler
from weaklfd.metrics.segmentation import object_centroids


class LabelGaussianCallback(L.Callback):
    """Fit N(mu_jl, Sigma_jl) over c for every label l of every group j after each training epoch.

    The fit uses ``samples`` draws of q(c | x, i) for each clean (un-augmented) training
    demonstration labelled l in group j, each weighted by the label head's p(y_j = l | c_j) for a
    model trained with weak labels and uniformly otherwise (it has no heads). Each demonstration's
    code (the posterior's centre, ``regularizer.code``) and its weak labels are kept too, for the
    ``mixture`` sampler (:mod:`weaklfd.label_mixtures`). The result is module state (buffers), so it
    is in every checkpoint and export.

    The code is the centre, not the mean of the ``samples`` draws: on the axes tied to no concept
    the posterior is about as wide as the prior, and a mean of 10 draws sat ~0.3 from the centre there;
    the decoder reads those axes for how upright the container is held at the ends, and pouring
    draws around such codes held it upright at both ends in 0.50-0.67 of the draws on three of four
    VAE-weak seeds, against 0.99-1.00 around the centres (docs/decisions.md, the mixture's centres).

    Args:
        samples: posterior draws per demonstration.
        ridge: added to every covariance's diagonal.
        batch_size: demonstrations encoded at once.
        seed: seed of the posterior draws.
    """

    def __init__(self, samples: int = 10, ridge: float = 1e-3, batch_size: int = 64, seed: int = 0):
        self.samples, self.ridge, self.batch_size, self.seed = samples, ridge, batch_size, seed

    @torch.no_grad()
    def fit(self, module, demos):
        """Fit from a DemoDataset's clean demonstrations and store the Gaussians in ``module.net``."""
        net, weak = module.net, module.weak_labels
        was_training = net.training
        net.eval()
        generator = torch.Generator().manual_seed(self.seed)
        latents, weights, codes = [], [], []
        for start in range(0, len(demos.demo_ids), self.batch_size):
            image = demos.images[start : start + self.batch_size].to(module.device).float() / 255.0
            traj = demos.trajectories[start : start + self.batch_size].to(module.device).float()
            labels = demos.labels[start : start + self.batch_size].to(module.device)
            _, mean, logvar = net.encode(image, traj)
            c = net.regularizer.posterior(mean, logvar, self.samples, module.global_step, generator)  # (B, S, Z)
            latents.append(c)
            codes.append(net.regularizer.code(mean, logvar))  # the mixture sampler's centres
            if weak is not None:
                b, s = c.shape[:2]
                logits = weak.heads(c.reshape(b * s, -1))  # G x (B*S, L_j)
                rows = torch.arange(b, device=c.device)[:, None]  # (B, 1) against (B, S) samples
                probs = [  # G x (B, S): p(y_j = the demo's own label | c_j); unlabelled groups ignored later
                    lg.softmax(-1).reshape(b, s, -1)[rows, :, labels[:, j].clamp(min=0)[:, None]][:, 0]
                    for j, lg in enumerate(logits)
                ]
                weights.append(torch.stack(probs, dim=-1))
        fitted = fit_label_gaussians(
            torch.cat(latents),
            demos.labels.to(module.device),
            torch.cat(weights) if weights else None,
            net.config.group_sizes,
            net.config.group_axes,
            ridge=self.ridge,
        )
        net.set_label_gaussians(fitted)
        net.set_demo_codes(torch.cat(codes), demos.labels)
        net.train(was_training)
        return fitted

    def on_train_epoch_end(self, trainer: L.Trainer, module) -> None:
        fitted = self.fit(module, trainer.datamodule.train_set)
        separation = fitted.separation()
        for group, value in zip(module.schema.groups, separation):
            module.log(f"train/separation/{group.name}", value)


class GenerationAccuracyCallback(L.Callback):
    """Every ``every_n_epochs`` training epochs, generate from every single label and log how often
    the heuristics agree: ``val/gen_acc/<label>`` and their mean ``val/gen_acc``.

    A training curve then shows whether specifications are honoured, not only the reconstruction.
    It runs at the end of a training epoch and needs that epoch's label Gaussians, so list it after
    :class:`LabelGaussianCallback` (callbacks run in list order), e.g.
    ``weaklfd fit --config recipes/vae_weak.yaml --trainer.callbacks+=weaklfd.callbacks.GenerationAccuracyCallback``.
    The scenes are the first ``scenes`` validation demonstrations' images (never the test split).

    Args:
        every_n_epochs: run after every k-th epoch (and after the last).
        num: trajectories per scene and label.
        scenes: validation scenes to generate on.
        seed: seed of the latent draws (the same draws every time, so curves are comparable).
    """

    def __init__(self, every_n_epochs: int = 10, num: int = 20, scenes: int = 2, seed: int = 0):
        if every_n_epochs < 1 or num < 1 or scenes < 1:
            raise ValueError(f"every_n_epochs, num and scenes must be positive, got {every_n_epochs}, {num}, {scenes}")
        self.every_n_epochs, self.num, self.scenes, self.seed = every_n_epochs, num, scenes, seed
        self._labeler = None

    def _due(self, trainer: L.Trainer) -> bool:
        epoch = trainer.current_epoch + 1
        return epoch % self.every_n_epochs == 0 or (trainer.max_epochs is not None and epoch >= trainer.max_epochs)

    @torch.no_grad()
    def accuracy(self, module, images: torch.Tensor) -> dict[str, float]:
        """{label: heuristic accuracy} of ``num`` trajectories per image (uint8 (S, 3, H, W)) and label."""
        if self._labeler is None:
            self._labeler = make_labeler(module.net)
        labeler, schema = self._labeler, module.schema
        hits = {label: [] for label in schema.labels}
        for k, image in enumerate(images):
            raw = image.permute(1, 2, 0).cpu().numpy().astype(np.uint8)
            landmarks = torch.from_numpy(object_centroids(raw, schema.objects))[None].expand(self.num, -1, -1)
            for j, group in enumerate(schema.groups):
                for l, label in enumerate(group.labels):
                    gen = module.net.generate(image.float() / 255.0, {j: l}, self.num, seed=self.seed + 1000 * k + 10 * j + l)
                    pred = labeler(gen["positions"].double(), gen["efforts"], landmarks)
                    hits[label].append(float((pred[:, j] == l).float().mean()))
        return {label: sum(v) / len(v) for label, v in hits.items()}

    def on_train_epoch_end(self, trainer: L.Trainer, module) -> None:
        if not self._due(trainer) or not module.net.has_label_gaussians:
            return
        val = getattr(trainer.datamodule, "val_set", None) if trainer.datamodule is not None else None
        if val is None or len(val.demo_ids) == 0:
            return
        acc = self.accuracy(module, val.images[: self.scenes])
        module.log_dict({f"val/gen_acc/{label}": value for label, value in acc.items()})
        module.log("val/gen_acc", sum(acc.values()) / len(acc))
