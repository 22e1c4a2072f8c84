"""The network: a conditional VAE over PR2 trajectories given a scene image, and its generation.

    image --ImageEncoder--> i ----------------------------+
    trajectory --TrajectoryEncoder--> tau --[i; tau]--> PosteriorMLP --> (mu, log sigma^2) --regulariser--> c
    [c; i] --TCNDecoder--> trajectory (normalised, T x 14)

After training, one Gaussian per label of every concept group (``gauss_*``) and the codes of the
training demonstrations (``demo_*``, the ``mixture`` sampler's) are kept in buffers, with the data's
channel ranges (``channel_*``) that turn a decoded trajectory into radians and newton metres. Nothing
of training is here: the losses, their heads and the adversaries are :mod:`weaklfd.losses`'.
"""

from __future__ import annotations

import torch
from torch import nn

from weaklfd.conditioning import (
    COMPLETED_MODALITIES, DEFAULT_COMPLETE, SAMPLERS, default_emphasis, default_sampler, LabelGaussians, group_emphasis, sample_composition, sample_conditional,
    sample_marginal_product, sample_product, sample_single,
)
from weaklfd.label_mixtures import LabelMixtures, NoDemoCodes
from weaklfd.model.config import ModelConfig
from weaklfd.nn.encoders import ImageEncoder, PosteriorMLP, TrajectoryEncoder
from weaklfd.nn.keypoints import KeypointImageEncoder
from weaklfd.nn.regularizers import LatentRegularizer
from weaklfd.nn.tcn import TCNDecoder
from weaklfd.schema import IMAGE, N_JOINTS, task_schema

IMAGE_ENCODERS = {"conv": ImageEncoder, "keypoints": KeypointImageEncoder}


