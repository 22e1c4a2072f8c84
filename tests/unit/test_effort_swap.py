"""The dabbing pair's effort swap and the held-time term: what each decodes, and against which target."""

from __future__ import annotations

import pytest
import torch

from datamodules import WeakLabelDataModule
from weaklfd.errors import ConfigError
from weaklfd.losses import Holding, PressTransport, Step, Transport
from weaklfd.losses.shape import press_signals
from weaklfd.losses.transport import swapped_axes, transported
from weaklfd.metrics.heuristics import held_steps
from weaklfd.module import WeakLabelModule
from weaklfd.nn.losses import held_loss, soft_held_fraction
from weaklfd.nn.physics import PhysicsEfforts
from weaklfd.schema import IMAGE, N_JOINTS, TRAJECTORY


def term(name: str, **init_args) -> dict:
    return {"class_path": f"weaklfd.losses.{name}", "init_args": init_args}


@pytest.fixture(scope="module")
def batch(dataset_dir):
    dm = WeakLabelDataModule(path=str(dataset_dir), copies=1)
    dm.setup("fit")
    return next(iter(dm.train_dataloader()))


def _step(module, batch) -> Step:
    torch.manual_seed(0)
    out = module.net(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(0))
    return Step(module.net, batch, out, "train", lambda name: module._noise(f"train_{name}", 0))


def test_the_swapped_decode_takes_the_effort_axes_from_the_donor(batch):
    module = WeakLabelModule(losses=[term("Reconstruction"), term("Transport", swap_efforts="together")])
    step = _step(module, batch)
    t = transported(step, swap_efforts="together")
    perm, c = t["perm"], t["c"]
    donor = t["donors"][:, 0]
    assert torch.equal(t["donors"], donor[:, None].expand(-1, 3))  # one donor for the three axes
    assert sorted(donor.tolist()) == list(range(len(c))) and donor.tolist() != list(range(len(c)))
    axes = swapped_axes(module.net)
    assert axes == [2, 3, 4]  # force, duration, speed
    mixed = c.clone()
    mixed[:, axes] = c[donor][:, axes]
    positions, _ = module.net.denormalize(module.net.decode(mixed, step.out["i"].detach()[perm]))
    torch.testing.assert_close(t["positions"], positions)
    plain = transported(step)  # the unswapped form is its own decode, with the same scenes
    assert plain["donors"][:, 0].tolist() == list(range(len(c))) and torch.equal(plain["perm"], perm)
    assert not torch.allclose(plain["positions"], t["positions"])


def test_the_swapped_press_is_scored_against_the_donors_force(batch):
    module = WeakLabelModule(losses=[term("Reconstruction"), term("PressTransport", weight=1.0, swap_efforts="together")])
    step = _step(module, batch)
    _, logs = module.losses["press_transport"](step)
    t = step.cache["transported_together"]
    physics = PhysicsEfforts()
    target = physics.contact_force(t["own_positions"], t["own_efforts"])[t["donors"][:, 0]]
    err = (physics.contact_force(t["positions"], t["efforts"]) - target) / physics.force_scale
    torch.testing.assert_close(logs["press_transport"], err.pow(2).sum(dim=(1, 2)).mean())


def test_each_effort_axis_has_its_own_donor_and_its_own_feature(batch):
    module = WeakLabelModule(losses=[term("Reconstruction"), term("PressTransport", weight=1.0, swap_efforts="each")])
    step = _step(module, batch)
    _, logs = module.losses["press_transport"](step)
    t = step.cache["transported_each"]
    donors, c = t["donors"], t["c"]
    assert len({tuple(donors[:, k].tolist()) for k in range(3)}) == 3  # three different permutations
    mixed = c.clone()
    for k, axis in enumerate([2, 3, 4]):
        mixed[:, axis] = c[donors[:, k], axis]
    torch.testing.assert_close(t["decoded"], module.net.decode(mixed, step.out["i"].detach()[t["perm"]]))
    value = logs["press_transport"]
    assert torch.isfinite(value) and float(value.detach()) > 0
    value.backward()
    assert any(float(p.grad.abs().sum()) > 0 for p in module.net.decoder.parameters() if p.grad is not None)


def test_the_held_count_is_the_duration_heuristics(batch):
    trajectory = batch[TRAJECTORY]
    signals = press_signals(trajectory)
    hard = (signals >= signals.amax(dim=1, keepdim=True) - 0.2).float().sum(dim=1).mean(-1)
    torch.testing.assert_close(hard, held_steps(trajectory[..., N_JOINTS:]))
    soft = soft_held_fraction(signals, 0.2, temperature=1e-4).mean(-1) * trajectory.shape[1]
    assert (soft - hard).abs().max() < 1.0  # a sharp sigmoid counts the same steps
    assert float(held_loss(signals, signals, 0.2, 1e-4)) < 1e-4


def test_the_held_term_trains_a_press_to_stay_longer():
    t = torch.linspace(0, 1, 240)[None, :, None]
    target = (torch.exp(-((t - 0.5) / 0.2) ** 2)).expand(1, 240, 2).clone()  # a broad press
    recon = (torch.exp(-((t - 0.5) / 0.05) ** 2)).expand(1, 240, 2).clone().requires_grad_()  # a spike
    loss = held_loss(recon, target)
    loss.backward()
    assert float(loss.detach()) > 0.01
    stepped = recon - 1.0 * recon.grad
    assert float(held_loss(stepped.detach(), target)) < float(loss.detach())


@pytest.mark.parametrize("make, message", [
    (lambda: Transport(swap_efforts=True), "Transport: swap_efforts must be one of none, together, each"),
    (lambda: PressTransport(swap_efforts="all"), "PressTransport: swap_efforts must be one of none, together, each"),
    (lambda: PressTransport(temperature=-1.0), "PressTransport: temperature must be > 0"),
    (lambda: Holding(temperature=0.0), "Holding: temperature must be > 0"),
])
def test_bad_settings_are_one_config_error(make, message):
    with pytest.raises(ConfigError, match=message):
        make()


def test_specs_rebuild_the_terms_and_the_held_term_is_for_dabbing():
    assert Transport(weight=2.0, swap_efforts="each").spec()["init_args"] == {"weight": 2.0, "swap_efforts": "each"}
    assert Holding(weight=3.0).spec() == {"class_path": "weaklfd.losses.Holding",
                                          "init_args": {"weight": 3.0, "temperature": 0.02}}
    with pytest.raises(ConfigError, match="Holding is for dabbing, not pouring"):
        WeakLabelModule(task="pouring", group_sizes=[2, 2, 2], group_axes=[0, 1, 2], losses=[term("Holding")])
