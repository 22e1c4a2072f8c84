"""The default recipe's faster loss path computes what the reference path computed.

The speed-ups (``weaklfd bench recipes``): the press-transport statics in closed form along the serial path
(:meth:`~weaklfd.nn.physics.PhysicsEfforts.statics`), the demonstration's own dab and force looked up by row
(:class:`~weaklfd.losses.transport.RowMemo`), the transported posterior reusing the step's trajectory code, and the
image-code refresh keeping a DemoDataset's images. The reference path is the code before them, written out here.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import torch
import yaml

import weaklfd.losses.transport as transport
from datamodules.demos import DemoDataset
from weaklfd.module import WeakLabelModule
from weaklfd.nn.losses import dab_landmarks
from weaklfd.nn.physics import PhysicsEfforts
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.fast_fk import SerialArmKinematics
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import IMAGE

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "golden"


pytestmark = pytest.mark.usefixtures("one_torch_thread")  # the outputs were frozen with one torch thread


def reference_contact_force(physics: PhysicsEfforts, q: torch.Tensor, tau: torch.Tensor) -> torch.Tensor:
    """PhysicsEfforts.contact_force as it was: the arm's motor torques and Jacobian, two FK passes."""
    with torch.no_grad():
        qf = q.detach().float().cpu()
        rest = physics.arm.motor_torques(qf, 0.0, None, physics.counterbalance)
        jac_v = physics.arm.jacobian(qf)[..., :3, :]
        solve = torch.linalg.solve(jac_v @ jac_v.mT, jac_v)
    return torch.einsum("...ij,...j->...i", solve.to(tau), tau - rest.to(tau))


def poses(*shape: int, seed: int = 0) -> torch.Tensor:
    return (torch.rand(*shape, 7, generator=torch.Generator().manual_seed(seed)) - 0.5) * 3


def test_statics_are_the_arm_s_to_float_rounding():
    physics = PhysicsEfforts()
    q = poses(300)
    rest, jac_v = physics.statics(q)  # closed form along the serial path, not pytorch-kinematics' tree
    torch.testing.assert_close(rest, physics.arm.motor_torques(q, 0.0, None, physics.counterbalance), rtol=0, atol=5e-5)
    torch.testing.assert_close(jac_v, physics.arm.jacobian(q)[:, :3], rtol=0, atol=1e-6)
    bare = PhysicsEfforts(counterbalance=None)
    torch.testing.assert_close(bare.statics(q)[0], bare.arm.gravity_torques(q), rtol=0, atol=5e-5)
    assert not torch.allclose(rest, bare.statics(q)[0])  # the counterbalance is there
    with pytest.raises(ValueError, match="one body per joint"):
        physics._serial.statics(q, physics.arm.bodies[:-1], 9.81)


def test_contact_force_is_the_reference_s_to_float_rounding():
    physics = PhysicsEfforts()
    q, tau = poses(3, 40), torch.randn(3, 40, 7, generator=torch.Generator().manual_seed(1)) * 10
    torch.testing.assert_close(physics.contact_force(q, tau), reference_contact_force(physics, q, tau), rtol=1e-4, atol=1e-3)


def test_row_memo_gives_each_row_as_its_batch_computes_it():
    physics, arm = PhysicsEfforts(), PR2Arm(dtype=torch.float32)
    geometry = (arm, Kinect2Camera(), SerialArmKinematics(arm))
    q, tau = poses(6, 30, seed=2), torch.randn(6, 30, 7, generator=torch.Generator().manual_seed(3)) * 10
    force, dab = transport.RowMemo(), transport.RowMemo()
    force(physics.contact_force, q[:4], tau[:4])
    dab(lambda p: dab_landmarks(p, *geometry), q[:4])
    order = torch.tensor([5, 2, 0, 4, 2, 1])  # seen and unseen rows, one twice
    assert torch.equal(force(physics.contact_force, q[order], tau[order]), physics.contact_force(q, tau)[order])
    assert torch.equal(dab(lambda p: dab_landmarks(p, *geometry), q[order]), dab_landmarks(q, *geometry)[order])
    assert len(force.rows) == 6
    small = transport.RowMemo(capacity=5)
    small(physics.contact_force, q[:4], tau[:4])
    assert torch.equal(small(physics.contact_force, q[2:], tau[2:]), physics.contact_force(q, tau)[2:])  # started over
    assert len(small.rows) == 4


def default_module(**network) -> tuple[WeakLabelModule, dict]:
    """The default dabbing recipe's module (``network``: settings changed from the recipe's)."""
    batches = torch.load(GOLDEN / "batches_dabbing.pt", weights_only=True)
    cfg = yaml.safe_load((ROOT / "recipes" / "vae_weak.yaml").read_text())
    model = {**cfg["model"], "network": {**cfg["model"]["network"], **network}}
    torch.manual_seed(0)
    module = WeakLabelModule(task="dabbing", group_sizes=batches["group_sizes"], group_axes=batches["group_axes"],
                             trajectory_shape=tuple(batches["trajectory_shape"]), **model)
    module.net.channel_min.copy_(batches["channel_min"])
    module.net.channel_max.copy_(batches["channel_max"])
    return module, batches