class WeakLabelNet(nn.Module):
    """Image-conditioned trajectory model with weakly supervised latent axes.

    Args:
        config: the architecture and the data's sizes (:class:`~weaklfd.model.config.ModelConfig`).
    """

    def __init__(self, config: ModelConfig):
        super().__init__()
        self.config = config
        self.schema = task_schema(config.task)
        steps, channels = config.trajectory_shape
        z, groups = config.latent_dim, len(config.group_sizes)
        norm = {"norm": True} if config.keypoint_norm else {}
        if config.keypoint_pool != 1:
            norm["pool"] = config.keypoint_pool
        self.image_encoder = IMAGE_ENCODERS[config.image_encoder](config.image_code_dim, **norm)
        if config.image_code_norm:
            self.image_encoder = nn.Sequential(self.image_encoder, nn.BatchNorm1d(config.image_code_dim, affine=False))
        self.trajectory_encoder = TrajectoryEncoder(channels, steps, config.trajectory_code_dim)
        self.posterior_mlp = PosteriorMLP(config.image_code_dim + config.trajectory_code_dim, z)
        width = config.decoder_width
        self.decoder = TCNDecoder(z + config.image_code_dim, steps, channels=(width, width, channels), time_features=config.time_features)
        self.regularizer = LatentRegularizer.from_spec(config.regularizer)
        self.regularizer.build(z, list(config.group_sizes), list(config.group_axes))
        self.register_buffer("channel_min", torch.zeros(channels))
        self.register_buffer("channel_max", torch.ones(channels))
        self.register_buffer("gauss_means", torch.zeros(groups, max(config.group_sizes), z))
        self.register_buffer("gauss_covariances", torch.eye(z).repeat(groups, max(config.group_sizes), 1, 1))
        self.register_buffer("gauss_counts", torch.zeros(groups, max(config.group_sizes)))
        self.register_buffer("demo_codes", torch.zeros(0, z))  # (0, Z) until the first fit
        self.register_buffer("demo_labels", torch.zeros(0, groups, dtype=torch.long))

    # ----------------------------------------------------------------------------- the model
    def encode(self, image: torch.Tensor, trajectory: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(B, 3, H, W), (B, T, C) -> image code i (B, I), posterior mean and log-variance (B, Z)."""
        i = self.image_encoder(image)
        return (i, *self.posterior(self.read_image_code(i), trajectory))

    def read_image_code(self, i: torch.Tensor) -> torch.Tensor:
        """i as the posterior and the decoder read it: without a gradient back into the image encoder under
        ``image_code_detached`` (the encoder then learns from the scene loss alone), else i itself."""
        return i.detach() if self.config.image_code_detached else i

    def posterior(self, i: torch.Tensor, trajectory: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, I) image code, (B, T, C) trajectory -> posterior mean and log-variance (B, Z)."""
        return self.posterior_mlp(torch.cat([i, self.trajectory_encoder(trajectory)], dim=-1))

    def decode(self, c: torch.Tensor, i: torch.Tensor) -> torch.Tensor:
        """(B, Z), (B, I) -> normalised trajectory (B, T, C)."""
        return self.decoder(torch.cat([c, i], dim=-1))

    def forward(self, image: torch.Tensor, trajectory: torch.Tensor, generator: torch.Generator | None = None, step: int = 0) -> dict:
        """Encode, draw c from the posterior (``generator`` draws every random number), decode.

        Returns ``i``, ``mean``, ``logvar``, ``c``, ``recon`` and the regulariser's extras (GS: ``tau``, ``group_logits``).
        """
        i, mean, logvar = self.encode(image, trajectory)
        c, extra = self.regularizer.sample(mean, logvar, step, generator)
        return {"i": i, "mean": mean, "logvar": logvar, "c": c, "recon": self.decode(c, self.read_image_code(i)), **extra}

    def denormalize(self, trajectory: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(..., T, 14) in [-1, 1] -> joint positions (rad) and efforts (N m), each (..., T, 7)."""
        span = self.channel_max - self.channel_min
        x = (trajectory + 1.0) / 2.0 * span + self.channel_min
        return x[..., :N_JOINTS], x[..., N_JOINTS:]

    @torch.no_grad()
    def refresh_image_code_statistics(self, dataset, batch_size: int = 64) -> None:
        """Set ``image_code_norm``'s evaluation statistics to the unbiased mean and variance of the raw image
        code over every sample of ``dataset`` (augmented copies included), with the current weights. Not
        BatchNorm's moving average, which lags the encoder, nor ``torch.optim.swa_utils.update_bn``, which
        averages per-batch variances (a DemoDataset's copy-major order puts few demonstrations in a batch)."""
        if not self.config.image_code_norm:
            return
        import weakref

        from datamodules.demos import DemoDataset  # here: the model does not otherwise depend on the data package

        encoder, norm = self.image_encoder
        was_training = encoder.training
        encoder.eval()
        # A DemoDataset's samples are a pure function of their index (augmentations seeded by it), so its images are
        # loaded (decoded and pan-rotated, half this refresh's time) once and kept, as uint8 where that is exact.
        kept = self.__dict__.get("_image_code_images")
        if kept is not None and kept[0]() is dataset and kept[1] == batch_size:
            batches = kept[2]
        else:
            batches = []
            for batch in torch.utils.data.DataLoader(dataset, batch_size=batch_size):
                image = batch[IMAGE]
                raw = (image * 255.0).round().clamp(0, 255).to(torch.uint8)
                batches.append(raw if torch.equal(raw.float() / 255.0, image) else image)
            if isinstance(dataset, DemoDataset):
                self.__dict__["_image_code_images"] = (weakref.ref(dataset), batch_size, batches)
        device = self.channel_min.device
        codes = torch.cat([encoder((b.float() / 255.0 if b.dtype == torch.uint8 else b).to(device)) for b in batches]).double()
        encoder.train(was_training)
        norm.running_mean.copy_(codes.mean(0))
        norm.running_var.copy_(codes.var(0) if len(codes) > 1 else torch.ones_like(norm.running_var))

    # ----------------------------------------------------------------------------- the labels' state
    @property
    def label_gaussians(self) -> LabelGaussians:
        return LabelGaussians(self.gauss_means, self.gauss_covariances, self.gauss_counts, self.config.group_sizes, self.config.group_axes)

    def set_label_gaussians(self, fitted: LabelGaussians) -> None:
        self.gauss_means.copy_(fitted.means)
        self.gauss_covariances.copy_(fitted.covariances)
        self.gauss_counts.copy_(fitted.counts)

    def set_demo_codes(self, codes: torch.Tensor, labels: torch.Tensor) -> None:
        """Keep (N, Z) codes and (N, G) weak labels of the demonstrations the label Gaussians were fitted to."""
        self.demo_codes = codes.detach().to(self.demo_codes)
        self.demo_labels = labels.detach().to(self.demo_labels)

    @property
    def label_mixtures(self) -> LabelMixtures:
        """The ``mixture`` sampler's labels (:mod:`weaklfd.label_mixtures`)."""
        if len(self.demo_codes) == 0:
            raise NoDemoCodes("this model keeps no demonstration codes (saved before weaklfd had the mixture sampler): "
                              "use another --sampler, or refit its label Gaussians")
        return LabelMixtures(self.demo_codes, self.demo_labels, self.config.group_sizes, self.config.group_axes)

    @property
    def default_sampler(self) -> str:
        """The sampler :meth:`generate` draws with when none is named (:func:`~weaklfd.conditioning.default_sampler`:
        the task's, ``marginal`` for a model that keeps no demonstration codes)."""
        return default_sampler(self.schema.task, self.has_demo_codes)

    @property
    def has_demo_codes(self) -> bool:
        return len(self.demo_codes) > 0

    @property
    def has_label_gaussians(self) -> bool:
        return bool((self.gauss_counts > 0).all())

    def prepare_state(self, state: dict) -> dict:
        """``state`` (this network's keys) with the demonstration codes' buffers resized to the stored codes,
        and a state saved before they existed given empty ones (the ``mixture`` sampler then says so)."""
        state = dict(state)
        for name in ("demo_codes", "demo_labels"):
            buffer = getattr(self, name)
            value = state.setdefault(name, buffer.new_zeros((0, *buffer.shape[1:])))
            if value.shape[1:] == buffer.shape[1:]:  # else torch's own shape error names it
                setattr(self, name, buffer.new_zeros(value.shape))
        return state

    def load_state_dict(self, state_dict, strict: bool = True, assign: bool = False):
        return super().load_state_dict(self.prepare_state(state_dict), strict=strict, assign=assign)

    # ----------------------------------------------------------------------------- generation
    def _latents(self, spec, n, generator, sampler, spread, emphasis) -> torch.Tensor:
        """(n, Z) latents for ``spec`` by ``sampler`` (:meth:`generate`)."""
        if sampler == "mixture" and spec:
            return self.label_mixtures.sample(spec, n, generator, spread, emphasis)
        if len(spec) == 1:
            (group, label), = spec.items()
            return sample_single(self.label_gaussians, group, label, n, generator, spread, emphasis)
        if sampler == "paper" or not spec:
            return sample_composition(self.label_gaussians, spec, n, self.regularizer.prior, generator, spread, emphasis)
        if sampler == "conditional":
            return sample_conditional(self.label_gaussians, spec, n, generator, spread, emphasis)
        if sampler == "marginal":
            return sample_marginal_product(self.label_gaussians, spec, n, generator, spread, emphasis)
        return sample_product(self.label_gaussians, spec, n, generator, spread, emphasis)

    def _completed(self, spec, n, generator, draw) -> torch.Tensor:
        """(n, Z): each draw gives every unspecified group of a :data:`~weaklfd.conditioning.COMPLETED_MODALITIES`
        modality one of its labels (as often as the training demonstrations carry it), then ``draw(completed_spec, m)``
        draws the rows of each completion."""
        g = self.label_gaussians
        free = [j for j, group in enumerate(self.schema.groups) if j not in spec and group.modality in COMPLETED_MODALITIES]
        if not free:
            return draw(spec, n)
        picks = torch.stack([torch.multinomial(g.counts[j, :g.group_sizes[j]].float(), n, True, generator=generator) for j in free], 1)
        c = g.means.new_empty(n, g.latent_dim)
        for combo in torch.unique(picks, dim=0):
            rows = (picks == combo).all(1)
            c[rows] = draw({**spec, **dict(zip(free, combo.tolist()))}, int(rows.sum()))
        return c

    @torch.no_grad()
    def generate(
        self, image: torch.Tensor, spec: dict[int, int], n: int = 1, seed: int = 0, sampler: str | None = None,
        spread: float = 1.0, emphasis: float | None = None, complete: bool = DEFAULT_COMPLETE,
    ) -> dict[str, torch.Tensor]:
        """Trajectories for one scene and a specification (Algorithms 1 and 2 of the paper).

        Args:
            image: (3, H, W) float in [0, 1].
            spec: group index -> label index within the group. One label: every latent dimension from that
                label's Gaussian (Algorithm 1). Several: as ``sampler`` says. Empty: the prior.
            n: trajectories to draw.
            seed: seed of the latent draws.
            sampler: how a composition is sampled (:data:`~weaklfd.conditioning.SAMPLERS`): ``paper``
                (Algorithm 2: each specified axis from its label's Gaussian, the prior elsewhere),
                ``conditional`` (the other axes from the aggregate posterior given the specified ones),
                ``product`` (the product of the labels' Gaussians), ``marginal`` (the product of each label's
                Gaussian marginalised off the other specified groups' axes), ``mixture`` (each label as a mixture over
                its training demonstrations' codes, :mod:`weaklfd.label_mixtures`; one label too). None: the
                task's default (:attr:`default_sampler`).
            spread: scale of the draws' deviation from their Gaussian's mean (1: the paper; 0: the means).
            emphasis: how far each specified label of a *how* group (the effort modality,
                :data:`~weaklfd.conditioning.EMPHASIS_MODALITIES`, unless the group is not ``emphasised``:
                pouring's side) is pushed along its axis away from its group's other labels (1: not at all, the
                paper's sampling); no other group is pushed.
            complete: with the ``conditional``, ``product`` and ``marginal`` samplers, give every *how* group
                (dabbing's force, duration and speed, pouring's side and amount) the specification leaves out one
                of its labels in each draw (as often as the training demonstrations carry it) and draw the completed
                specification. A label's Gaussian spans the other groups' labels, so without it a "long" draw can
                press between soft and hard, which no demonstration does (measured: there "long" was judged long
                0.80-0.82 of the time, 1.00 elsewhere). ``paper`` (Algorithms 1 and 2) and ``mixture`` never complete.

        Returns:
            ``positions`` (n, T, 7) rad, ``efforts`` (n, T, 7) N m, ``normalized`` (n, T, 14), ``c`` (n, Z).
        """
        sampler = self.default_sampler if sampler is None else sampler
        if sampler not in SAMPLERS:
            raise ValueError(f"unknown sampler {sampler!r}; samplers are: {', '.join(SAMPLERS)}")
        if spec and not self.has_label_gaussians:
            raise RuntimeError("this model has no label Gaussians yet: train it at least one epoch")
        was_training = self.training
        self.eval()
        generator = torch.Generator().manual_seed(seed)
        emphasis = group_emphasis(self.schema.groups, spec, default_emphasis(self.schema.task) if emphasis is None else emphasis)
        draw = lambda full, m: self._latents(full, m, generator, sampler, spread, emphasis)  # noqa: E731
        c = self._completed(spec, n, generator, draw) if complete and spec and sampler not in ("paper", "mixture") else draw(spec, n)
        c = c.to(self.channel_min.device, self.channel_min.dtype)
        i = self.image_encoder(image[None].to(c.device, c.dtype)).expand(n, -1)
        normalized = self.decode(c, i)
        positions, efforts = self.denormalize(normalized)
        self.train(was_training)
        return {"positions": positions, "efforts": efforts, "normalized": normalized, "c": c}
