"""The LightningModule: loss terms, AAE optimisers, generation, checkpoint round trip."""

from __future__ import annotations

import math

import lightning as L
import pytest
import torch

from datamodules import WeakLabelDataModule
from weaklfd.checkpoint import load_module
from weaklfd.conditioning import fit_label_gaussians
from weaklfd.module import WeakLabelModule
from weaklfd.nn import AdversarialUniform, GaussianKL, GumbelSoftmaxGroups
from weaklfd.schema import DEMO_ID, IMAGE, LABELS, LANDMARKS, N_JOINTS, TRAJECTORY

SIZES, AXES = [2, 2, 2, 2, 2], [0, 1, 2, 3, 4]


def _batch(b: int = 4) -> dict:
    g = torch.Generator().manual_seed(0)
    labels = torch.full((b, 5), -1)
    labels[torch.arange(b), torch.arange(b) % 5] = torch.arange(b) % 2
    return {IMAGE: torch.rand(b, 3, 128, 128, generator=g), TRAJECTORY: torch.rand(b, 240, 14, generator=g) * 2 - 1, LABELS: labels}


def test_loss_is_the_weighted_sum_of_its_terms():
    torch.manual_seed(0)
    module = WeakLabelModule(alpha=2.0, beta=0.5, gamma=3.0)
    loss, logs = module._losses(_batch(), "train")
    expected = 2.0 * logs["train/mse"] + 0.5 * logs["train/reg"] + 3.0 * logs["train/ce"]
    assert torch.allclose(loss, expected)
    assert logs["train/mse"] > 0 and logs["train/reg"] >= 0


def test_gamma_zero_ignores_labels():
    module = WeakLabelModule(gamma=0.0)
    batch = _batch()
    torch.manual_seed(1)
    loss_a, _ = module._losses(batch, "train")
    batch[LABELS] = 1 - batch[LABELS].clamp(min=0)  # other labels everywhere
    torch.manual_seed(1)
    loss_b, _ = module._losses(batch, "train")
    assert torch.allclose(loss_a, loss_b)


def test_group_axes_must_fit_the_latent():
    with pytest.raises(ValueError, match="do not fit"):
        WeakLabelModule(latent_dim=4)


@pytest.fixture(scope="module")
def datamodule(dataset_dir):
    dm = WeakLabelDataModule(path=str(dataset_dir), copies=1)
    dm.setup("fit")
    return dm


def _fit_steps(module, datamodule, steps: int = 3) -> None:
    trainer = L.Trainer(max_steps=steps, limit_val_batches=0, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, accelerator="cpu")
    trainer.fit(module, datamodule=datamodule)


