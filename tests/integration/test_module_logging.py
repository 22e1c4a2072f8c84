"""The module's own epoch means log exactly what Lightning's per-step on_epoch logging logged."""

from __future__ import annotations

import csv

from conftest import RECIPES, fit


def _values(path):
    out = {}
    for row in csv.DictReader(path.open()):
        for key, value in row.items():
            if value != "":
                out.setdefault((row["epoch"], key), value)
    return out


def test_epoch_means_equal_lightnings(dataset_dir, tmp_path, monkeypatch):
    from weaklfd.module import WeakLabelModule

    extra = ["--trainer.limit_train_batches", "5"]
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path / "new", *extra) == 0

    def lightning_log(self, logs, batch_size):  # Lightning's own per-step on_epoch logging
        self.log_dict(logs, batch_size=batch_size, prog_bar=False, on_epoch=True, on_step=False)

    real_log_epoch = WeakLabelModule._log_epoch

    def terms_only(self, stage):  # the terms' epoch values (accuracy) as before; the step means from Lightning
        self._epoch_sums.clear()
        real_log_epoch(self, stage)

    monkeypatch.setattr(WeakLabelModule, "_accumulate", lightning_log)
    monkeypatch.setattr(WeakLabelModule, "_log_epoch", terms_only)
    assert fit(RECIPES / "smoke.yaml", dataset_dir, tmp_path / "old", *extra) == 0
    new = _values(next((tmp_path / "new").glob("smoke/version_0/metrics.csv")))
    old = _values(next((tmp_path / "old").glob("smoke/version_0/metrics.csv")))
    assert any(key == "train/loss" for _, key in new) and any(key == "val/loss" for _, key in new)
    assert new == old  # every logged value, as written