def reference_path(module: WeakLabelModule, monkeypatch) -> None:
    """The terms as they computed before the speed-ups: no memo, two FK passes, the batch encoded again."""
    press, dab = module.losses["press_transport"], module.losses["transport"]
    physics = press._physics
    monkeypatch.setattr(physics, "contact_force", lambda q, tau: reference_contact_force(physics, q, tau))
    press._own = dab._own = lambda fn, *tensors: fn(*tensors)
    monkeypatch.setattr(transport, "_posterior_mean", lambda net, i, trajectory: net.posterior(i, trajectory)[0])


def losses_and_gradients(module: WeakLabelModule, batches: dict) -> list[tuple[dict, dict]]:
    """Each step's logged values and the parameters' gradients: the first golden batch twice (the second time the
    memo has its rows) and the second once, in training mode, without an optimiser step."""
    out = []
    module.train()
    for k in (0, 0, 1):
        batch = {key: v.float() / 255 if key == IMAGE else v for key, v in batches["batches"][k].items()}
        module.zero_grad(set_to_none=True)
        loss, logs, _ = module._losses(batch, "train", k)
        loss.backward()
        grads = {n: p.grad.clone() for n, p in module.named_parameters() if p.grad is not None}
        out.append(({n: float(v.detach()) for n, v in logs.items()}, grads))
    return out


def test_default_recipe_terms_and_gradients_match_the_reference_path(monkeypatch):
    fast_module, batches = default_module()
    reference_module = copy.deepcopy(fast_module)
    fast = losses_and_gradients(fast_module, batches)
    reference_path(reference_module, monkeypatch)
    reference = losses_and_gradients(reference_module, batches)
    for (logs, grads), (ref_logs, ref_grads) in zip(fast, reference):
        assert logs.keys() == ref_logs.keys()  # every term's value bit for bit, but the closed-form statics' round-off
        for name, value in logs.items():
            assert value == (pytest.approx(ref_logs[name], rel=1e-5) if "press_transport" in name or "total" in name else ref_logs[name]), name
        assert grads.keys() == ref_grads.keys()
        for name, g in grads.items():  # the reused code's gradient is summed in another order: round-off only
            scale = ref_grads[name].abs().max().clamp(min=1e-12)
            assert (g - ref_grads[name]).abs().max() / scale < 1e-5, name


def test_a_module_with_a_kept_code_deep_copies():
    module, batches = default_module()
    batch = {key: v.float() / 255 if key == IMAGE else v for key, v in batches["batches"][0].items()}
    module._losses(batch, "train", 0)
    assert module.net.trajectory_encoder._latest_code.code is not None
    twin = copy.deepcopy(module)
    assert twin.net.trajectory_encoder._latest_code.code is None  # nothing of the step is copied


class _Shift:
    """A scene transform: the image rolled by a drawn amount (a pure function of the sample's generator)."""

    def __call__(self, image, trajectory, landmarks, generator):
        k = int(torch.randint(1, 20, (), generator=generator))
        return image.roll(k, dims=-1), trajectory, landmarks


def reference_refresh(net, dataset, batch_size: int = 64) -> tuple[torch.Tensor, torch.Tensor]:
    encoder, _ = net.image_encoder
    encoder.eval()
    loader = torch.utils.data.DataLoader(dataset, batch_size=batch_size)
    with torch.no_grad():
        codes = torch.cat([encoder(batch[IMAGE]) for batch in loader]).double()
    encoder.train()
    return codes.mean(0), codes.var(0)


def test_the_image_code_refresh_keeps_the_images_and_gives_the_same_statistics():
    module, _ = default_module(image_code_norm=True, image_code_detached=False)  # the refresh is image_code_norm's
    net, g = module.net, torch.Generator().manual_seed(4)
    n = 5
    dataset = DemoDataset(torch.randint(0, 256, (n, 3, 128, 128), dtype=torch.uint8, generator=g),
                          torch.rand(n, 240, 14, generator=g) * 2 - 1, torch.zeros(n, 5, dtype=torch.long),
                          torch.full((n,), 240), torch.arange(n), copies=30, scene_transform=_Shift())
    for _ in range(2):  # the second refresh reads the kept images
        net.refresh_image_code_statistics(dataset)
        mean, var = reference_refresh(net, dataset)
        norm = net.image_encoder[1]
        assert torch.equal(norm.running_mean, mean.to(norm.running_mean)) and torch.equal(norm.running_var, var.to(norm.running_var))
        with torch.no_grad():  # new weights: the kept images, the new codes
            net.image_encoder[0].parameters().__next__().mul_(1.5)
    kept = net.__dict__["_image_code_images"]
    assert kept[2][0].dtype == torch.uint8 and sum(len(b) for b in kept[2]) == len(dataset)
