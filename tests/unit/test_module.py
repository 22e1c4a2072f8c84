"""The LightningModule: the loop over the loss terms, AAE optimisers, divergence, generation, checkpoints."""

from __future__ import annotations

import lightning as L
import pytest
import torch

from datamodules import WeakLabelDataModule
from weaklfd.conditioning import fit_label_gaussians
from weaklfd.errors import ConfigError, TrainingDiverged
from weaklfd.module import WeakLabelModule
from weaklfd.pretrained import load_model
from weaklfd.schema import IMAGE, LABELS, TRAJECTORY

SIZES, AXES = [2, 2, 2, 2, 2], [0, 1, 2, 3, 4]
AAE, GS = "weaklfd.nn.AdversarialUniform", "weaklfd.nn.GumbelSoftmaxGroups"


def term(name: str, **init_args) -> dict:
    return {"class_path": f"weaklfd.losses.{name}", "init_args": init_args}


def paper(alpha=1.0, beta=0.1, gamma=10.0) -> list[dict]:
    return [term("Reconstruction", weight=alpha), term("LatentRegularization", weight=beta)] + ([term("WeakLabels", weight=gamma)] if gamma else [])


def _batch(b: int = 4) -> dict:
    g = torch.Generator().manual_seed(0)
    labels = torch.full((b, 5), -1)
    labels[torch.arange(b), torch.arange(b) % 5] = torch.arange(b) % 2
    return {IMAGE: torch.rand(b, 3, 128, 128, generator=g), TRAJECTORY: torch.rand(b, 240, 14, generator=g) * 2 - 1, LABELS: labels}


def test_loss_is_the_weighted_sum_of_its_terms_and_each_is_logged():
    torch.manual_seed(0)
    module = WeakLabelModule(losses=paper(2.0, 0.5, 3.0))
    loss, logs, _ = module._losses(_batch(), "train")
    expected = 2.0 * logs["train/mse"] + 0.5 * logs["train/reg"] + 3.0 * logs["train/ce"]
    assert torch.allclose(loss, expected) and logs["train/loss"] is loss
    assert logs["train/mse"] > 0 and logs["train/reg"] >= 0


def test_the_default_is_the_papers_loss_and_a_variant_without_weak_labels_ignores_them():
    assert [t["class_path"].rpartition(".")[2] for t in WeakLabelModule().hparams.losses] == ["Reconstruction", "LatentRegularization", "WeakLabels"]
    module = WeakLabelModule(losses=paper(gamma=0))
    assert module.weak_labels is None and "weak_labels" not in module.losses
    batch = _batch()
    loss_a = module._losses(batch, "train")[0]
    batch[LABELS] = 1 - batch[LABELS].clamp(min=0)  # other labels everywhere
    assert torch.equal(loss_a, module._losses(batch, "train")[0])


def test_the_constructor_takes_fewer_than_15_values_and_checkpoints_hold_plain_data():
    import inspect

    assert len(inspect.signature(WeakLabelModule.__init__).parameters) - 1 < 15
    module = WeakLabelModule(network={"latent_dim": 8, "regularizer": AAE}, losses=paper())
    assert module.hparams.network["regularizer"] == {"class_path": AAE, "init_args": {}}
    assert all(isinstance(t, dict) for t in module.hparams.losses)


@pytest.mark.parametrize("network, losses, message", [
    ({"latent_dim": 4}, None, "do not fit in a latent of 4"),
    ({"image_encoder": "resnet"}, None, "image_encoder must be one of conv, keypoints"),
    ({"decoder_width": 10**7}, None, "decoder_width must be an integer in"),
    ({"dropout": 0.1}, None, "unknown model setting 'dropout'"),
    ({"regularizer": "this.Reg"}, None, "unknown regularizer 'this.Reg'"),
    (None, [{"class_path": "os.system"}], "unknown loss term 'os.system'"),
    (None, [term("Timing", weight=1.0, temperature=0.0)], "temperature must be > 0"),
    (None, [term("Extremes", weight=-1.0)], "weight must be a finite number >= 0"),
    (None, [term("Extremes", wieght=1.0)], "unexpected keyword argument 'wieght'"),
    (None, [term("Extremes"), term("Extremes")], "listed twice"),
    (None, [term("LatentRegularization", weight=0.0, unaligned=1.0)], "unaligned needs weight > 0"),
])
def test_bad_settings_are_one_config_error(network, losses, message):
    with pytest.raises(ConfigError, match=message):
        WeakLabelModule(network=network, losses=losses)


