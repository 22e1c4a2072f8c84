"""The demonstrators' reference a build writes (``<task>/agreement.json``) and how evaluation reads it."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from datamodules.datamodule import load_local

from weaklfd.cli import main
from weaklfd.metrics.demonstrators import check_reference, load_reference
from weaklfd.schema import SIM_PREFIX, task_schema
from weaklfd.sim.demonstrations import simulate_in_test_scenes
from weaklfd.sim.reference import reference_agreement, reference_seed, scene_reference_agreement, scene_reference_size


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
    in_scenes = reference.pop("test_scenes")
    assert json.loads(json.dumps(again)) == reference  # the file is that simulation, judged with the build's ranges
    again = scene_reference_agreement(task, efforts["min"], efforts["max"], 0, demos=100)
    assert json.loads(json.dumps(again)) == in_scenes  # and the same demonstrators in its test scenes


@pytest.mark.parametrize("task", ["dabbing", "pouring"])
def test_the_reference_in_the_test_scenes_holds_every_combination_alike_in_each(dataset_dir, task):
    schema = task_schema(task)
    rows = simulate_in_test_scenes(task, 0, per_cell=1)
    test = load_local(dataset_dir, task, split="test").with_format("numpy")[:]
    ids = sorted(set(test["scene_id"].tolist()))
    assert sorted(set(rows["scene_id"])) == ids  # the build's own held-out scenes
    truth = list(zip(rows["scene_id"], *(rows[SIM_PREFIX + "label_" + g.name] for g in schema.groups)))
    assert len(truth) == len(set(truth)) == schema.test_scenes * math.prod(len(g.labels) for g in schema.groups)
    np.testing.assert_allclose(np.stack(rows["object_px"])[::len(truth) // schema.test_scenes],
                               np.stack([test["object_px"][test["scene_id"].tolist().index(s)] for s in ids]),
                               atol=1e-4)  # the same objects where the test split has them
    reference = json.loads((dataset_dir / task / "agreement.json").read_text())["test_scenes"]
    assert reference["scenes"] == schema.test_scenes and reference["rows"] == scene_reference_size(schema, 100)
    assert scene_reference_size(schema, 100) % len(truth) == 0


def test_a_damaged_reference_in_the_test_scenes_is_refused(dataset_dir):
    file = dataset_dir / "dabbing" / "agreement.json"
    reference = json.loads(file.read_text())
    reference["test_scenes"]["compositions"].pop("hard long fast")
    with pytest.raises(ValueError, match=r"\(test_scenes\): 'compositions' should hold"):
        check_reference(reference, task_schema("dabbing"), file)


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
