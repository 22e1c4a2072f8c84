import copy
import json
from pathlib import Path

import datasets
import numpy as np
import pytest
import torch

from datamodules.datamodule import WeakLabelDataModule, is_hub_id
from datamodules.demos import split_by_demo
from datamodules.normalization import ChannelNormalizer
from weaklfd.errors import DatasetError
from weaklfd.schema import DABBING, DEMO_ID, IMAGE, LABELS, LANDMARKS, LENGTH, SIM_PREFIX, T_STEPS, TRAJECTORY

PER_LABEL, N_TEST = 2, 10
N_TRAIN = PER_LABEL * len(DABBING.labels)  # 20
README = """---
configs:
- config_name: dabbing
  default: true
  data_files:
  - split: train
    path: dabbing/train-*.parquet
  - split: test
    path: dabbing/test-*.parquet
---
# fake weak-label-lfd
"""


def fake_rows(n: int, seed: int, steps: int = T_STEPS) -> dict[str, list]:
    """n demonstrations of dabbing, label i % 10, padded with each channel's last value."""
    rng = np.random.default_rng(seed)
    cols: dict[str, list] = {c: [] for c in DABBING.features()}
    for i in range(n):
        label = DABBING.labels[i % len(DABBING.labels)]
        length = int(rng.integers(steps // 2, steps + 1))
        traj = np.cumsum(rng.normal(size=(steps, 14)), axis=0).astype(np.float32)  # (T, 14)
        traj[length:] = traj[length - 1]
        cols["demo_id"].append(seed * 1000 + i)
        cols["scene_id"].append(i)
        cols["image"].append(rng.integers(0, 256, (128, 128, 3), dtype=np.uint8))
        cols["joint_positions"].append(traj[:, :7])
        cols["joint_efforts"].append(10 * traj[:, 7:])
        cols["length"].append(length)
        cols["group"].append(DABBING.group_index(DABBING.group_of(label).name))
        cols["label"].append(DABBING.labels.index(label))
        cols["object_px"].append(np.zeros((1, 2), np.float32))
        cols[SIM_PREFIX + "object_xyz"].append(np.zeros((1, 3), np.float32))
        for factor in DABBING.factors:
            cols[SIM_PREFIX + factor.name].append(0.0)
        for group in DABBING.groups:
            cols[SIM_PREFIX + "label_" + group.name].append(0)
    return cols


def write_folder(root: Path, train: dict, test: dict, features: datasets.Features, drop: tuple[str, ...] = ()) -> Path:
    (root / "dabbing").mkdir(parents=True)
    for split, cols in (("train", train), ("test", test)):
        ds = datasets.Dataset.from_dict(cols, features=features).remove_columns(list(drop))
        ds.to_parquet(str(root / "dabbing" / f"{split}-00000-of-00001.parquet"))
    stats = {}
    for column in ("joint_positions", "joint_efforts"):
        x = np.stack(train[column]).reshape(-1, 7)  # (N * T, 7)
        stats[column] = {k: getattr(x, k)(axis=0).tolist() for k in ("min", "max", "mean", "std")}
    (root / "dabbing" / "stats.json").write_text(json.dumps(stats))
    (root / "README.md").write_text(README)
    return root


@pytest.fixture(scope="module", autouse=True)
def offline(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HF_DATASETS_OFFLINE", "1")
        mp.setenv("HF_HUB_OFFLINE", "1")
        mp.setattr(datasets.config, "HF_HUB_OFFLINE", True)
        mp.setattr(datasets.config, "HF_DATASETS_CACHE", tmp_path_factory.mktemp("hf_cache"))
        yield


@pytest.fixture(scope="module")
def raw():
    return fake_rows(N_TRAIN, seed=1), fake_rows(N_TEST, seed=2)


@pytest.fixture(scope="module")
def folder(tmp_path_factory, raw):
    return write_folder(tmp_path_factory.mktemp("data") / "weak-label-lfd", *raw, DABBING.features())


@pytest.fixture(scope="module")
def dm(folder):
    module = WeakLabelDataModule(path=str(folder), task="dabbing", batch_size=4, copies=3)
    module.prepare_data()
    module.setup("fit")
    return module


def flat_labels(targets: torch.Tensor) -> list[str]:
    """(N, G) per-group targets -> the one label word of each row."""
    words = []
    for row in targets.tolist():
        (g,) = [j for j, t in enumerate(row) if t >= 0]
        words.append(DABBING.groups[g].labels[row[g]])
    return words


def test_fake_folder_loads_offline(folder):
    splits = datasets.load_dataset(str(folder), "dabbing")
    assert splits["train"].num_rows == N_TRAIN and splits["test"].num_rows == N_TEST
    assert splits["train"].features == DABBING.features()


def test_schema_properties(dm):
    assert dm.schema is DABBING
    assert dm.num_groups == 5
    assert dm.group_sizes == [2, 2, 2, 2, 2]
    assert dm.group_axes == [0, 1, 2, 3, 4]
    assert dm.trajectory_shape == (240, 14)
    pouring = WeakLabelDataModule(path="unused", task="pouring")
    assert pouring.group_axes == [0, 1, 2] and pouring.num_groups == 3


def test_normalisation_range_and_round_trip(dm, raw):
    train, _ = raw
    positions, efforts = (torch.from_numpy(np.stack(train[c])) for c in ("joint_positions", "joint_efforts"))
    traj = dm.normalize(positions, efforts)  # (N, T, 14)
    assert traj.shape == (N_TRAIN, T_STEPS, 14)
    assert traj.min() >= -1 - 1e-5 and traj.max() <= 1 + 1e-5
    per_channel = traj.reshape(-1, 14)
    assert torch.allclose(per_channel.min(0).values, -torch.ones(14), atol=1e-5)
    assert torch.allclose(per_channel.max(0).values, torch.ones(14), atol=1e-5)
    pos_back, eff_back = dm.denormalize(traj)
    assert torch.allclose(pos_back, positions, atol=1e-4) and torch.allclose(eff_back, efforts, atol=1e-3)


def test_normalizer_state_dict_and_constant_channel():
    norm = ChannelNormalizer([0.0] * 13 + [2.0], [1.0] * 13 + [2.0])
    again = ChannelNormalizer.from_state_dict(json.loads(json.dumps(norm.state_dict())))
    x = torch.full((5, 7), 2.0)
    out = again.normalize(x, x)
    assert torch.all(out[:, -1] == 0) and torch.all(out[:, :7] == 3.0)  # 2 (2 - 0) / 1 - 1
    assert torch.allclose(torch.cat(again.denormalize(out), -1), torch.cat([x, x], -1))
    with pytest.raises(ValueError):
        ChannelNormalizer([0.0] * 7, [1.0] * 7)


def test_split_is_by_demonstration_and_stratified(dm):
    train_ids = set(dm.train_set.demo_ids.tolist())
    val_ids = set(dm.val_set.demo_ids.tolist())
    assert not train_ids & val_ids
    assert len(train_ids | val_ids) == N_TRAIN
    assert sorted(flat_labels(dm.val_set.labels)) == sorted(DABBING.labels)  # 1 of 2 per label
    assert len(dm.train_set) == len(train_ids) * 3
    assert len(dm.val_set) == len(val_ids) == 10
    assert len(dm.test_set) == N_TEST


def test_split_by_demo_counts_and_seed():
    labels = torch.arange(3).repeat_interleave(torch.tensor([10, 20, 1]))
    train, val = split_by_demo(labels, 0.1, seed=0)
    assert torch.bincount(labels[val], minlength=3).tolist() == [1, 2, 0]
    assert sorted(train.tolist() + val.tolist()) == list(range(31))
    assert torch.equal(split_by_demo(labels, 0.1, seed=0)[1], val)
    assert not torch.equal(split_by_demo(labels, 0.1, seed=1)[1], val)
    assert len(split_by_demo(labels, 0.0, seed=0)[1]) == 0
    with pytest.raises(ValueError):
        split_by_demo(labels, 1.0, seed=0)


def test_label_targets_one_group_within_range(dm):
    for dataset in (dm.train_set, dm.val_set, dm.test_set):
        targets = dataset.labels  # (N, G)
        assert ((targets >= 0).sum(1) == 1).all()
        assert (targets < torch.tensor(dm.group_sizes)).all() and (targets >= -1).all()


def test_batch_keys_dtypes_shapes(dm):
    for loader in (dm.train_dataloader(), dm.val_dataloader(), dm.test_dataloader()):
        batch = next(iter(loader))
        assert set(batch) == {IMAGE, TRAJECTORY, LABELS, LENGTH, DEMO_ID, LANDMARKS}
        assert batch[IMAGE].dtype == torch.float32 and batch[IMAGE].shape == (4, 3, 128, 128)
        assert 0 <= batch[IMAGE].min() and batch[IMAGE].max() <= 1
        assert batch[TRAJECTORY].dtype == torch.float32 and batch[TRAJECTORY].shape == (4, 240, 14)
        assert batch[LABELS].dtype == torch.long and batch[LABELS].shape == (4, 5)
        assert batch[LENGTH].dtype == torch.long and batch[LENGTH].shape == (4,)
        assert batch[DEMO_ID].dtype == torch.long and batch[DEMO_ID].shape == (4,)
        assert batch[LANDMARKS].shape == (4, 1, 2)  # dabbing: the cube, segmented, in [-1, 1]
        assert torch.isfinite(batch[LANDMARKS]).all() and batch[LANDMARKS].abs().max() <= 1


def test_image_matches_source(dm, raw):
    row = raw[0]["demo_id"].index(int(dm.train_set.demo_ids[0]))
    expected = torch.from_numpy(raw[0]["image"][row]).permute(2, 0, 1).float() / 255
    assert torch.equal(dm.train_set[0][IMAGE], expected)


def test_copies_clean_first_augmented_and_fixed(dm, folder):
    ds = dm.train_set
    clean = ds.trajectories[0]
    assert torch.equal(ds[0][TRAJECTORY], clean) and ds[0][LENGTH] == ds.lengths[0]
    for i in (1, 2):
        assert not torch.equal(ds[i][TRAJECTORY], clean)
        assert torch.equal(ds[i][TRAJECTORY], ds[i][TRAJECTORY])  # same copy every epoch
        assert ds[i][DEMO_ID] == ds[0][DEMO_ID]
    other = WeakLabelDataModule(path=str(folder), batch_size=4, copies=3)
    other.setup("fit")
    assert torch.equal(other.train_set[2][TRAJECTORY], ds[2][TRAJECTORY])
    assert torch.equal(next(iter(other.train_dataloader()))[DEMO_ID], next(iter(dm.train_dataloader()))[DEMO_ID])
    for i in range(len(dm.val_set)):
        assert torch.equal(dm.val_set[i][TRAJECTORY], dm.val_set.trajectories[i])


def test_an_augmented_copy_is_made_once_and_kept(dm):
    ds = copy.copy(dm.train_set)
    ds._made, calls = {}, []
    made = ds.transform
    ds.transform = lambda traj, length, generator: calls.append(1) or made(traj, length, generator)
    first = ds[1]
    again = ds[1]
    assert len(calls) == 1 and set(ds._made) == {1}  # the second access reads the kept copy
    for key in (IMAGE, TRAJECTORY, LENGTH, LANDMARKS):
        assert torch.equal(first[key], again[key]) or torch.equal(first[key].isnan(), again[key].isnan())
    fresh = copy.copy(dm.train_set)
    fresh._made = {}
    assert torch.equal(fresh[1][TRAJECTORY], first[TRAJECTORY])  # what a fresh dataset makes of that sample
    ds[0]
    assert set(ds._made) == {1}  # the clean copy is not kept: it is the recorded one


def test_prepare_data_builds_missing_local_folder(tmp_path, monkeypatch):
    import datamodules.datamodule as dm

    calls = []
    monkeypatch.setattr(dm, "build_dataset", lambda out_dir, seed=0, tasks=("dabbing", "pouring"): calls.append((Path(out_dir), seed)))
    WeakLabelDataModule(path=str(tmp_path / "new"), build_seed=7).prepare_data()
    assert calls == [(tmp_path / "new", 7)]
    WeakLabelDataModule(path="someone/weak-label-lfd").prepare_data()  # hub id: no build
    assert len(calls) == 1
    assert is_hub_id("someone/weak-label-lfd") and not is_hub_id("weak-label-lfd")
    assert not is_hub_id(str(tmp_path / "new")) and not is_hub_id("./someone/weak-label-lfd")


def test_rebuilt_folder_of_same_name_is_not_served_from_cache(tmp_path, dm):
    other = write_folder(tmp_path / "weak-label-lfd", fake_rows(N_TRAIN, seed=3), fake_rows(N_TEST, seed=4), DABBING.features())
    module = WeakLabelDataModule(path=str(other), copies=1)
    module.setup("fit")
    ids = set(module.train_set.demo_ids.tolist()) | set(module.val_set.demo_ids.tolist())
    assert ids == {3000 + i for i in range(N_TRAIN)}  # not the module fixture's 1000.. ids


def test_missing_column_raises(tmp_path, raw):
    root = write_folder(tmp_path / "d", *raw, DABBING.features(), drop=("joint_efforts",))
    with pytest.raises(DatasetError, match="train-00000-of-00001.parquet: missing column 'joint_efforts'"):
        WeakLabelDataModule(path=str(root)).setup("fit")


def test_wrong_trajectory_shape_raises(tmp_path):
    features = DABBING.features()
    for column in ("joint_positions", "joint_efforts"):
        features[column] = datasets.Array2D(shape=(200, 7), dtype="float32")
    rows = fake_rows(N_TRAIN, seed=1, steps=200), fake_rows(N_TEST, seed=2, steps=200)
    root = write_folder(tmp_path / "d", *rows, features)
    with pytest.raises(DatasetError, match=r"row 0 \(demo_id 1000\): joint_positions has shape 200x7, expected 240x7"):
        WeakLabelDataModule(path=str(root)).setup("fit")
