"""The pouring transport term: the pour point moved to another scene keeps its cup."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from datamodules import WeakLabelDataModule
from datamodules.datamodule import load_local
from weaklfd.errors import ConfigError
from weaklfd.losses import PourTransport
from weaklfd.metrics import HeuristicLabeler
from weaklfd.module import WeakLabelModule
from weaklfd.nn.losses import pour_landmarks
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import PR2Arm


def term(name: str, **init_args) -> dict:
    return {"class_path": f"weaklfd.losses.{name}", "init_args": init_args}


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
    dm = WeakLabelDataModule(path=str(dataset_dir), task="pouring", copies=1)
    dm.setup("fit")
    batch = next(iter(dm.train_dataloader()))
    torch.manual_seed(0)
    module = WeakLabelModule(task="pouring", group_sizes=[2, 2, 2], group_axes=[0, 1, 2],
                             losses=[term("Reconstruction", weight=1.0), term("PourTransport", weight=1.0)])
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
