"""The pouring transport term: the pour point moved to another scene keeps its cup."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from datamodules import WeakLabelDataModule
from datamodules.datamodule import load_local
from weaklfd.errors import ConfigError
from weaklfd.losses import PourTransport, Step
from weaklfd.losses.transport import transported
from weaklfd.metrics import HeuristicLabeler
from weaklfd.module import WeakLabelModule
from weaklfd.nn.losses import pour_landmarks, pour_manner
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import IMAGE, TRAJECTORY


def term(name: str, **init_args) -> dict:
    return {"class_path": f"weaklfd.losses.{name}", "init_args": init_args}


def first_batch(dataset_dir) -> dict:
    dm = WeakLabelDataModule(path=str(dataset_dir), task="pouring", copies=1)
    dm.setup("fit")
    return next(iter(dm.train_dataloader()))


def pour_module(**transport) -> WeakLabelModule:
    """A pouring module with the reconstruction and a PourTransport of ``transport``'s settings (seeded)."""
    torch.manual_seed(0)
    return WeakLabelModule(task="pouring", group_sizes=[2, 2, 2], group_axes=[0, 1, 2],
                           losses=[term("Reconstruction", weight=1.0), term("PourTransport", weight=1.0, **transport)])


def test_the_pour_point_is_the_one_the_cup_heuristic_reads(dataset_dir):
    from weaklfd.evaluation import spatial_points

    rows = load_local(dataset_dir, "pouring", split="train").with_format("numpy")[:8]
    q = torch.from_numpy(rows["joint_positions"]).double()
    labeler = HeuristicLabeler("pouring", torch.full((7,), -10.0), torch.full((7,), 10.0))
    px = spatial_points(labeler, q).numpy()  # (8, 2) the heuristic's pour point, pixels
    camera = Kinect2Camera()
    uv = pour_landmarks(q.float(), PR2Arm(dtype=torch.float32), camera, labeler.rim_z).numpy()
    expected = px / np.array([camera.width - 1.0, camera.height - 1.0]) * 2 - 1
    assert np.abs(uv - expected).max() < 2e-3  # float32 kinematics against float64


def test_a_transported_pour_is_scored_and_trains_the_decoder(dataset_dir):
    batch = first_batch(dataset_dir)
    module = pour_module()
    loss, logs, _ = module._losses(batch, "train")
    value = logs["train/pour_transport"].detach()
    assert torch.isfinite(value) and float(value) > 0
    loss.backward()
    grads = [p.grad for p in module.net.decoder.parameters() if p.grad is not None]
    assert grads and any(float(g.abs().sum()) > 0 for g in grads)


@pytest.mark.parametrize("kwargs, message", [({"rim_z": float("nan")}, "rim_z must be a finite number"),
                                             ({"rim_z": True}, "rim_z must be a finite number"),
                                             ({"weight": -1.0}, "weight must be a finite number >= 0")])