def test_aae_steps_both_optimisers(datamodule):
    module = WeakLabelModule(regularizer=AdversarialUniform())
    assert not module.automatic_optimization
    disc = [p.detach().clone() for p in module.regularizer.discriminator.parameters()]
    enc = [p.detach().clone() for p in module.trajectory_encoder.parameters()]
    _fit_steps(module, datamodule)
    assert any(not torch.equal(a, b) for a, b in zip(disc, module.regularizer.discriminator.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(enc, module.trajectory_encoder.parameters()))
    opt_ae, opt_disc = module.optimizers()
    # in the modules' order (a resume matches saved optimiser state by position), not just the same set
    assert [id(p) for p in opt_disc.optimizer.param_groups[0]["params"]] == [id(p) for p in module.regularizer.discriminator.parameters()]
    assert [id(p) for p in opt_ae.optimizer.param_groups[0]["params"]] == [
        id(p) for n, p in module.named_parameters() if not n.startswith("regularizer.discriminator.")
    ]
    assert not {id(p) for g in opt_ae.optimizer.param_groups for p in g["params"]} & {
        id(p) for p in module.regularizer.discriminator.parameters()
    }


@pytest.mark.parametrize("regularizer", [GaussianKL, AdversarialUniform])
def test_a_diverged_step_stops_the_fit_with_one_clear_error(regularizer):
    from weaklfd.errors import TrainingDiverged

    module = WeakLabelModule(regularizer=regularizer())
    module.optimizers = lambda: (torch.optim.SGD(module.parameters(), lr=0.0),) * 2  # not attached to a Trainer
    batch = _batch()
    batch[TRAJECTORY][0, 5, 3] = float("nan")
    with pytest.raises(TrainingDiverged, match="training diverged: the loss is nan at epoch 0, step 0"):
        module.training_step(batch, 0)


def test_nan_weights_are_caught_before_the_epoch_is_checkpointed(datamodule, tmp_path):
    """The module's epoch-end hook runs before ModelCheckpoint's, so last.ckpt keeps the last finite epoch."""
    from weaklfd.errors import TrainingDiverged

    class PoisonAtSecondEpoch(L.Callback):  # after epoch 1's last step: its loss was finite, its weights are not
        def on_train_batch_end(self, trainer, module, outputs, batch, batch_idx):
            if trainer.current_epoch == 1:
                with torch.no_grad():
                    next(module.decoder.parameters()).fill_(float("nan"))

    ckpt = L.pytorch.callbacks.ModelCheckpoint(dirpath=tmp_path, filename="last", save_on_train_epoch_end=True)
    trainer = L.Trainer(max_epochs=3, limit_train_batches=1, limit_val_batches=0, logger=False, enable_progress_bar=False,
                        enable_model_summary=False, accelerator="cpu", callbacks=[PoisonAtSecondEpoch(), ckpt])
    module = WeakLabelModule()
    with pytest.raises(TrainingDiverged, match="not finite at the end of epoch 1"):
        trainer.fit(module, datamodule=datamodule)
    saved = torch.load(tmp_path / "last.ckpt", weights_only=False)
    assert saved["epoch"] == 0
    assert all(torch.isfinite(v).all() for v in saved["state_dict"].values() if v.is_floating_point())


@pytest.mark.parametrize("regularizer", [GaussianKL, AdversarialUniform, GumbelSoftmaxGroups])
def test_every_family_trains_and_generates(datamodule, regularizer):
    module = WeakLabelModule(regularizer=regularizer())
    _fit_steps(module, datamodule, steps=2)
    latents = torch.randn(20, 3, 8)
    labels = torch.arange(20)[:, None].remainder(2).expand(20, 5).clone()
    module.set_label_gaussians(fit_label_gaussians(latents, labels, None, SIZES, AXES))
    image = datamodule.train_set[0][IMAGE]
    out = module.generate(image, {2: 1, 4: 0}, n=3, seed=0)
    assert out["positions"].shape == (3, 240, 7) and out["efforts"].shape == (3, 240, 7)
    assert torch.isfinite(out["normalized"]).all()
    # the channel ranges travel with the model: denormalised = the data's units
    assert torch.allclose(module.channel_min, datamodule.normalizer.minimum)


def test_generate_needs_label_gaussians():
    with pytest.raises(RuntimeError, match="label Gaussians"):
        WeakLabelModule().generate(torch.rand(3, 128, 128), {0: 1})


def test_checkpoint_round_trip_reproduces_generation(smoke_ckpt, dataset_dir):
    import datasets

    image = torch.from_numpy(
        datasets.load_dataset(str(dataset_dir), "dabbing", split="test").with_format("numpy")[0]["image"]
    ).permute(2, 0, 1).float() / 255.0
    first = load_module(smoke_ckpt)
    assert first.has_label_gaussians  # fitted by the callback and saved with the weights
    a = first.generate(image, {2: 1, 3: 1, 4: 1}, n=4, seed=7)
    b = load_module(smoke_ckpt).generate(image, {2: 1, 3: 1, 4: 1}, n=4, seed=7)
    assert torch.equal(a["positions"], b["positions"]) and torch.equal(a["efforts"], b["efforts"])
    c = first.generate(image, {2: 1, 3: 1, 4: 1}, n=4, seed=8)
    assert not torch.equal(a["positions"], c["positions"])


def test_single_label_uses_the_full_gaussian_and_composition_only_the_axes(smoke_ckpt):
    module = load_module(smoke_ckpt)
    image = torch.rand(3, 128, 128)
    g = module.label_gaussians
    single = module.generate(image, {2: 0}, n=4000, seed=0)["c"]
    assert torch.allclose(single.mean(0), g.means[2, 0], atol=0.1)  # Algorithm 1: all 8 dimensions
    both = module.generate(image, {2: 0, 3: 1}, n=4000, seed=0, sampler="paper")["c"]
    assert torch.allclose(both[:, 2].mean(), g.means[2, 0, 2], atol=0.1)
    assert torch.allclose(both[:, 3].mean(), g.means[3, 1, 3], atol=0.1)
    assert torch.allclose(both[:, 5:].mean(0), torch.zeros(3), atol=0.1)  # Algorithm 2: the prior elsewhere


def _scene_batch(b: int = 6) -> dict:
    from weaklfd.schema import LANDMARKS

    batch = _batch(b)
    g = torch.Generator().manual_seed(1)
    batch[LANDMARKS] = torch.rand(b, 1, 2, generator=g) * 2 - 1
    batch[LANDMARKS][0] = float("nan")  # an object the segmentation did not find: no target
    return batch


def test_scene_loss_and_position_adversary_enter_the_loss_and_ignore_unseen_objects():
    from weaklfd.nn.losses import scene_loss

    torch.manual_seed(0)
    module = WeakLabelModule(scene_weight=5.0, position_adversary=2.0, image_encoder="keypoints")
    loss, logs = module._losses(_scene_batch(), "train")
    assert {"train/scene", "train/position_from_c", "train/image_code_std"} <= set(logs)
    assert torch.isfinite(loss) and logs["train/scene"] > 0
    target = torch.tensor([[[0.5, -0.5]], [[float("nan"), float("nan")]]])
    assert float(scene_loss(torch.tensor([[0.5, 0.0], [9.0, 9.0]]), target)) == pytest.approx(0.25)  # the NaN row adds 0
    loss.backward()
    assert module.scene_head.weight.grad.abs().sum() > 0 and module.adversary[0].weight.grad.abs().sum() > 0


def test_the_adversary_term_pushes_c_away_only_up_to_chance():
    module = WeakLabelModule(position_adversary=1.0)
    landmarks = torch.tensor([[[0.2, 0.1]], [[-0.2, -0.1]], [[0.1, -0.3]], [[-0.1, 0.3]]])
    c = torch.randn(4, 8, requires_grad=True)
    adversary, encoder_term = module._position_adversary(c, landmarks)
    encoder_term.backward()
    assert module.adversary[0].weight.grad is None  # the encoder's term never trains the adversary
    chance = float(landmarks.reshape(4, 2).var(0, correction=0).sum())
    assert float(encoder_term) >= -chance - 1e-6  # capped: c is never rewarded beyond carrying nothing


def test_the_adversary_cap_is_the_variance_of_the_objects_that_were_found():
    module = WeakLabelModule(position_adversary=1.0)
    nan = float("nan")
    landmarks = torch.tensor([[[0.4, 0.2]], [[nan, nan]], [[0.0, -0.2]], [[nan, nan]]])
    with torch.no_grad():  # an adversary far off, so the error is above chance and the cap binds
        module.adversary[-1].bias.fill_(50.0)
    _, encoder_term = module._position_adversary(torch.randn(4, 8), landmarks)
    seen = landmarks[[0, 2]].reshape(2, 2)
    chance = float(seen.var(0, correction=0).sum())  # 0.08: the mean of the two found, not of zeros in their place
    assert float(encoder_term) == pytest.approx(-chance)


def test_the_extremes_loss_sees_a_flattened_peak_that_the_mse_barely_sees():
    from weaklfd.nn.losses import extremes_loss

    target = torch.zeros(2, 240, 14)
    target[:, 118:122, 8] = 1.0  # a four-step press on one effort channel
    flattened = target.clone()
    flattened[:, 118:122, 8] = 0.5  # the peak halved: 4 of 3360 values off
    assert float(extremes_loss(target, target)) == 0.0
    assert float(extremes_loss(flattened, target)) == pytest.approx(0.25)  # one channel's max off by 0.5
    assert float((flattened - target).pow(2).mean()) < 1e-3


def test_the_timing_loss_sees_a_late_peak_that_the_extremes_loss_does_not():
    from weaklfd.nn.losses import extremes_loss, timing_loss

    target = torch.zeros(2, 240, 14)
    target[:, 58:62, 8] = 1.0  # a press peaking at step 60 (fast: the heuristic's bound is 80)
    late = torch.zeros_like(target)
    late[:, 118:122, 8] = 1.0  # the same press peaking at step 120 (slow)
    assert float(extremes_loss(late, target)) == 0.0  # same height: the extremes term is blind to it
    assert float(timing_loss(target, target)) == pytest.approx(0.0, abs=1e-12)
    assert float(timing_loss(late, target)) == pytest.approx((60 / 239) ** 2, rel=1e-3)  # one channel's peak, 60 steps late
    late.requires_grad_(True)
    timing_loss(late, target).backward()
    assert late.grad[0, 60, 8] < 0 < late.grad[0, 120, 8]  # descending it raises the early step, lowers the late one


@pytest.mark.parametrize("option, term", [("peak_weight", "peak"), ("timing_weight", "timing"), ("swap_weight", "swap"), ("scene_shuffle_weight", "scene_shuffle")])
def test_an_added_term_enters_the_loss_with_its_weight_and_is_off_by_default(option, term):
    torch.manual_seed(0)
    loss, logs = WeakLabelModule(**{option: 7.0})._losses(_batch(), "train")
    expected = logs["train/mse"] + 0.1 * logs["train/reg"] + 10.0 * logs["train/ce"] + 7.0 * logs[f"train/{term}"]
    assert torch.allclose(loss, expected) and logs[f"train/{term}"] > 0
    assert f"train/{term}" not in WeakLabelModule()._losses(_batch(), "train")[1]  # 0 (the paper): no term


def test_the_effort_weight_scales_only_the_effort_channels_error():
    batch = _batch()
    torch.manual_seed(0)
    module = WeakLabelModule()
    torch.manual_seed(0)
    weighted = WeakLabelModule(effort_weight=4.0)
    weighted.load_state_dict(module.state_dict())  # the same weights, so the same reconstruction
    torch.manual_seed(1)
    loss, logs = module._losses(batch, "train")
    torch.manual_seed(1)
    loss_w, logs_w = weighted._losses(batch, "train")
    recon = module(batch[IMAGE], batch[TRAJECTORY], module._noise("train", 0))["recon"]
    effort_error = (recon - batch[TRAJECTORY])[..., 7:].pow(2).sum(dim=(1, 2)).mean()
    assert torch.allclose(logs_w["train/mse"], logs["train/mse"])  # logged unweighted
    assert torch.allclose(loss_w - loss, 3.0 * effort_error, rtol=1e-4)  # alpha 1: (4 - 1) x the efforts' error
    assert effort_error > 0


def test_image_code_noise_reaches_only_the_decoder_and_only_in_training():
    batch = _batch()
    torch.manual_seed(0)
    plain = WeakLabelModule(image_encoder="keypoints")
    noisy = WeakLabelModule(image_encoder="keypoints", image_code_noise=0.5)
    noisy.load_state_dict(plain.state_dict())
    runs = {}
    for name, module in (("plain", plain), ("noisy", noisy)):
        module.train()
        runs[name] = module(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(3))
        module.eval()
        runs[name + "_eval"] = module(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(3))
    assert torch.equal(runs["plain"]["i"], runs["noisy"]["i"]) and torch.equal(runs["plain"]["c"], runs["noisy"]["c"])
    assert not torch.allclose(runs["plain"]["recon"], runs["noisy"]["recon"])  # the decoder saw a noisy i
    assert torch.equal(runs["plain_eval"]["recon"], runs["noisy_eval"]["recon"])  # evaluation and generation: none


@pytest.mark.parametrize("regularizer", [GaussianKL, AdversarialUniform, GumbelSoftmaxGroups])
def test_the_swap_term_recombines_only_the_concept_axes_and_trains_only_decoder_and_trajectory_encoder(regularizer):
    batch = _batch(6)
    module = WeakLabelModule(regularizer=regularizer(), image_encoder="keypoints", swap_weight=1.0)
    out = module(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(0))
    c, i = out["c"].detach().requires_grad_(True), out["i"].detach().requires_grad_(True)
    decoded = []
    real_decode = module.decode
    module.decode = lambda code, image_code: decoded.append(code.clone()) or real_decode(code, image_code)
    swap = module._swap_consistency(c, i, torch.Generator().manual_seed(1))
    module.decode = real_decode
    mixed = decoded[0]
    free = [a for a in range(8) if a not in AXES]
    assert torch.equal(mixed[:, free], c[:, free].detach())  # the free axes stay each row's own
    for a in AXES:  # each concept axis is a permutation of the batch's values on it
        assert torch.equal(mixed[:, a].sort().values, c[:, a].detach().sort().values)
    assert not torch.equal(mixed[:, AXES], c[:, AXES].detach())  # and rows were recombined
    swap.backward()
    assert c.grad is None and i.grad is None  # the codes are targets: the term does not move them
    assert all(p.grad is None for p in module.image_encoder.parameters())  # nor the scene code
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in module.decoder.parameters())
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in module.trajectory_encoder.parameters())
    assert float(swap) > 0


