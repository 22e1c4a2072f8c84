"""The bad-input corpus: every case is one stderr line `weaklfd: error: ...`, exit status 2, and
nothing left behind (no file or folder appears or disappears under the case's folder).

Each case builds its bad input in a fresh folder (a copy of the simulated dataset, a tampered
checkpoint, a raw recording, ...) and runs the CLI in-process, as ``weaklfd ...`` would.
"""

from __future__ import annotations

import json
import os
import shutil
from contextlib import ExitStack
from pathlib import Path

import cv2
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import torch

from conftest import RECIPES
from weaklfd.cli import main

TRAIN = Path("dabbing") / "train-00000-of-00001.parquet"
MARKER = "payload-ran"


class Evil:
    """A pickle that creates a file when unpickled (what a hostile .ckpt does)."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


class Ctx:
    """What a case may use: its folder, the built dataset, a trained checkpoint, a scene image."""

    def __init__(self, tmp: Path, dataset_dir: Path, ckpt: Path, stack: ExitStack):
        self.tmp, self.dataset_dir, self.ckpt, self.stack = tmp, dataset_dir, ckpt, stack

    def data(self) -> Path:
        out = self.tmp / "data"
        if not out.exists():
            shutil.copytree(self.dataset_dir, out)
        return out

    def edit_train(self, edit) -> Path:
        """The copied dataset with its dabbing train parquet rewritten by ``edit(table) -> table``."""
        root = self.data()
        table = pq.read_table(root / TRAIN)
        pq.write_table(edit(table), root / TRAIN)
        return root

    def edit_stats(self, edit) -> Path:
        root = self.data()
        path = root / "dabbing" / "stats.json"
        stats = json.loads(path.read_text())
        edit(stats)
        path.write_text(json.dumps(stats))  # NaN is written as NaN, as json allows
        return root

    def scene(self) -> Path:
        path = self.tmp / "scene.png"
        if not path.exists():
            rng = np.random.default_rng(0)
            cv2.imwrite(str(path), rng.integers(0, 256, (128, 128, 3), dtype=np.uint8))
        return path

    def tampered_ckpt(self, edit) -> Path:
        ckpt = torch.load(self.ckpt, map_location="cpu", weights_only=True)
        edit(ckpt)
        path = self.tmp / "tampered.ckpt"
        torch.save(ckpt, path)
        return path

    def evil_ckpt(self) -> Path:
        path = self.tmp / "evil.ckpt"
        torch.save({"state_dict": {}, "hyper_parameters": {"task": "dabbing"}, "x": Evil(self.tmp / MARKER)}, path)
        return path

    def truncated_ckpt(self) -> Path:
        path = self.tmp / "truncated.ckpt"
        path.write_bytes(self.ckpt.read_bytes()[:5000])
        return path

    def generate(self, *extra: str, ckpt: Path | None = None, image: Path | None = None, spec: str = "press hard") -> list[str]:
        args = ["generate", "--ckpt", str(ckpt or self.ckpt), "--image", str(image or self.scene()), "--spec", spec]
        return args + ["--out", str(self.tmp / "gen"), *extra]

    def fit(self, *extra: str, data: Path | None = None, version: int | None = None) -> list[str]:
        args = ["fit", "--config", str(RECIPES / "smoke.yaml"), "--data.path", str(data or self.dataset_dir),
                "--trainer.default_root_dir", str(self.tmp / "root"),
                "--trainer.logger.init_args.save_dir", str(self.tmp / "runs")]
        if version is not None:
            args += ["--trainer.logger.init_args.version", str(version)]
        return args + list(extra)

    def raw(self, edit=None) -> Path:
        """A raw recordings folder with one good demonstration, then ``edit(demo_folder)``."""
        demo = self.tmp / "raw" / "demo_a"
        demo.mkdir(parents=True)
        rng = np.random.default_rng(1)
        image = np.full((128, 128, 3), 200, np.uint8)
        image[50:70, 50:70] = (0, 0, 220)  # a red cube (BGR)
        cv2.imwrite(str(demo / "frame.png"), image)
        traj = np.cumsum(rng.normal(size=(100, 14)) * 0.01, axis=0)
        header = ",".join(f"j{i}" for i in range(14))
        from datamodules.importer import CSV_HEADER

        header = ",".join(CSV_HEADER)
        np.savetxt(demo / "trajectory.csv", traj, delimiter=",", header=header, comments="", fmt="%.6g")
        (demo / "label.txt").write_text("soft\n")
        if edit is not None:
            edit(demo)
        return self.tmp / "raw"


def _replace_column(table: pa.Table, name: str, values) -> pa.Table:
    return table.set_column(table.schema.get_field_index(name), name, values)


def _nan_joints(table: pa.Table) -> pa.Table:
    rows = table.column("joint_positions").to_pylist()
    rows[3][10][2] = float("nan")
    return _replace_column(table, "joint_positions", pa.array(rows, type=table.schema.field("joint_positions").type))


def _inf_efforts(table: pa.Table) -> pa.Table:
    rows = table.column("joint_efforts").to_pylist()
    rows[0][0][0] = float("inf")
    return _replace_column(table, "joint_efforts", pa.array(rows, type=table.schema.field("joint_efforts").type))


def _drift_length(table: pa.Table) -> pa.Table:  # an int column stored as strings
    return _replace_column(table, "length", pa.array([str(v) for v in table.column("length").to_pylist()]))


def _drift_joints(table: pa.Table) -> pa.Table:  # Array2D float32 stored as plain float64 lists
    rows = table.column("joint_positions").to_pylist()
    return _replace_column(table, "joint_positions", pa.array(rows, type=pa.list_(pa.list_(pa.float64()))))


def _corrupt_png(table: pa.Table) -> pa.Table:
    images = table.column("image").to_pylist()
    body = bytearray(images[2]["bytes"])
    rng = np.random.default_rng(0)
    body[100:400] = rng.integers(0, 256, 300, dtype=np.uint8).tobytes()  # inside the IDAT data, header intact
    images[2]["bytes"] = bytes(body)
    return _replace_column(table, "image", pa.array(images, type=table.schema.field("image").type))


def _stats(key, value):
    def edit(stats):
        stats["joint_positions"][key][0] = value
    return edit


def _show(ctx: Ctx, *extra: str, data: Path | None = None) -> list[str]:
    return ["data", "show", str(data or ctx.data()), "--task", "dabbing", "--out", str(ctx.tmp / "demo.png"), *extra]


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _locked(ctx: Ctx) -> list[str]:
    from weaklfd.run_folder import run_folder_lock

    folder = ctx.tmp / "runs" / "smoke" / "version_0"
    folder.mkdir(parents=True)
    (folder / "metrics.csv").write_text("epoch,step\n")  # a run in progress
    ctx.stack.enter_context(run_folder_lock(folder))
    return ctx.fit(version=0)


def _corrupt_last(ctx: Ctx) -> list[str]:
    folder = ctx.tmp / "runs" / "smoke" / "version_0" / "checkpoints"
    folder.mkdir(parents=True)
    (folder / "last.ckpt").write_bytes(ctx.ckpt.read_bytes()[:3000])
    return ctx.fit("--ckpt_path", "last", version=0)


def _png_target_is_folder(ctx: Ctx) -> list[str]:
    (ctx.tmp / "gen" / "trajectories.png").mkdir(parents=True)
    return ctx.generate()


CASES = {
    # data build
    "build-seed-negative": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--seed", "-1"], "seed must be"),
    "build-seed-text": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--seed", "x"], "not an integer"),
    "build-seed-huge": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--seed", str(2**40)], "seed must be"),
    "build-out-is-a-file": (lambda c: ["data", "build", "--out", str(_write(c.tmp / "o", b"x")), "--overwrite"], "not a folder"),
    "build-out-not-a-dataset": (
        lambda c: (c.tmp / "o").mkdir() or (c.tmp / "o" / "notes.txt").write_text("mine")
        and ["data", "build", "--out", str(c.tmp / "o"), "--overwrite"], "not a dataset folder"),
    "build-exists": (lambda c: ["data", "build", "--out", str(c.data())], "pass --overwrite"),
    "build-unknown-task": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--task", "wiping"], "invalid choice"),
    # data show
    "show-missing-folder": (lambda c: _show(c, data=c.tmp / "nothing"), "no such dataset folder"),
    "show-png-body-corrupt": (lambda c: _show(c, data=c.edit_train(_corrupt_png)), "not a readable image"),
    "show-nan-joints": (lambda c: _show(c, data=c.edit_train(_nan_joints)), "NaN or inf"),
    "show-inf-efforts": (lambda c: _show(c, data=c.edit_train(_inf_efforts)), "NaN or inf"),
    "show-schema-drift-length": (lambda c: _show(c, data=c.edit_train(_drift_length)), "column 'length' is stored as string"),
    "show-schema-drift-joints": (lambda c: _show(c, data=c.edit_train(_drift_joints)), "column 'joint_positions' is stored as"),
    "show-dropped-column": (lambda c: _show(c, data=c.edit_train(lambda t: t.drop_columns(["scene_id"]))), "missing column 'scene_id'"),
    "show-stats-string": (lambda c: _show(c, data=c.edit_stats(_stats("mean", "abcdefg"))), "holds 'abcdefg'"),
    "show-stats-nan": (lambda c: _show(c, data=c.edit_stats(_stats("min", float("nan")))), "expected finite numbers"),
    "show-stats-short": (lambda c: _show(c, data=c.edit_stats(lambda s: s["joint_efforts"]["std"].pop())), "6 values"),
    "show-stats-not-json": (
        lambda c: _show(c, data=c.data()) if (c.data() / "dabbing" / "stats.json").write_text("{oops") else [], "not valid JSON"),
    "show-no-card": (lambda c: (c.data() / "README.md").unlink() or _show(c), "README.md: missing"),
    "show-extra-parquet": (
        lambda c: shutil.copy(c.data() / TRAIN, c.data() / "dabbing" / "stray.parquet") and _show(c), "unexpected parquet file"),
    "show-index-out-of-range": (lambda c: _show(c, "--index", "100000"), "out of range"),
    "show-unknown-split": (lambda c: _show(c, "--split", "validation"), "no split 'validation'"),
    "show-out-folder-missing": (lambda c: _show(c, "--out", str(c.tmp / "no" / "such" / "demo.png")), "demo.png"),
    # data import
    "import-missing-raw": (lambda c: ["data", "import", str(c.tmp / "raw"), "--task", "dabbing", "--out", str(c.tmp / "o")], "no such folder"),
    "import-jpeg-as-png": (
        lambda c: ["data", "import", str(c.raw(lambda d: cv2.imwrite(str(d / "x.jpg"), cv2.imread(str(d / "frame.png")))
                                               and os.replace(d / "x.jpg", d / "frame.png"))),
                   "--task", "dabbing", "--out", str(c.tmp / "o")], "is a JPEG file"),
    "import-csv-bad-bytes": (
        lambda c: ["data", "import", str(c.raw(lambda d: _write(d / "trajectory.csv", b"\xff\xfe\x00bad\x81\n"))),
                   "--task", "dabbing", "--out", str(c.tmp / "o")], "trajectory.csv: not UTF-8"),
    "import-label-bad-bytes": (
        lambda c: ["data", "import", str(c.raw(lambda d: _write(d / "label.txt", b"\xff\xfesoft"))),
                   "--task", "dabbing", "--out", str(c.tmp / "o")], "label.txt: not UTF-8"),
    "import-unknown-label": (
        lambda c: ["data", "import", str(c.raw(lambda d: (d / "label.txt").write_text("sideways"))),
                   "--task", "dabbing", "--out", str(c.tmp / "o")], "label.txt"),
    "import-nan-in-csv": (
        lambda c: ["data", "import", str(c.raw(lambda d: (d / "trajectory.csv").write_text(
            (d / "trajectory.csv").read_text().replace("\n", "\nnan," + ",".join(["0"] * 13) + "\n", 1)))),
                   "--task", "dabbing", "--out", str(c.tmp / "o")], "NaN or inf"),
    "import-no-trajectory": (
        lambda c: ["data", "import", str(c.raw(lambda d: (d / "trajectory.csv").unlink())),
                   "--task", "dabbing", "--out", str(c.tmp / "o")], "no trajectory.csv or trajectory.npz"),
    # data push: validated before any network use
    "push-invalid-folder": (lambda c: ["data", "push", str(c.edit_train(_nan_joints)), "--repo-id", "me/x"], "NaN or inf"),
    # generate
    "generate-num-zero": (lambda c: c.generate("--num", "0"), "--num must be between 1 and 1000"),
    "generate-num-negative": (lambda c: c.generate("--num", "-3"), "--num must be between 1 and 1000"),
    "generate-num-huge": (lambda c: c.generate("--num", "100000000"), "--num must be between 1 and 1000"),
    "generate-rate-zero": (lambda c: c.generate("--rate-hz", "0"), "--rate-hz must be a positive number"),
    "generate-rate-nan": (lambda c: c.generate("--rate-hz", "nan"), "--rate-hz must be a positive number"),
    "generate-rate-negative": (lambda c: c.generate("--rate-hz", "-10"), "--rate-hz must be a positive number"),
    "generate-sampler-unknown": (lambda c: c.generate("--sampler", "magic"), "--sampler must be one of paper, conditional, product, mixture"),
    "generate-spread-negative": (lambda c: c.generate("--spread", "-0.5"), "--spread must be a finite number >= 0"),
    "generate-spread-word": (lambda c: c.generate("--spread", "wide"), "--spread must be a number >= 0"),
    "generate-emphasis-negative": (lambda c: c.generate("--emphasis", "-2"), "--emphasis must be a finite number >= 0"),
    "generate-seed-negative": (lambda c: c.generate("--seed", "-1"), "seed must be"),
    "generate-image-missing": (lambda c: c.generate(image=c.tmp / "none.png"), "does not exist"),
    "generate-image-not-an-image": (lambda c: c.generate(image=_write(c.tmp / "s.png", b"hello")), "not an image"),
    "generate-image-wrong-size": (
        lambda c: c.generate(image=c.tmp / "big.png") if cv2.imwrite(str(c.tmp / "big.png"), np.zeros((64, 96, 3), np.uint8)) else [],
        "is 96x64, expected 128x128"),
    "generate-spec-unknown-word": (lambda c: c.generate(spec="press hard and wiggle"), "unknown word 'wiggle'"),
    "generate-spec-two-labels": (lambda c: c.generate(spec="hard and soft"), "both force labels"),
    "generate-spec-hardly": (lambda c: c.generate(spec="press hardly"), "'hardly' is ambiguous"),
    "generate-ckpt-missing": (lambda c: c.generate(ckpt=c.tmp / "none.ckpt"), "does not exist"),
    "generate-ckpt-corrupt": (lambda c: c.generate(ckpt=_write(c.tmp / "c.ckpt", b"not a checkpoint" * 10)), "corrupt"),
    "generate-ckpt-truncated": (lambda c: c.generate(ckpt=c.truncated_ckpt()), "corrupt"),
    "generate-ckpt-pickle-payload": (lambda c: c.generate(ckpt=c.evil_ckpt()), "corrupt or not a PyTorch checkpoint"),
    "generate-ckpt-hparam-type": (
        lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k["hyper_parameters"]["network"].update(latent_dim="eight"))), "latent_dim must be an integer"),
    "generate-ckpt-unknown-hparam": (
        lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k["hyper_parameters"].update(colour=3))), "unknown hyper-parameter 'colour'"),
    "generate-ckpt-foreign": (lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k.pop("hyper_parameters"))), "not a weaklfd model"),
    "generate-out-is-a-file": (lambda c: c.generate() if _write(c.tmp / "gen", b"x") else [], "not a folder"),
    "generate-picture-cannot-be-written": (_png_target_is_folder, "cannot write the outputs"),
    # fit, validate, test
    "fit-nan-joints": (lambda c: c.fit(data=c.edit_train(_nan_joints)), "NaN or inf"),
    "fit-stats-nan": (lambda c: c.fit(data=c.edit_stats(_stats("max", float("nan")))), "expected finite numbers"),
    "fit-schema-drift": (lambda c: c.fit(data=c.edit_train(_drift_length)), "stored as string"),
    "fit-dropped-column": (lambda c: c.fit(data=c.edit_train(lambda t: t.drop_columns(["object_px"]))), "missing column 'object_px'"),
    "fit-png-body-corrupt": (lambda c: c.fit(data=c.edit_train(_corrupt_png)), "not a readable image"),
    "fit-ckpt-last-corrupt": (_corrupt_last, "corrupt"),
    "fit-ckpt-truncated": (lambda c: c.fit("--ckpt_path", str(c.truncated_ckpt())), "corrupt"),
    "fit-ckpt-pickle-payload": (lambda c: c.fit("--ckpt_path", str(c.evil_ckpt())), "corrupt or not a PyTorch checkpoint"),
    "fit-ckpt-hparam-type": (
        lambda c: c.fit("--ckpt_path", str(c.tampered_ckpt(lambda k: k["hyper_parameters"]["network"].update(latent_dim="eight")))),
        "hyper-parameters do not fit the model"),
    "fit-run-folder-in-use": (_locked, "is in use by another process"),
    "fit-bad-trainer-value": (lambda c: c.fit("--trainer.max_epochs", "many"), "max_epochs"),
    "fit-pan-rotation-negative": (lambda c: c.fit("--data.pan_rotation", "-0.1"), "pan_rotation must be in [0, pi/2)"),
    "fit-missing-config": (lambda c: ["fit", "--config", str(c.tmp / "none.yaml")], "none.yaml"),
    "fit-hub-id-not-a-folder": (lambda c: c.fit(data=Path("nobody-here/no-such-dataset")), "no local folder of that name"),
    "test-ckpt-other-task": (
        lambda c: ["test", "--config", str(RECIPES / "smoke.yaml"), "--data.path", str(c.dataset_dir), "--data.task", "pouring",
                   "--trainer.logger.init_args.save_dir", str(c.tmp / "runs"), "--ckpt_path", str(c.ckpt)],
        "dabbing model, not pouring"),
    # the top level
    "unknown-verb": (lambda c: ["wipe"], "invalid choice: 'wipe'"),
}


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def test_the_corpus_is_large_enough():
    assert len(CASES) >= 40


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_is_one_line_exit_2_and_leaves_nothing(name, tmp_path, dataset_dir, smoke_ckpt, capfd, monkeypatch):
    build, needle = CASES[name]
    case = tmp_path / "case"
    case.mkdir()
    monkeypatch.chdir(case)  # anything written to the working folder would show too
    with ExitStack() as stack:
        argv = build(Ctx(case, dataset_dir, smoke_ckpt, stack))
        before = _tree(case)
        capfd.readouterr()
        code = main([str(a) for a in argv])
        err = capfd.readouterr().err.strip().splitlines()  # the file descriptor: logging's lines count too
        after = _tree(case)  # while the case's own holds (a lock) are still in place
    assert code == 2, (code, err)
    assert len(err) == 1 and err[0].startswith("weaklfd: error: "), err
    assert needle in err[0], err[0]
    assert "Traceback" not in err[0]
    assert after == before, sorted(after ^ before)
    assert not (case / MARKER).exists()  # no pickled code ran