def test_bad_settings_are_one_config_error(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        PourTransport(**kwargs)


def test_it_is_for_pouring_and_its_spec_rebuilds_it():
    with pytest.raises(ConfigError, match="PourTransport is for pouring, not dabbing"):
        WeakLabelModule(losses=[term("PourTransport", weight=1.0)])
    spec = PourTransport(weight=3.0, rim_z=0.75).spec()
    assert spec == {"class_path": "weaklfd.losses.PourTransport", "init_args": {"weight": 3.0, "rim_z": 0.75}}


def test_the_manner_is_what_the_side_and_amount_heuristics_read(dataset_dir):
    from weaklfd.metrics.heuristics import held_pour, pour_pose, side_class

    rows = load_local(dataset_dir, "pouring", split="train").with_format("numpy")[:8]
    q = torch.from_numpy(rows["joint_positions"]).float()
    arm = PR2Arm(dtype=torch.float32)
    manner = pour_manner(q, arm)
    _, tilt = pour_pose(q, arm)
    torch.testing.assert_close(manner[:, 0], held_pour(tilt)[0], atol=2e-3, rtol=0)
    assert bool((tilt.amax(dim=1) - manner[:, 0] < 0.2).all())  # a demonstration holds its pour near its peak
    assert torch.equal((manner[:, 1] > manner[:, 2]).long(), side_class(q, arm))
    torch.testing.assert_close(manner[:, 1:].norm(dim=-1), torch.ones(8))


def test_a_swapped_manner_is_scored_against_the_donors(dataset_dir):
    batch = first_batch(dataset_dir)
    module = pour_module(swap_manner="each", manner_weight=1.0)
    loss, logs, _ = module._losses(batch, "train")
    assert float(logs["train/pour_manner"].detach()) > 0 and torch.isfinite(loss)
    out = module.net(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(0))
    step = Step(module.net, batch, out, "train", lambda name: module._noise(f"train_{name}", 0))
    t = transported(step, "each")
    side, amount, c = t["donors"][:, 0], t["donors"][:, 1], t["c"]
    assert not torch.equal(side, amount)
    mixed = c.clone()
    mixed[:, 1], mixed[:, 2] = c[side, 1], c[amount, 2]  # side and amount each from its donor, the cup the row's own
    torch.testing.assert_close(t["decoded"], module.net.decode(mixed, out["i"].detach()[t["perm"]]))
    term_ = module.losses["pour_transport"]
    _, values = term_(step)
    own = pour_manner(t["own_positions"], PR2Arm(dtype=torch.float32))
    target = torch.cat([own[amount, :1], own[side, 1:]], dim=1)  # the amount donor's tilt, the side donor's gripper
    expected = (pour_manner(t["positions"], PR2Arm(dtype=torch.float32)) - target).pow(2).sum(-1).mean()
    torch.testing.assert_close(values["pour_manner"], expected, atol=1e-4, rtol=1e-3)


@pytest.mark.parametrize("kwargs, message", [({"swap_manner": "together"}, "swap_manner must be one of none, each"),
                                             ({"manner_weight": -1.0}, "manner_weight must be a number >= 0")])
def test_bad_manner_settings_are_one_config_error(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        PourTransport(**kwargs)


def test_a_one_step_tilt_is_not_the_pour_the_terms_read(dataset_dir):
    """A decoder that tips the container at the first step cannot pass that step off as the pour: the manner and
    the pour point are read in the held tilt, and the upright score sees the tipped start."""
    from weaklfd.losses.transport import held_tilt_at_ends

    rows = load_local(dataset_dir, "pouring", split="train").with_format("numpy")[:4]
    q = torch.from_numpy(rows["joint_positions"]).float()
    arm, camera = PR2Arm(dtype=torch.float32), Kinect2Camera()
    tipped = q.clone()
    tipped[:, 0, 6] += 2.5  # the first step's wrist roll tips the container over
    torch.testing.assert_close(pour_manner(tipped, arm), pour_manner(q, arm))
    torch.testing.assert_close(pour_landmarks(tipped, arm, camera, 0.80), pour_landmarks(q, arm, camera, 0.80))
    assert float(held_tilt_at_ends(q, arm, 10)) < 1e-3 < 1.0 < float(held_tilt_at_ends(tipped, arm, 10))


def test_the_upright_score_trains_the_decoder_and_is_in_the_spec(dataset_dir):
    batch = first_batch(dataset_dir)
    module = pour_module(upright_weight=10.0, upright_steps=5)
    loss, logs, _ = module._losses(batch, "train")
    assert float(logs["train/pour_upright"].detach()) > 0
    loss.backward()
    assert any(float(p.grad.abs().sum()) > 0 for p in module.net.decoder.parameters() if p.grad is not None)
    spec = PourTransport(weight=1.0, upright_weight=10.0, upright_steps=5).spec()
    assert spec["init_args"] == {"weight": 1.0, "rim_z": 0.8, "upright_weight": 10.0, "upright_steps": 5}


@pytest.mark.parametrize("kwargs, message", [({"upright_weight": -1.0}, "upright_weight must be a number >= 0"),
                                             ({"upright_weight": "1"}, "upright_weight must be a number >= 0"),
                                             ({"upright_steps": 0}, "upright_steps must be an integer from 1 to 60"),
                                             ({"upright_steps": 2.5}, "upright_steps must be an integer from 1 to 60"),
                                             ({"upright_steps": True}, "upright_steps must be an integer from 1 to 60")])
def test_bad_upright_settings_are_one_config_error(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        PourTransport(**kwargs)


def test_rows_decode_part_of_the_batch_with_donors_from_all_of_it(dataset_dir):
    batch = first_batch(dataset_dir)
    module = pour_module(swap_manner="each", manner_weight=1.0, upright_weight=1.0, rows=2)
    loss, logs, _ = module._losses(batch, "train")
    assert all(torch.isfinite(logs[f"train/{k}"]) for k in ("pour_transport", "pour_manner", "pour_upright"))
    out = module.net(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(0))
    step = Step(module.net, batch, out, "train", lambda name: module._noise(f"train_{name}", 0))
    t = transported(step, "each", 2)
    assert len(t["positions"]) == 2 and len(t["own_positions"]) == len(batch[TRAJECTORY])
    assert PourTransport(rows=2).spec()["init_args"]["rows"] == 2


@pytest.mark.parametrize("rows", [1, True, 2.5, "4"])
def test_bad_rows_are_one_config_error(rows):
    with pytest.raises(ConfigError, match="rows must be an integer >= 2"):
        PourTransport(rows=rows)