def test_the_scene_shuffle_term_decodes_each_c_with_another_scene_and_scores_only_the_efforts():
    batch = _batch(6)
    module = WeakLabelModule(image_encoder="keypoints", scene_shuffle_weight=1.0)
    out = module(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(0))
    c, i = out["c"].detach().requires_grad_(True), out["i"].detach().requires_grad_(True)
    seen = []
    real_decode = module.decode
    module.decode = lambda code, image_code: seen.append(image_code) or real_decode(code, image_code)
    term = module._scene_shuffled_efforts(c, i, batch[TRAJECTORY], torch.Generator().manual_seed(1))
    module.decode = real_decode
    assert torch.equal(seen[0].sort(0).values, i.detach().sort(0).values) and not torch.equal(seen[0], i.detach())
    made = real_decode(c, seen[0])
    assert torch.allclose(term, (made - batch[TRAJECTORY])[..., 7:].pow(2).sum(dim=(1, 2)).mean())  # efforts only
    term.backward()
    assert i.grad is None and c.grad is not None  # c must carry the efforts; i is left to the scene


def test_the_nearest_pairing_decodes_each_c_in_the_nearest_other_demonstrations_scene():
    batch = _batch(4)
    batch[DEMO_ID] = torch.tensor([10, 11, 12, 10])  # rows 0 and 3: two copies of one demonstration
    batch[LANDMARKS] = torch.tensor([[[0.0, 0.0]], [[0.5, 0.0]], [[0.9, 0.0]], [[0.01, 0.0]]])
    module = WeakLabelModule(image_encoder="keypoints", scene_shuffle_weight=1.0, scene_shuffle_pairing="nearest")
    i = torch.arange(8.0).reshape(4, 2)
    other, found = module._nearest_scene_codes(i, batch[LANDMARKS], batch[DEMO_ID])
    assert found.all() and torch.equal(other, i[[1, 2, 1, 1]])  # row 3's own copy (row 0) is nearer, and skipped
    module._scene_bank[20] = (torch.tensor([0.02, 0.0]), torch.tensor([-1.0, -1.0]))  # a demonstration of an earlier batch
    other, _ = module._nearest_scene_codes(i, batch[LANDMARKS], batch[DEMO_ID])
    assert torch.equal(other[[0, 3]], torch.tensor([[-1.0, -1.0]] * 2)) and torch.equal(other[2], i[1])
    batch[LANDMARKS][2] = float("nan")  # an unseen object: no neighbour, and no one's neighbour
    other, found = module._nearest_scene_codes(i, batch[LANDMARKS], batch[DEMO_ID])
    assert found.tolist() == [True, True, False, True] and torch.equal(other[1], torch.tensor([-1.0, -1.0]))

    module._scene_bank.clear()
    out = module(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(0))
    c = out["c"].detach().requires_grad_(True)
    term = module._nearest_scene_efforts(c, out["i"], batch, update=True)
    assert sorted(module._scene_bank) == [10, 11, 12]  # the training step stored the batch's codes
    other, found = module._nearest_scene_codes(out["i"], batch[LANDMARKS], batch[DEMO_ID])
    err = (module.decode(c, other) - batch[TRAJECTORY])[..., 7:].pow(2).sum(dim=(1, 2))
    assert torch.allclose(term, err[found].mean())  # efforts only, over the rows that have a neighbour
    term.backward()
    assert c.grad is not None and all(p.grad is None for p in module.image_encoder.parameters())
    loss, logs = module._losses(batch, "val")
    assert logs["val/scene_shuffle"] > 0 and sorted(module._scene_bank) == [10, 11, 12]  # validation reads the bank only


