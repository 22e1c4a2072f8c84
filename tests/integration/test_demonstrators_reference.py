"""The demonstrators' reference a build writes (``<task>/agreement.json``) and how evaluation reads it."""

from __future__ import annotations

import json
import shutil

import pytest

from weaklfd.cli import main
from weaklfd.metrics.demonstrators import check_reference, load_reference
from weaklfd.schema import task_schema
from weaklfd.sim.reference import reference_agreement, reference_seed


@pytest.mark.parametrize("task, spatial", [("dabbing", 32), ("pouring", 0)])
def test_the_build_writes_the_reference_of_its_own_demonstrators(dataset_dir, task, spatial):
    file = dataset_dir / task / "agreement.json"
    reference = check_reference(json.loads(file.read_text()), task_schema(task), file)
    labels = task_schema(task).labels
    assert reference["rows"] == 10 * len(labels) and reference["per_label"] == 10
    assert reference["seed"] == reference_seed(0) != 0 and reference["variability"] == "realistic"
    assert len(reference["compositions"]) == 8 and len(reference["composition_spatial"]) == spatial
    assert sum(v["rows"] for v in reference["labels"].values()) == reference["rows"] * len(task_schema(task).groups)
    for part in ("labels", "compositions", "composition_spatial"):
        assert all(v["share"] is None or 0.0 <= v["share"] <= 1.0 for v in reference[part].values())
    efforts = json.loads((dataset_dir / task / "stats.json").read_text())["joint_efforts"]
    again = reference_agreement(task, efforts["min"], efforts["max"], 0, per_label=10)
    assert json.loads(json.dumps(again)) == reference  # the file is that simulation, judged with the build's ranges


def test_without_the_file_the_reference_is_the_dataset_s_own_rows(dataset_dir, tmp_path):
    copy = tmp_path / "lfd"
    shutil.copytree(dataset_dir, copy)
    (copy / "dabbing" / "agreement.json").unlink()
    reference = load_reference(copy, "dabbing")
    assert reference["source"] == "the dataset's own train and test rows"
    assert reference["rows"] == 150 and len(reference["composition_spatial"]) == 32


@pytest.mark.parametrize("text, message", [
    ("[1, 2]", "not a JSON object"),
    ('{"labels": {}, "compositions": {}}', "'labels' should hold left, right"),
    ("{not json", "not valid JSON"),
])
def test_a_damaged_reference_is_one_line_and_nothing_written(smoke_ckpt, dataset_dir, tmp_path, capsys, text, message):
    copy = tmp_path / "lfd"
    shutil.copytree(dataset_dir, copy)
    (copy / "dabbing" / "agreement.json").write_text(text)
    out = tmp_path / "eval"
    assert main(["evaluate", "--ckpt", str(smoke_ckpt), "--data", str(copy), "--out", str(out), "--num", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err.splitlines()[-1] and "Traceback" not in err and not out.exists()


def test_a_share_out_of_range_is_refused(dataset_dir):
    file = dataset_dir / "dabbing" / "agreement.json"
    reference = json.loads(file.read_text())
    reference["labels"]["hard"]["share"] = 1.5
    with pytest.raises(ValueError, match="labels 'hard': share should be a number from 0 to 1"):
        check_reference(reference, task_schema("dabbing"), file)
