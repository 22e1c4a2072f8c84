"""GenerationAccuracyCallback: val/gen_acc/<label> every k epochs during fit."""

from __future__ import annotations

import csv

import pytest

from conftest import RECIPES, fit
from weaklfd.callbacks import GenerationAccuracyCallback


def test_accuracy_per_label_of_a_trained_model(smoke_ckpt, dataset_dir):
    from datamodules import WeakLabelDataModule
    from weaklfd.module import WeakLabelModule
    from weaklfd.pretrained import load_model

    net = load_model(smoke_ckpt).net
    module = WeakLabelModule()
    module.net = net  # the callback reads the trained network of the module it is given
    dm = WeakLabelDataModule(path=str(dataset_dir), task="dabbing")
    dm.setup("fit")
    acc = GenerationAccuracyCallback(num=4, scenes=2).accuracy(module, dm.val_set.images[:2])
    assert set(acc) == set(module.schema.labels)
    assert all(0.0 <= v <= 1.0 for v in acc.values())
    # two labels of one group split the trajectories between them: not both can be wrong everywhere and right
    again = GenerationAccuracyCallback(num=4, scenes=2).accuracy(module, dm.val_set.images[:2])
    assert again == acc  # fixed seeds: the same draws every time


def test_fit_logs_gen_acc_every_k_epochs(dataset_dir, tmp_path):
    extra = ["--trainer.callbacks+=weaklfd.callbacks.GenerationAccuracyCallback",
             "--trainer.callbacks.every_n_epochs=1", "--trainer.callbacks.num=2", "--trainer.callbacks.scenes=1"]
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path, *extra) == 0
    (metrics,) = tmp_path.glob("smoke/version_0/metrics.csv")
    rows = list(csv.DictReader(metrics.open()))
    logged = [r for r in rows if r.get("val/gen_acc/soft")]
    assert len(logged) == 2  # both epochs of the smoke recipe
    assert all(0.0 <= float(r["val/gen_acc"]) <= 1.0 for r in logged)


def test_bad_settings_raise():
    with pytest.raises(ValueError):
        GenerationAccuracyCallback(every_n_epochs=0)