def test_linear_scene_to_efforts_lets_the_image_code_move_the_efforts_only_by_a_linear_function():
    torch.manual_seed(0)
    module = WeakLabelModule(image_encoder="keypoints", image_code_dim=2, scene_to_efforts="linear")
    c1, c2 = torch.randn(2, 3, 8).unbind(0)
    i1, i2 = torch.randn(2, 3, 2).unbind(0)
    with torch.no_grad():
        out = {(a, b): module.decode(c, i) for a, c in (("c1", c1), ("c2", c2)) for b, i in (("i1", i1), ("i2", i2))}
        mid = module.decode(c1, 0.25 * i1 + 0.75 * i2)
    efforts = {k: v[..., 7:] for k, v in out.items()}
    # the scene's share of the efforts is the same whatever the code: no interaction of c and i
    assert torch.allclose(efforts["c1", "i1"] - efforts["c1", "i2"], efforts["c2", "i1"] - efforts["c2", "i2"], atol=1e-5)
    assert torch.allclose(mid[..., 7:], 0.25 * efforts["c1", "i1"] + 0.75 * efforts["c1", "i2"], atol=1e-5)  # affine in i
    assert not torch.allclose(efforts["c1", "i1"], efforts["c1", "i2"])  # but i does move them
    positions = {k: v[..., :7] for k, v in out.items()}
    assert not torch.allclose(mid[..., :7], 0.25 * positions["c1", "i1"] + 0.75 * positions["c1", "i2"], atol=1e-4)  # positions: the decoder's
    loss, logs = module._losses(_batch(), "train")
    assert torch.isfinite(loss) and out["c1", "i1"].shape == (3, 240, 14)