def test_the_transport_terms_are_for_dabbing():
    with pytest.raises(ConfigError, match="Transport is for dabbing, not pouring"):
        WeakLabelModule(task="pouring", group_sizes=[3, 2, 2], group_axes=[0, 1, 2], losses=[term("Transport", weight=1.0)])


def test_an_unaligned_weight_sets_the_free_axes_kl_relative_to_beta():
    module = WeakLabelModule(losses=[term("LatentRegularization", weight=0.5, unaligned=2.0)])
    assert module.net.regularizer.axis_weights.tolist() == [1.0] * 5 + [4.0] * 3


@pytest.fixture(scope="module")
def datamodule(dataset_dir):
    dm = WeakLabelDataModule(path=str(dataset_dir), copies=1)
    dm.setup("fit")
    return dm


def _fit_steps(module, datamodule, steps: int = 3) -> None:
    trainer = L.Trainer(max_steps=steps, limit_val_batches=0, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, accelerator="cpu")
    trainer.fit(module, datamodule=datamodule)


def test_aae_steps_both_optimisers_and_the_discriminator_is_the_losss(datamodule):
    module = WeakLabelModule(network={"regularizer": AAE})
    assert not module.automatic_optimization
    discriminator = module.losses["latent_regularization"].discriminator
    disc = [p.detach().clone() for p in discriminator.parameters()]
    enc = [p.detach().clone() for p in module.net.trajectory_encoder.parameters()]
    _fit_steps(module, datamodule)
    assert any(not torch.equal(a, b) for a, b in zip(disc, discriminator.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(enc, module.net.trajectory_encoder.parameters()))
    opt_ae, opt_disc = module.optimizers()
    # in the modules' order (a resume matches saved optimiser state by position), not just the same set
    assert [id(p) for p in opt_disc.optimizer.param_groups[0]["params"]] == [id(p) for p in discriminator.parameters()]
    assert [id(p) for p in opt_ae.optimizer.param_groups[0]["params"]] == [
        id(p) for n, p in module.named_parameters() if not n.startswith("losses.latent_regularization.discriminator.")
    ]
    assert not any(k.startswith("regularizer.discriminator") for k in module.net.state_dict())  # none in an export


@pytest.mark.parametrize("regularizer", ["weaklfd.nn.GaussianKL", AAE])
def test_a_diverged_step_stops_the_fit_with_one_clear_error(regularizer):
    module = WeakLabelModule(network={"regularizer": regularizer})
    module.optimizers = lambda: (torch.optim.SGD(module.parameters(), lr=0.0),) * 2  # not attached to a Trainer
    batch = _batch()
    batch[TRAJECTORY][0, 5, 3] = float("nan")
    with pytest.raises(TrainingDiverged, match="training diverged: the loss is nan at epoch 0, step 0"):
        module.training_step(batch, 0)


def test_nan_weights_are_caught_before_the_epoch_is_checkpointed(datamodule, tmp_path):
    """The module's epoch-end hook runs before ModelCheckpoint's, so last.ckpt keeps the last finite epoch."""

    class PoisonAtSecondEpoch(L.Callback):  # after epoch 1's last step: its loss was finite, its weights are not
        def on_train_batch_end(self, trainer, module, outputs, batch, batch_idx):
            if trainer.current_epoch == 1:
                with torch.no_grad():
                    next(module.net.decoder.parameters()).fill_(float("nan"))

    ckpt = L.pytorch.callbacks.ModelCheckpoint(dirpath=tmp_path, filename="last", save_on_train_epoch_end=True)
    trainer = L.Trainer(max_epochs=3, limit_train_batches=1, limit_val_batches=0, logger=False, enable_progress_bar=False,
                        enable_model_summary=False, accelerator="cpu", callbacks=[PoisonAtSecondEpoch(), ckpt])
    with pytest.raises(TrainingDiverged, match="not finite at the end of epoch 1"):
        trainer.fit(WeakLabelModule(), datamodule=datamodule)
    saved = torch.load(tmp_path / "last.ckpt", weights_only=True)
    assert saved["epoch"] == 0
    assert all(torch.isfinite(v).all() for v in saved["state_dict"].values() if v.is_floating_point())


@pytest.mark.parametrize("regularizer", ["weaklfd.nn.GaussianKL", AAE, GS])
def test_every_family_trains_and_generates(datamodule, regularizer):
    module = WeakLabelModule(network={"regularizer": regularizer})
    _fit_steps(module, datamodule, steps=2)
    latents = torch.randn(20, 3, 8)
    labels = torch.arange(20)[:, None].remainder(2).expand(20, 5).clone()
    module.net.set_label_gaussians(fit_label_gaussians(latents, labels, None, SIZES, AXES))
    out = module.net.generate(datamodule.train_set[0][IMAGE], {2: 1, 4: 0}, n=3, seed=0)
    assert out["positions"].shape == (3, 240, 7) and out["efforts"].shape == (3, 240, 7)
    assert torch.isfinite(out["normalized"]).all()
    # the channel ranges travel with the network: denormalised = the data's units
    assert torch.allclose(module.net.channel_min, datamodule.normalizer.minimum)


def test_generate_needs_label_gaussians():
    with pytest.raises(RuntimeError, match="label Gaussians"):
        WeakLabelModule().net.generate(torch.rand(3, 128, 128), {0: 1})


def test_checkpoint_round_trip_reproduces_generation(smoke_ckpt, dataset_dir):
    import datasets

    image = torch.from_numpy(
        datasets.load_dataset(str(dataset_dir), "dabbing", split="test").with_format("numpy")[0]["image"]
    ).permute(2, 0, 1).float() / 255.0
    first = load_model(smoke_ckpt).net
    assert first.has_label_gaussians  # fitted by the callback and saved with the weights
    a = first.generate(image, {2: 1, 3: 1, 4: 1}, n=4, seed=7)
    b = load_model(smoke_ckpt).net.generate(image, {2: 1, 3: 1, 4: 1}, n=4, seed=7)
    assert torch.equal(a["positions"], b["positions"]) and torch.equal(a["efforts"], b["efforts"])
    assert not torch.equal(a["positions"], first.generate(image, {2: 1, 3: 1, 4: 1}, n=4, seed=8)["positions"])


def test_single_label_uses_the_full_gaussian_and_composition_only_the_axes(smoke_ckpt):
    net = load_model(smoke_ckpt).net
    image = torch.rand(3, 128, 128)
    g = net.label_gaussians
    single = net.generate(image, {2: 0}, n=4000, seed=0, sampler="paper", emphasis=1.0)["c"]  # the paper's sampling
    assert torch.allclose(single.mean(0), g.means[2, 0], atol=0.1)  # Algorithm 1: all 8 dimensions
    both = net.generate(image, {2: 0, 3: 1}, n=4000, seed=0, sampler="paper", emphasis=1.0)["c"]
    assert torch.allclose(both[:, 2].mean(), g.means[2, 0, 2], atol=0.1)
    assert torch.allclose(both[:, 3].mean(), g.means[3, 1, 3], atol=0.1)
    assert torch.allclose(both[:, 5:].mean(0), torch.zeros(3), atol=0.1)  # Algorithm 2: the prior elsewhere


def test_generate_offers_every_sampler_and_passes_the_emphasis(smoke_ckpt):
    net = load_model(smoke_ckpt).net
    image, spec = torch.rand(3, 128, 128), {2: 1, 3: 0, 4: 1}
    outs = {s: net.generate(image, spec, n=3, seed=0, sampler=s)["c"] for s in ("paper", "conditional", "product")}
    assert not torch.equal(outs["paper"], outs["product"]) and all(o.shape == (3, 8) for o in outs.values())
    with pytest.raises(ValueError, match="unknown sampler"):
        net.generate(image, {2: 1, 3: 0}, n=1, sampler="magic")
    axes = [net.label_gaussians.group_axes[j] for j in spec]
    shift = net.label_gaussians.emphasis_shift(spec, 2.0)
    for sampler in ("paper", "conditional", "product"):
        base, pushed = (net.generate(image, spec, n=3, seed=0, sampler=sampler, emphasis=e)["c"] for e in (1.0, 2.0))
        assert torch.allclose((pushed - base)[:, axes], shift.to(base.dtype)[axes].expand(3, -1), atol=1e-5)


def test_the_default_emphasis_pushes_the_effort_labels_and_never_the_where_labels(smoke_ckpt):
    from weaklfd.conditioning import DEFAULT_EMPHASIS

    net = load_model(smoke_ckpt).net
    image, spec = torch.rand(3, 128, 128), {0: 1, 1: 0, 2: 1, 4: 1}  # right, front, hard, fast
    g = net.label_gaussians
    effort = g.emphasis_shift({2: 1, 4: 1}, DEFAULT_EMPHASIS)
    for sampler in ("paper", "conditional", "product", "marginal"):
        paper = net.generate(image, spec, n=3, seed=0, sampler=sampler, emphasis=1.0)["c"]
        default = net.generate(image, spec, n=3, seed=0, sampler=sampler)["c"]
        assert torch.allclose(default[:, [0, 1]], paper[:, [0, 1]], atol=1e-5), sampler  # where: as the paper draws
        assert torch.allclose((default - paper)[:, [2, 4]], effort.to(paper.dtype)[[2, 4]].expand(3, -1), atol=1e-5), sampler
    single = net.generate(image, {0: 1}, n=3, seed=0)["c"]
    assert torch.equal(single, net.generate(image, {0: 1}, n=3, seed=0, emphasis=3.0)["c"])  # a where label alone
    hard = net.generate(image, {2: 1}, n=3, seed=0)["c"] - net.generate(image, {2: 1}, n=3, seed=0, emphasis=1.0)["c"]
    assert torch.allclose(hard[:, 2], effort[2].to(hard.dtype).expand(3), atol=1e-5) and float(effort[2]) != 0.0


def test_a_single_effort_label_completes_the_other_effort_groups_with_one_of_their_labels(smoke_ckpt):
    net = load_model(smoke_ckpt).net
    g, image = net.label_gaussians, torch.rand(3, 128, 128)
    c = net.generate(image, {3: 1}, n=400, seed=0, emphasis=1.0)["c"]  # long; force and speed left out
    for j in (2, 4):  # each draw's force and speed axis lies near one of its labels' means, not spread around one Gaussian
        a = g.group_axes[j]
        to_label = torch.stack([(c[:, a] - g.means[j, k, a]).abs() / g.covariances[j, k, a, a].sqrt() for k in range(2)])
        assert float((to_label.min(0).values < 4).float().mean()) == 1.0
    paper = net.generate(image, {3: 1}, n=400, seed=0, sampler="paper", emphasis=1.0)["c"]  # Algorithm 1: no completion
    assert torch.equal(paper, net.generate(image, {3: 1}, n=400, seed=0, emphasis=1.0, complete=False)["c"])
    assert torch.equal(c, net.generate(image, {3: 1}, n=400, seed=0, emphasis=1.0)["c"])  # reproducible
    full = {0: 1, 2: 1, 3: 1, 4: 0}  # every effort group given: nothing to complete
    assert torch.equal(net.generate(image, full, n=5, seed=3)["c"], net.generate(image, full, n=5, seed=3, complete=False)["c"])


def test_image_code_norm_evaluates_with_the_codes_statistics_over_the_training_samples(datamodule):
    torch.manual_seed(0)
    module = WeakLabelModule(network={"image_encoder": "keypoints", "image_code_dim": 2, "image_code_norm": True},
                             losses=[*paper(), term("SceneLandmarks", weight=1.0)])
    _fit_steps(module, datamodule, steps=3)  # fewer steps than an epoch: the max_steps end refreshes them
    encoder, norm = module.net.image_encoder
    with torch.no_grad():
        raw = torch.cat([encoder(b[IMAGE]) for b in torch.utils.data.DataLoader(datamodule.train_set, batch_size=32)])
    # a moving average of 3 batches (momentum 0.1) would be ~0.27 of the batches' means and ~0.73 + 0.27 var
    assert torch.allclose(norm.running_mean, raw.mean(0), rtol=1e-4, atol=1e-7)
    assert torch.allclose(norm.running_var, raw.var(0), rtol=1e-3) and norm.momentum == 0.1
    module.eval()
    with torch.no_grad():
        i = module.net.image_encoder(datamodule.train_set.images.float() / 255.0)
    expected_std = (raw.var(0) / (raw.var(0) + norm.eps)).sqrt()  # BatchNorm's eps floors a tiny variance
    assert torch.allclose(i.mean(0), torch.zeros(2), atol=1e-3) and torch.allclose(i.std(0), expected_std, rtol=2e-2)


@pytest.mark.parametrize("detached", [False, True])
def test_a_detached_image_code_learns_from_the_scene_loss_alone(detached: bool):
    from weaklfd.schema import LANDMARKS

    torch.manual_seed(0)
    module = WeakLabelModule(network={"image_encoder": "keypoints", "image_code_detached": detached},
                             losses=[*paper(), term("SceneLandmarks", weight=1.0)], task="pouring", group_sizes=[2, 2, 2], group_axes=[0, 1, 2])
    batch = _batch()
    batch[LABELS] = batch[LABELS][:, :3]
    batch[LANDMARKS] = torch.rand(4, 2, 2) * 2 - 1
    encoder = module.net.image_encoder
    _, logs, _ = module._losses(batch, "train")
    (logs["train/mse"] + logs["train/reg"] + logs["train/ce"]).backward(retain_graph=True)
    from_trajectory = [p.grad for p in encoder.parameters()]
    assert all(g is None or not g.any() for g in from_trajectory) == detached  # the posterior's and decoder's gradient
    module.zero_grad()
    logs["train/scene"].backward()
    assert all(p.grad is not None and p.grad.any() for p in encoder.parameters() if p.requires_grad and p.dim() > 1)
    # the posterior and the decoder read the same values either way
    module.net.eval()
    out = module.net(batch[IMAGE], batch[TRAJECTORY])
    assert torch.equal(out["mean"], module.net.encode(batch[IMAGE], batch[TRAJECTORY])[1])


def test_keypoint_pool_reads_the_scene_pooled_and_needs_the_keypoint_encoder():
    net = WeakLabelModule(network={"image_encoder": "keypoints", "keypoint_pool": 2, "image_code_dim": 2}).net
    pool = net.image_encoder.pool
    assert isinstance(pool, torch.nn.AvgPool2d) and pool.kernel_size == 2
    image = torch.rand(3, 3, 128, 128)
    assert net.image_encoder(image).shape == (3, 2)
    maps = net.image_encoder.convs(pool(image))
    assert maps.shape[-2:] == (16, 16)  # the keypoints read 16x16 maps
    assert isinstance(WeakLabelModule(network={"image_encoder": "keypoints"}).net.image_encoder.pool, torch.nn.Identity)
    for bad, message in [(3, "keypoint_pool must be 1, 2 or 4"), (True, "keypoint_pool must be 1, 2 or 4"), ("2", "keypoint_pool must be 1, 2 or 4")]:
        with pytest.raises(ConfigError, match=message):
            WeakLabelModule(network={"image_encoder": "keypoints", "keypoint_pool": bad})
    with pytest.raises(ConfigError, match="keypoint_pool needs image_encoder: keypoints"):
        WeakLabelModule(network={"keypoint_pool": 2})


def test_keypoint_norm_puts_group_norms_in_the_keypoint_encoder_and_needs_that_encoder():
    net = WeakLabelModule(network={"image_encoder": "keypoints", "keypoint_norm": True}).net
    assert sum(isinstance(m, torch.nn.GroupNorm) for m in net.image_encoder.modules()) == 2
    assert not any(isinstance(m, torch.nn.GroupNorm) for m in WeakLabelModule(network={"image_encoder": "keypoints"}).net.modules())
    with pytest.raises(ConfigError, match="keypoint_norm needs image_encoder: keypoints"):
        WeakLabelModule(network={"keypoint_norm": True})
    with pytest.raises(ConfigError, match="image_code_detached must be true or false"):
        WeakLabelModule(network={"image_code_detached": "yes"})
