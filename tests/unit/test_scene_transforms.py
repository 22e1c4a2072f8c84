"""The pan-rotation scene augmentation: the turned arm still dabs where the turned image shows it."""

import numpy as np
import pytest
import torch

from datamodules.datamodule import WeakLabelDataModule
from datamodules.demos import segment_landmarks
from datamodules.scene_transforms import PAN_CHANNEL, PanRotation, plane_rotation
from weaklfd.errors import DatasetError
from weaklfd.robot.metadata import arm_from_metadata, camera_from_metadata, load_metadata
from weaklfd.schema import DABBING, IMAGE, LANDMARKS, N_JOINTS, TRAJECTORY


@pytest.fixture(scope="module")
def setup(dataset_dir):
    dm = WeakLabelDataModule(str(dataset_dir), copies=1)
    dm.setup()
    meta = load_metadata(dataset_dir, "dabbing")
    span = float(dm.normalizer.maximum[PAN_CHANNEL] - dm.normalizer.minimum[PAN_CHANNEL])
    return dm, meta, PanRotation.from_metadata(meta, span, max_angle=0.1)


def test_plane_rotation_keeps_its_centre_and_turns_about_it():
    m = plane_rotation((1.0, 2.0), np.pi / 2)
    np.testing.assert_allclose(m @ [1.0, 2.0, 1.0], [1.0, 2.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(m @ [2.0, 2.0, 1.0], [1.0, 3.0, 1.0], atol=1e-12)  # +x turns to +y


def test_the_pan_axis_is_read_from_the_kinematics(setup):
    _, _, turn = setup
    np.testing.assert_allclose(turn.pan_axis_xy, (-0.05, -0.188), atol=1e-6)  # torso origin + pan joint origin


@pytest.mark.parametrize("angle", [-0.1, 0.07])
def test_turned_dab_lands_where_the_turned_image_puts_it(setup, angle):
    """FK of the turned joints, projected, against the homography applied to the original dab's pixel."""
    dm, meta, turn = setup
    camera, arm = camera_from_metadata(meta), arm_from_metadata(meta)
    ds = dm.train_set
    for k in range(4):
        _, traj, _ = turn.apply(ds.images[k], ds.trajectories[k], ds.landmarks[k], angle)
        before = arm.tool_position(dm.denormalize(ds.trajectories[k])[0].double())
        after = arm.tool_position(dm.denormalize(traj)[0].double())
        t = int(before[:, 2].argmin())  # the dab: the tool's lowest point, on the table
        uv, _ = camera.project(before[t])
        moved = turn.homography(angle) @ np.r_[uv.numpy(), 1.0]
        expected, _ = camera.project(after[t])
        assert np.linalg.norm(moved[:2] / moved[2] - expected.numpy()) < 0.5  # px
        assert not torch.allclose(before[t], after[t], atol=1e-3)  # it did move


def test_landmarks_follow_the_warped_image_and_efforts_stay(setup):
    dm, _, turn = setup
    ds = dm.train_set
    for k in range(4):
        image, traj, landmarks = turn.apply(ds.images[k], ds.trajectories[k], ds.landmarks[k], 0.1)
        assert image.dtype == torch.uint8 and image.shape == ds.images[k].shape
        resegmented = segment_landmarks(image.permute(1, 2, 0).numpy()[None], DABBING)[0]
        assert float((resegmented - landmarks).abs().max()) * 63.5 < 1.0  # px
        assert float((landmarks - ds.landmarks[k]).abs().max()) * 63.5 > 3.0
        torch.testing.assert_close(traj[:, 1:], ds.trajectories[k][:, 1:])  # only the pan channel moves
        assert torch.equal(traj[:, N_JOINTS:], ds.trajectories[k][:, N_JOINTS:])


def test_angle_zero_is_the_identity(setup):
    dm, _, turn = setup
    ds = dm.train_set
    image, traj, landmarks = turn.apply(ds.images[0], ds.trajectories[0], ds.landmarks[0], 0.0)
    assert torch.equal(image, ds.images[0]) and torch.equal(traj, ds.trajectories[0])
    torch.testing.assert_close(landmarks, ds.landmarks[0])


def test_datamodule_turns_only_augmented_copies_reproducibly(dataset_dir):
    plain = WeakLabelDataModule(str(dataset_dir), copies=3)
    turned = WeakLabelDataModule(str(dataset_dir), copies=3, pan_rotation=0.1)
    plain.setup(), turned.setup()
    first, again, clean = turned.train_set[1], turned.train_set[1], plain.train_set[1]
    assert torch.equal(first[IMAGE], again[IMAGE]) and torch.equal(first[TRAJECTORY], again[TRAJECTORY])
    assert not torch.equal(first[IMAGE], clean[IMAGE])
    assert not torch.equal(first[LANDMARKS], clean[LANDMARKS])
    # the trajectory augmentation draws first, from the same stream: the other channels are unchanged
    assert torch.equal(first[TRAJECTORY][:, 1:], clean[TRAJECTORY][:, 1:])
    for key in (IMAGE, TRAJECTORY, LANDMARKS):  # copy 0 is the recording; validation is never turned
        assert torch.equal(turned.train_set[0][key], plain.train_set[0][key])
        assert torch.equal(turned.val_set[0][key], plain.val_set[0][key])


@pytest.mark.parametrize("bad", [-0.1, 2.0, float("nan")])
def test_bad_pan_rotation_is_refused(dataset_dir, bad):
    with pytest.raises(ValueError, match="pan_rotation"):
        WeakLabelDataModule(str(dataset_dir), pan_rotation=bad)


def test_missing_camera_metadata_is_one_dataset_error(dataset_dir, tmp_path):
    import shutil

    copy = tmp_path / "data"
    shutil.copytree(dataset_dir, copy)
    (copy / "dabbing" / "robot.json").write_text("{not json")
    dm = WeakLabelDataModule(str(copy), copies=2, pan_rotation=0.1)
    with pytest.raises(DatasetError, match="robot.json"):
        dm.setup()


def test_why_efforts_stay_the_arm_torques_do_not_depend_on_the_pan():
    from weaklfd.robot.kinematics import PR2Arm

    arm = PR2Arm()
    q = torch.tensor([[-0.5, 0.3, -1.2, -1.0, 0.4, -0.8, 0.2], [-0.2, 0.6, -1.5, -0.7, 1.0, -0.4, -0.3]], dtype=torch.float64)
    turned = q.clone()
    turned[:, 0] += 0.1
    push = torch.tensor([[0.0, 0.0, -20.0]], dtype=torch.float64).expand(2, 3)  # a press on the table: vertical
    for torques in (arm.gravity_torques, arm.counterbalance_torques, lambda x: arm.contact_torques(x, push)):
        torch.testing.assert_close(torques(turned), torques(q), atol=1e-9, rtol=0)


def test_a_dataset_without_camera_metadata_is_told_how_to_go_on(dataset_dir, tmp_path):
    import shutil

    copy = tmp_path / "data"
    shutil.copytree(dataset_dir, copy)
    (copy / "dabbing" / "robot.json").unlink()
    WeakLabelDataModule(str(copy), copies=2).setup()  # without the augmentation it trains as before
    with pytest.raises(DatasetError, match=r"pass --data.pan_rotation 0"):
        WeakLabelDataModule(str(copy), copies=2, pan_rotation=0.1).setup()


def test_a_hub_dataset_without_camera_metadata_is_told_how_to_go_on(monkeypatch):
    import huggingface_hub

    def no_such_file(repo_id, filename, **kwargs):
        raise huggingface_hub.errors.EntryNotFoundError(f"{filename} is not in {repo_id}")

    monkeypatch.setattr(huggingface_hub, "hf_hub_download", no_such_file)
    dm = WeakLabelDataModule("someone/weak-label-lfd", copies=2, pan_rotation=0.1)
    with pytest.raises(DatasetError, match=r"camera: .*someone/weak-label-lfd.*pass --data.pan_rotation 0"):
        dm._scene_transform()


@pytest.mark.parametrize("task", ["pouring", "dabbing"])
def test_turned_demonstrations_keep_their_heuristic_classes(dataset_dir, task):
    """The heuristics judge a turned demonstration (cups/cube mapped by the table homography) as the recorded one.

    On the default build every pouring training demonstration keeps all three classes at -/+0.1 rad;
    dabbing keeps them but for 3 of 90 `lateral` classes at +0.1 (dabs within a pixel or so of the cube's u).
    """
    from datamodules.datamodule import load_local
    from weaklfd.metrics import HeuristicLabeler
    from weaklfd.metrics.heuristics import heuristic_geometry

    dm = WeakLabelDataModule(str(dataset_dir), task=task, copies=1)
    dm.setup()
    meta = load_metadata(dataset_dir, task)
    span = float(dm.normalizer.maximum[PAN_CHANNEL] - dm.normalizer.minimum[PAN_CHANNEL])
    turn = PanRotation.from_metadata(meta, span, max_angle=0.1)
    lo, hi = dm.normalizer.minimum[N_JOINTS:], dm.normalizer.maximum[N_JOINTS:]
    labeler = HeuristicLabeler(task, lo, hi, **heuristic_geometry(meta))
    object_px = load_local(str(dataset_dir), task, split="train").with_format("numpy")["object_px"]

    def judge(traj, px):
        return labeler(*(x[None].double() for x in dm.denormalize(traj)), px[None])

    ds, kept, moved = dm.train_set, [], 0
    for k in range(12):
        obj = torch.from_numpy(object_px[int(ds.demo_ids[k])]).double()
        before = judge(ds.trajectories[k], obj)
        for angle in (-0.1, 0.1):
            _, traj, _ = turn.apply(ds.images[k], ds.trajectories[k], ds.landmarks[k], angle)
            mapped = np.c_[obj.numpy(), np.ones(len(obj))] @ turn.homography(angle).T
            after = judge(traj, torch.from_numpy(mapped[:, :2] / mapped[:, 2:]))
            kept.append(bool(torch.equal(before, after)))
            moved += int(not torch.allclose(traj, ds.trajectories[k]))
    assert moved == 24  # every turn moved the arm
    assert sum(kept) >= 23, kept  # at most one class flips (dabbing: a dab at the cube's u)