@pytest.mark.parametrize("mode", ["physics", "physics_residual"])
def test_physics_scene_to_efforts_computes_the_efforts_from_the_decoded_pose_and_force(mode):
    torch.manual_seed(0)
    module = WeakLabelModule(image_code_dim=2, scene_to_efforts=mode)
    module.channel_min.copy_(torch.tensor([-1.5] * 7 + [-20.0] * 7))
    module.channel_max.copy_(torch.tensor([1.5] * 7 + [20.0] * 7))
    c, i = torch.randn(3, 8, requires_grad=True), torch.randn(3, 2)
    recon = module.decode(c, i)
    out = module.decoder(torch.cat([c, i], dim=-1))  # 7 positions, 3 force channels, 7 residuals if any
    assert out.shape[-1] == (17 if mode == "physics_residual" else 10) and recon.shape == (3, 240, 14)
    assert torch.equal(recon[..., :7], out[..., :7])
    q, _ = module.denormalize(recon)
    tau = module._physics.arm.motor_torques(q.detach(), 0.0, out[..., 7:10].detach() * 20.0)  # gravity - counterbalance + J^T f
    physics = 2.0 * (tau + 20.0) / 40.0 - 1.0
    residual = out[..., 10:] if mode == "physics_residual" else 0.0
    assert torch.allclose(recon[..., 7:], physics + residual, atol=1e-5)
    recon[..., 7:].sum().backward()  # the efforts' error reaches c through the force channels
    assert c.grad.abs().sum() > 0
    loss, logs = module._losses(_batch(), "train")
    assert torch.isfinite(loss)


def test_physics_c_decodes_the_force_from_c_alone_so_the_scene_moves_the_efforts_only_through_the_pose():
    torch.manual_seed(0)
    module = WeakLabelModule(image_code_dim=2, scene_to_efforts="physics_c")
    module.channel_min.copy_(torch.tensor([-1.5] * 7 + [-20.0] * 7))
    module.channel_max.copy_(torch.tensor([1.5] * 7 + [20.0] * 7))
    c, (i1, i2) = torch.randn(3, 8, requires_grad=True), torch.randn(2, 3, 2).unbind(0)
    recon1, recon2 = module.decode(c, i1), module.decode(c, i2)
    assert recon1.shape == (3, 240, 14) and not torch.allclose(recon1[..., :7], recon2[..., :7])  # i moves the pose
    force = []
    for recon in (recon1, recon2):
        q, tau = module.denormalize(recon)
        force.append(module._physics.contact_force(q, tau))  # the force the efforts were made with, solved back
    assert torch.allclose(force[0], force[1], atol=0.25)  # the same press in either scene (float32 solves at random poses: up to ~0.2 N; with `physics` ~2 N)
    assert torch.allclose(force[0], module.force_decoder(c) * 20.0, atol=0.25)
    recon1[..., 7:].sum().backward()  # the efforts' error reaches c through the force decoder
    assert c.grad.abs().sum() > 0
    loss, logs = module._losses(_batch(), "train")
    assert torch.isfinite(loss)


def test_contact_force_recovers_the_force_the_efforts_were_made_with():
    from weaklfd.nn.physics import PhysicsEfforts

    physics = PhysicsEfforts()
    lo, hi = physics.arm.joint_limits.T.float().clamp(-3.0, 3.0)  # the continuous rolls: (-inf, inf)
    q = lo + (hi - lo) * torch.rand(2, 5, 7, generator=torch.Generator().manual_seed(0)) * 0.5 + (hi - lo) * 0.25
    force = torch.randn(2, 5, 3, generator=torch.Generator().manual_seed(1)) * 10.0
    tau = physics.arm.motor_torques(q, 0.0, force, physics.counterbalance).requires_grad_()
    found = physics.contact_force(q, tau)
    assert torch.allclose(found, force, atol=1e-2)
    found.sum().backward()  # linear in the efforts
    assert tau.grad.abs().sum() > 0
    other = physics.contact_force(q, tau.detach() + 0.5)  # efforts the pose and that force cannot explain
    assert not torch.allclose(other, force, atol=1e-2)


