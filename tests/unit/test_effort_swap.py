"""The dabbing transport pair with and without its effort swap: what each decodes, and against which target."""

from __future__ import annotations

import pytest
import torch

from datamodules import WeakLabelDataModule
from weaklfd.errors import ConfigError
from weaklfd.losses import PressTransport, Step, Transport
from weaklfd.losses.transport import swapped_axes, transported
from weaklfd.metrics.heuristics import held_steps, press_signals
from weaklfd.module import WeakLabelModule
from weaklfd.nn.losses import soft_held_fraction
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


def test_the_unswapped_decode_is_the_rows_own_code_in_another_scene(batch):
    module = WeakLabelModule(losses=[term("Reconstruction"), term("Transport"), term("PressTransport", weight=1.0)])
    step = _step(module, batch)
    plain = transported(step)
    c = plain["c"]
    assert swapped_axes(module.net) == [2, 3, 4]  # force, duration, speed
    assert torch.equal(plain["donors"], torch.arange(len(c))[:, None].expand(-1, 3))
    torch.testing.assert_close(plain["decoded"], module.net.decode(c, step.out["i"].detach()[plain["perm"]]))
    _, logs = module.losses["press_transport"](step)
    physics = PhysicsEfforts()
    own = physics.contact_force(plain["own_positions"], plain["own_efforts"])
    err = (physics.contact_force(plain["positions"], plain["efforts"]) - own) / physics.force_scale
    torch.testing.assert_close(logs["press_transport"], err.pow(2).sum(dim=(1, 2)).mean())
    swapped = transported(step, "each")  # its own decode, with the same scenes
    assert torch.equal(swapped["perm"], plain["perm"]) and not torch.allclose(swapped["decoded"], plain["decoded"])


def test_fewer_rows_decode_the_first_rows_as_the_whole_batch_does(batch):
    module = WeakLabelModule(losses=[term("Reconstruction"), term("Transport", swap_efforts="each", rows=3),
                                     term("PressTransport", weight=1.0, swap_efforts="each", rows=3)])
    step = _step(module, batch)
    whole, part = transported(step, "each"), transported(step, "each", 3)
    assert len(part["decoded"]) == 3 and len(whole["decoded"]) == len(batch[TRAJECTORY])
    assert torch.equal(part["perm"], whole["perm"][:3]) and torch.equal(part["donors"], whole["donors"][:3])
    torch.testing.assert_close(part["decoded"], whole["decoded"][:3])
    assert part["own_positions"].shape == whole["own_positions"].shape  # the donors' own features: every row
    _, logs = module.losses["transport"](step)
    _, press = module.losses["press_transport"](step)
    assert "transported_each_3" in step.cache and "transported_each" in step.cache  # the test's whole-batch decode
    total = logs["transport"] + press["press_transport"]
    assert torch.isfinite(total)
    total.backward()
    assert any(float(p.grad.abs().sum()) > 0 for p in module.net.decoder.parameters() if p.grad is not None)
    assert Transport(rows=3).spec()["init_args"] == {"weight": 1.0, "swap_efforts": "none", "rows": 3}
    assert "rows" not in Transport().spec()["init_args"]  # every row: the recipes that never named it


@pytest.mark.parametrize("bad", [1, 0, True, "4", 2.5])
def test_a_bad_rows_is_refused_in_one_line(bad):
    for cls in (Transport, PressTransport):
        with pytest.raises(ConfigError, match=f"{cls.__name__}: rows must be an integer >= 2 or null"):
            cls(rows=bad)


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


def test_the_smooth_held_count_is_the_duration_heuristics(batch):
    trajectory = batch[TRAJECTORY]
    signals = press_signals(trajectory[..., N_JOINTS:])
    hard = (signals >= signals.amax(dim=1, keepdim=True) - 0.2).float().sum(dim=1).mean(-1)
    torch.testing.assert_close(hard, held_steps(trajectory[..., N_JOINTS:]))
    soft = soft_held_fraction(signals, 0.2, temperature=1e-4).mean(-1) * trajectory.shape[1]
    assert (soft - hard).abs().max() < 1.0  # a sharp sigmoid counts the same steps


@pytest.mark.parametrize("make, message", [
    (lambda: Transport(swap_efforts=True), "Transport: swap_efforts must be one of none, each"),
    (lambda: PressTransport(swap_efforts="together"), "PressTransport: swap_efforts must be one of none, each"),
    (lambda: PressTransport(temperature=-1.0), "PressTransport: temperature must be > 0"),
])
def test_bad_settings_are_one_config_error(make, message):
    with pytest.raises(ConfigError, match=message):
        make()


def test_specs_rebuild_the_terms():
    assert Transport(weight=2.0, swap_efforts="each").spec()["init_args"] == {"weight": 2.0, "swap_efforts": "each"}
    spec = PressTransport(weight=3.0, swap_efforts="each").spec()
    assert spec == {"class_path": "weaklfd.losses.PressTransport",
                    "init_args": {"weight": 3.0, "swap_efforts": "each", "temperature": 0.02}}
