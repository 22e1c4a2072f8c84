"""The transport terms on a random part of the batch (``rows``): the same decode, row for row, on fewer rows."""

from __future__ import annotations

import pytest
import torch

from datamodules import WeakLabelDataModule
from weaklfd.errors import ConfigError
from weaklfd.losses import PourTransport, PressTransport, Step, Transport
from weaklfd.losses.transport import transported
from weaklfd.module import WeakLabelModule
from weaklfd.schema import IMAGE, TRAJECTORY


def term(name: str, **init_args) -> dict:
    return {"class_path": f"weaklfd.losses.{name}", "init_args": init_args}


def _batch(dataset_dir, task: str) -> dict:
    dm = WeakLabelDataModule(path=str(dataset_dir), task=task, copies=1)
    dm.setup("fit")
    return next(iter(dm.train_dataloader()))


def _step(module, batch) -> Step:
    torch.manual_seed(0)
    out = module.net(batch[IMAGE], batch[TRAJECTORY], torch.Generator().manual_seed(0))
    return Step(module.net, batch, out, "train", lambda name: module._noise(f"train_{name}", 0))


@pytest.fixture(scope="module")
def dabbing(dataset_dir):
    return _batch(dataset_dir, "dabbing")


def test_a_part_of_the_batch_is_the_full_decode_s_rows(dabbing):
    module = WeakLabelModule(losses=[term("Reconstruction"), term("Transport", swap_efforts="each", rows=3),
                                     term("PressTransport", weight=1.0, swap_efforts="each", rows=3)])
    step = _step(module, dabbing)
    full, part = transported(step, "each"), transported(step, "each", 3)
    rows = part["rows"]
    assert len(rows) == 3 and len(set(rows.tolist())) == 3 and rows.tolist() == sorted(rows.tolist())
    assert torch.equal(part["perm"], full["perm"][rows]) and torch.equal(part["donors"], full["donors"][rows])
    torch.testing.assert_close(part["decoded"], full["decoded"][rows])  # the decoder treats rows alone
    assert part["own_positions"].shape[0] == len(dabbing[TRAJECTORY])  # the targets index the whole batch
    loss, logs, _ = module._losses(dabbing, "train")
    assert [k for k in step.cache] == ["transported_each", "transported_each_3"]
    assert torch.isfinite(logs["train/transport"]) and float(logs["train/press_transport"]) > 0
    loss.backward()
    assert any(float(p.grad.abs().sum()) > 0 for p in module.net.decoder.parameters() if p.grad is not None)


def test_the_whole_batch_is_what_no_rows_decodes(dabbing):
    module = WeakLabelModule(losses=[term("Reconstruction"), term("Transport", rows=64)])
    step = _step(module, dabbing)
    whole, plain = transported(step, "none", 64), transported(step)
    assert torch.equal(whole["rows"], torch.arange(len(dabbing[TRAJECTORY])))
    assert torch.equal(whole["perm"], plain["perm"]) and torch.equal(whole["decoded"], plain["decoded"])
    plain_term = Transport()
    plain_term.setup(module.net)
    assert torch.equal(module.losses["transport"](step)[1]["transport"], plain_term(step)[1]["transport"])


def test_a_pour_on_part_of_the_batch_is_scored_and_trains_the_decoder(dataset_dir):
    batch = _batch(dataset_dir, "pouring")
    module = WeakLabelModule(task="pouring", group_sizes=[2, 2, 2], group_axes=[0, 1, 2], losses=[
        term("Reconstruction", weight=1.0), term("PourTransport", weight=1.0, swap_manner="each", manner_weight=1.0, rows=2)])
    loss, logs, _ = module._losses(batch, "train")
    assert torch.isfinite(logs["train/pour_transport"]) and torch.isfinite(logs["train/pour_manner"])
    loss.backward()
    assert any(float(p.grad.abs().sum()) > 0 for p in module.net.decoder.parameters() if p.grad is not None)


@pytest.mark.parametrize("make", [lambda: Transport(rows=0), lambda: PressTransport(rows=True),
                                  lambda: PourTransport(rows=2.5), lambda: Transport(rows="4")])
def test_bad_rows_are_one_config_error(make):
    with pytest.raises(ConfigError, match="rows must be a whole number >= 1 or null"):
        make()


def test_specs_name_rows_only_where_set():
    assert Transport(weight=2.0, rows=4).spec()["init_args"] == {"weight": 2.0, "swap_efforts": "none", "rows": 4}
    assert "rows" not in PressTransport().spec()["init_args"]
    assert PourTransport(rows=4).spec()["init_args"] == {"weight": 1.0, "rim_z": 0.8, "rows": 4}
    assert PourTransport(**PourTransport(rows=4).spec()["init_args"]).rows == 4