def test_independence_term_reads_the_concept_axes_of_the_batch_and_the_bank():
    from weaklfd.nn.independence import mean_dependence

    torch.manual_seed(0)
    module = WeakLabelModule(independence_weight=10.0)
    module.train()
    batch = {**_batch(), DEMO_ID: torch.tensor([10, 11, 10, 12])}  # two copies of demonstration 10
    loss, logs = module._losses(batch, "train")
    assert sorted(module._code_bank) == [10, 11, 12]  # the training step stored the batch's means
    assert torch.isfinite(loss) and logs["train/dependence"] >= 0
    mean = torch.randn(3, 8, requires_grad=True)
    module._code_bank = {100 + k: torch.randn(8) for k in range(20)}
    bank = torch.stack(list(module._code_bank.values()))
    term = module._axis_dependence(mean, torch.tensor([1, 2, 3]), update=False)
    term_all = term.detach()
    assert torch.allclose(term, mean_dependence(torch.cat([mean, bank])[:, :5]))  # the 5 concept axes only
    term.backward()
    assert mean.grad[:, :5].abs().sum() > 0 and mean.grad[:, 5:].abs().sum() == 0
    with pytest.raises(ValueError, match="independence_weight must be >= 0"):
        WeakLabelModule(independence_weight=-1.0)
    composed = WeakLabelModule(independence_weight=10.0, independence_groups=["force", "duration", "speed"])
    composed._code_bank = module._code_bank
    term = composed._axis_dependence(mean, torch.tensor([1, 2, 3]), update=False)
    assert torch.allclose(term, mean_dependence(torch.cat([mean, bank])[:, 2:5]))  # axes 2-4 only
    with pytest.raises(ValueError, match="independence_groups must name at least two of lateral, depth, force, duration, speed"):
        WeakLabelModule(independence_groups=["force", "hardness"])
    with pytest.raises(ValueError, match="independence_spatial must be one of train, detach"):
        WeakLabelModule(independence_spatial="frozen")
    kept = WeakLabelModule(independence_weight=10.0, independence_spatial="detach")
    kept._code_bank = module._code_bank
    mean.grad = None
    value = kept._axis_dependence(mean, torch.tensor([1, 2, 3]), update=False)
    assert torch.allclose(value, term_all)  # the same value
    value.backward()
    assert mean.grad[:, :2].abs().sum() == 0 and mean.grad[:, 2:5].abs().sum() > 0  # lateral and depth detached


def test_label_entropy_term_moves_the_code_of_unlabelled_groups_not_the_heads():
    from weaklfd.nn.heads import unlabelled_entropy

    torch.manual_seed(0)
    module = WeakLabelModule(gamma=0.0, label_entropy_weight=2.0)
    batch = _batch()
    loss, logs = module._losses(batch, "train")
    expected = unlabelled_entropy(module.heads(logs["_c"]), batch[LABELS])
    assert torch.allclose(logs["train/label_entropy"], expected)
    assert 0 < float(expected.detach()) <= 4 * math.log(2) * 1.0001  # 4 unlabelled binary groups per row
    assert torch.allclose(loss, logs["train/mse"] + 0.1 * logs["train/reg"] + 2.0 * logs["train/label_entropy"])  # beta 0.1
    module.zero_grad()
    logs["train/label_entropy"].backward()
    assert all(p.grad is None or p.grad.abs().sum() == 0 for p in module.heads.parameters())  # heads held fixed
    assert module.posterior_mlp.net[-1].weight.grad.abs().sum() > 0  # the code moves
    plain = WeakLabelModule(gamma=0.0)
    torch.manual_seed(0)
    assert "train/label_entropy" not in plain._losses(batch, "train")[1]
    with pytest.raises(ValueError, match="label_entropy_weight must be >= 0"):
        WeakLabelModule(label_entropy_weight=-1.0)


@pytest.mark.parametrize("pairing", ["random", "nearest"])
def test_scene_shuffle_spatial_detach_keeps_the_term_off_the_spatial_axes(pairing):
    batch = _batch(6)
    batch[DEMO_ID], batch[LANDMARKS] = torch.arange(6), torch.rand(6, 1, 2, generator=torch.Generator().manual_seed(2))
    grads = {}
    for spatial in ("train", "detach"):
        torch.manual_seed(0)
        module = WeakLabelModule(image_encoder="keypoints", scene_shuffle_weight=1.0, scene_shuffle_pairing=pairing, scene_shuffle_spatial=spatial)
        c = torch.randn(6, 8, requires_grad=True)
        module.forward = lambda image, trajectory, generator=None, c=c, m=module: {
            "i": m.image_encoder(image), "c": c, "reg": torch.zeros(()), "recon": torch.zeros_like(trajectory), "logits": m.heads(c)}
        module.hparams.gamma = 0.0  # only the shuffle term reaches c
        loss, _ = module._losses(batch, "train")
        loss.backward()
        grads[spatial] = c.grad.abs().sum(0)
    assert module.spatial_axes.tolist() == [True, True] + [False] * 6  # dabbing: lateral (c0) and depth (c1)
    assert (grads["train"][:2] > 0).all() and (grads["detach"][:2] == 0).all()
    assert torch.allclose(grads["detach"][2:], grads["train"][2:])  # the other axes get the same gradient


def test_the_keypoint_term_enters_the_loss_with_its_weight_and_leaves_the_code_as_it_is():
    batch = _batch()
    batch[LANDMARKS] = torch.rand(4, 1, 2, generator=torch.Generator().manual_seed(2)) * 2 - 1
    torch.manual_seed(0)
    plain = WeakLabelModule(image_encoder="keypoints", scene_weight=100.0)
    torch.manual_seed(0)
    module = WeakLabelModule(image_encoder="keypoints", scene_weight=100.0, keypoint_weight=10.0)
    loss_plain, logs_plain = plain._losses(batch, "train")
    loss, logs = module._losses(batch, "train")
    assert torch.allclose(loss, loss_plain + 10.0 * logs["train/keypoints"]) and logs["train/keypoints"] > 0
    assert torch.equal(logs["train/mse"], logs_plain["train/mse"])  # the same code and reconstruction


@pytest.mark.parametrize("keypoint_weight", [0.0, 1.0])
def test_image_code_norm_standardises_i_in_training_and_uses_running_statistics_in_evaluation(keypoint_weight):
    batch = _batch(6)
    batch[LANDMARKS] = torch.rand(6, 1, 2, generator=torch.Generator().manual_seed(2)) * 2 - 1
    module = WeakLabelModule(image_encoder="keypoints", image_code_dim=2, scene_weight=1.0, image_code_norm=True, keypoint_weight=keypoint_weight)
    out = module(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(0))
    assert torch.allclose(out["i"].mean(0), torch.zeros(2), atol=1e-5)
    raw = module.image_encoder[0](batch[IMAGE]).detach()  # the keypoint encoder's own code
    assert torch.allclose(out["i"], (raw - raw.mean(0)) / (raw.var(0, unbiased=False) + 1e-5).sqrt(), atol=1e-4)
    module.eval()
    single = module(batch[IMAGE][:1], batch[TRAJECTORY][:1])  # one scene: the running statistics, not the batch's
    assert torch.isfinite(single["i"]).all() and single["recon"].shape == (1, 240, 14)


def test_image_code_norm_evaluates_with_the_codes_statistics_over_the_training_samples(datamodule):
    torch.manual_seed(0)
    module = WeakLabelModule(image_encoder="keypoints", image_code_dim=2, scene_weight=1.0, image_code_norm=True)
    _fit_steps(module, datamodule, steps=3)  # fewer steps than an epoch: the max_steps end refreshes them
    encoder, norm = module.image_encoder
    with torch.no_grad():
        raw = torch.cat([encoder(b[IMAGE]) for b in torch.utils.data.DataLoader(datamodule.train_set, batch_size=32)])
    # a moving average of 3 batches (momentum 0.1) would be ~0.27 of the batches' means and ~0.73 + 0.27 var
    assert torch.allclose(norm.running_mean, raw.mean(0), rtol=1e-4, atol=1e-7)
    assert torch.allclose(norm.running_var, raw.var(0), rtol=1e-3) and norm.momentum == 0.1
    module.eval()
    with torch.no_grad():
        i = module.image_encoder(datamodule.train_set.images.float() / 255.0)
    expected_std = (raw.var(0) / (raw.var(0) + norm.eps)).sqrt()  # BatchNorm's eps floors a tiny variance
    assert torch.allclose(i.mean(0), torch.zeros(2), atol=1e-3) and torch.allclose(i.std(0), expected_std, rtol=2e-2)


def test_new_options_are_checked():
    with pytest.raises(ValueError, match="scene_shuffle_weight must be >= 0"):
        WeakLabelModule(scene_shuffle_weight=-1.0)
    with pytest.raises(ValueError, match="keypoint_weight must be >= 0, and needs image_encoder keypoints"):
        WeakLabelModule(keypoint_weight=1.0)  # the paper's convolutional encoder has no keypoint maps
    with pytest.raises(ValueError, match="scene_shuffle_spatial must be one of train, detach"):
        WeakLabelModule(scene_shuffle_spatial="frozen")
    with pytest.raises(ValueError, match="scene_to_efforts must be one of decoder, linear, physics, physics_residual, physics_c"):
        WeakLabelModule(scene_to_efforts="additive")
    with pytest.raises(ValueError, match="scene_shuffle_pairing must be one of random, nearest"):
        WeakLabelModule(scene_shuffle_pairing="closest")
    with pytest.raises(ValueError, match="swap_weight must be >= 0"):
        WeakLabelModule(swap_weight=-1.0)
    with pytest.raises(ValueError, match="image_code_noise must be >= 0"):
        WeakLabelModule(image_code_noise=-0.1)
    with pytest.raises(ValueError, match="effort_weight must be > 0"):
        WeakLabelModule(effort_weight=0.0)
    with pytest.raises(ValueError, match="image_encoder must be one of"):
        WeakLabelModule(image_encoder="resnet")
    with pytest.raises(ValueError, match="timing_temperature must be > 0"):
        WeakLabelModule(timing_temperature=0.0)
    with pytest.raises(ValueError, match="beta_unaligned needs beta > 0"):
        WeakLabelModule(beta=0.0, beta_unaligned=1.0)
    module = WeakLabelModule(beta=0.5, beta_unaligned=2.0)
    assert module.regularizer.axis_weights.tolist() == [1.0] * 5 + [4.0] * 3


def test_generate_offers_every_sampler(smoke_ckpt):
    module = load_module(smoke_ckpt)
    image = torch.rand(3, 128, 128)
    outs = {s: module.generate(image, {2: 1, 3: 0, 4: 1}, n=3, seed=0, sampler=s)["c"] for s in ("paper", "conditional", "product")}
    assert not torch.equal(outs["paper"], outs["product"]) and all(o.shape == (3, 8) for o in outs.values())
    with pytest.raises(ValueError, match="unknown sampler"):
        module.generate(image, {2: 1, 3: 0}, n=1, sampler="magic")


@pytest.mark.parametrize("sampler", ["paper", "conditional", "product"])
def test_generate_passes_the_emphasis_to_every_sampler(smoke_ckpt, sampler):
    module = load_module(smoke_ckpt)
    image, spec = torch.rand(3, 128, 128), {2: 1, 3: 0, 4: 1}
    base, pushed = (module.generate(image, spec, n=3, seed=0, sampler=sampler, emphasis=e)["c"] for e in (1.0, 2.0))
    shift = module.label_gaussians.emphasis_shift(spec, 2.0).to(base.dtype)
    axes = [module.label_gaussians.group_axes[j] for j in spec]
    assert torch.allclose((pushed - base)[:, axes], shift[axes].expand(3, -1), atol=1e-5)


def test_transport_term_asks_for_the_own_dab_moved_with_the_other_scenes_cube():
    from weaklfd.nn.losses import dab_landmarks

    batch = _batch(6)
    batch[LANDMARKS] = torch.rand(6, 1, 2, generator=torch.Generator().manual_seed(3)) * 2 - 1
    batch[LANDMARKS][5] = float("nan")  # a cube not found: its row and the row paired with it are left out
    module = WeakLabelModule(gamma=0.0, transport_weight=2.0)
    perm = torch.randperm(6, generator=module._noise("train_transport", 0))
    i = torch.randn(6, 4, requires_grad=True)
    real_decode = module.decode
    module.decode = lambda code, image_code: batch[TRAJECTORY] + 0.0 * code.sum()  # every code decoded as its own demonstration
    term = module._transported(i, batch, module._noise("train_transport", 0))["transport"]
    cube = batch[LANDMARKS][:, 0]
    shift = (cube - cube[perm]).pow(2).sum(-1)  # the own dab, not moved with the cube, misses by the cubes' distance
    assert torch.allclose(term, shift[torch.isfinite(shift)].mean())
    module.decode = real_decode  # the real decoder: the term trains it and the trajectory's code, never the image code
    torch.manual_seed(0)
    loss, logs = module._losses(batch, "train")
    assert torch.allclose(loss, logs["train/mse"] + 0.1 * logs["train/reg"] + 2.0 * logs["train/transport"])  # beta 0.1
    module.zero_grad()
    logs["train/transport"].backward()

    def grads(part: torch.nn.Module) -> float:
        return float(sum(p.grad.abs().sum() for p in part.parameters() if p.grad is not None))

    assert grads(module.decoder) > 0 and grads(module.trajectory_encoder) > 0
    assert grads(module.image_encoder) == 0
    own = dab_landmarks(module.denormalize(batch[TRAJECTORY])[0], *module._dab_geometry)
    assert own.shape == (6, 2) and torch.isfinite(own).all()
    with pytest.raises(ValueError, match="transport_weight must be >= 0, and is for dabbing"):
        WeakLabelModule(task="pouring", group_sizes=[3, 2, 2], group_axes=[0, 1, 2], transport_weight=1.0)


def test_press_transport_asks_for_the_own_press_force_in_the_other_scene():
    batch = _batch(6)
    batch[LANDMARKS] = torch.rand(6, 1, 2, generator=torch.Generator().manual_seed(3)) * 2 - 1
    module = WeakLabelModule(gamma=0.0, transport_weight=2.0, press_transport_weight=3.0)
    i = torch.randn(6, 4, requires_grad=True)
    real_decode = module.decode
    module.decode = lambda code, image_code: batch[TRAJECTORY] + 0.0 * code.sum()  # every code decoded as its own demonstration
    assert float(module._transported(i, batch, module._noise("train_transport", 0))["press_transport"]) == 0.0
    pressed = batch[TRAJECTORY].clone()
    pressed[:, 100:120, N_JOINTS:] += 0.1  # the same pose, other efforts: another force
    module.decode = lambda code, image_code: pressed + 0.0 * code.sum()
    assert float(module._transported(i, batch, module._noise("train_transport", 0))["press_transport"]) > 0
    module.decode = real_decode
    torch.manual_seed(0)
    loss, logs = module._losses(batch, "train")
    expected = logs["train/mse"] + 0.1 * logs["train/reg"] + 2.0 * logs["train/transport"] + 3.0 * logs["train/press_transport"]
    assert torch.allclose(loss, expected)
    module.zero_grad()
    logs["train/press_transport"].backward()
    assert sum(p.grad.abs().sum() for p in module.decoder.parameters() if p.grad is not None) > 0
    assert all(p.grad is None or not p.grad.any() for p in module.image_encoder.parameters())
    with pytest.raises(ValueError, match="press_transport_weight must be >= 0, and is for dabbing"):
        WeakLabelModule(task="pouring", group_sizes=[3, 2, 2], group_axes=[0, 1, 2], press_transport_weight=1.0)
