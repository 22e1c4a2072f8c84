"""The bad-input corpus: every case is one stderr line `weaklfd: error: ...`, exit status 2, and
nothing left behind (no file or folder appears or disappears under the case's folder).

Each case builds its bad input in a fresh folder (a copy of the simulated dataset, a tampered
checkpoint, a raw recording, ...) and runs the CLI in-process, as ``weaklfd ...`` would.
"""

from __future__ import annotations

import errno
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

    def export(self) -> Path:
        """A float32 export of the smoke checkpoint, made by the library (not part of the case)."""
        from weaklfd.pretrained import export_checkpoint

        out = self.tmp / "export"
        if not out.exists():
            export_checkpoint(self.ckpt, out)
        return out

    def edit_export(self, edit) -> Path:
        """The export with its config.json rewritten by ``edit(config) -> config`` (json.dumps, NaN allowed)."""
        path = self.export() / "config.json"
        path.write_text(json.dumps(edit(json.loads(path.read_text()))))
        return self.export()

    def edit_robot(self, edit, task: str = "dabbing") -> Path:
        root = self.data()
        path = root / task / "robot.json"
        meta = json.loads(path.read_text())
        edit(meta)
        path.write_text(json.dumps(meta))
        return root

    def edit_card(self, edit) -> Path:
        root = self.data()
        path = root / "README.md"
        path.write_text(edit(path.read_text()))
        return root

    def bomb(self) -> Path:
        """A 20000x20000 PNG of a few hundred KB: decoding it takes 1.2 GB."""
        path = self.tmp / "bomb.png"
        if not path.exists():
            from PIL import Image

            Image.new("RGB", (20000, 20000)).save(path)
        return path

    def user_folder(self, *names: str) -> Path:
        """A folder of the user's own files."""
        folder = self.tmp / "mine"
        folder.mkdir(exist_ok=True)
        for name in names:
            (folder / name).write_text("the user's own file")
        return folder

    def evaluate(self, *extra: str, ckpt: Path | None = None) -> list[str]:
        return ["evaluate", "--ckpt", str(ckpt or self.ckpt), "--data", str(self.dataset_dir), "--quiet",
                "--out", str(self.tmp / "eval"), *extra]

    def export_args(self, *extra: str, out: Path | None = None) -> list[str]:
        return ["export", "--ckpt", str(self.ckpt), "--out", str(out or self.tmp / "exp"), *extra]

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
    "show-out-under-a-file": (lambda c: _show(c, "--out", str(_write(c.tmp / "afile", b"x") / "demo.png")), "afile is a file, not a folder"),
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
    "generate-sampler-unknown": (lambda c: c.generate("--sampler", "magic"), "--sampler must be one of paper, conditional, product, marginal, mixture"),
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


# ------------------------------------------------------------------ sizes, folders that are not ours, files that lie
def _flat_stats(stats):
    stats["joint_positions"]["max"][2] = stats["joint_positions"]["min"][2]


def _card_path(new: str):
    return lambda text: text.replace("path: dabbing/train-*.parquet", f"path: {new}", 1)


def _parquet_links_out(ctx: Ctx) -> Path:
    root = ctx.data()
    outside = ctx.tmp / "outside"
    outside.mkdir()
    os.replace(root / TRAIN, outside / "train.parquet")
    (root / TRAIN).symlink_to(outside / "train.parquet")
    return root


def _raw_npz(payload) -> callable:
    def edit(demo: Path) -> None:
        (demo / "trajectory.csv").unlink()
        if isinstance(payload, bytes):
            (demo / "trajectory.npz").write_bytes(payload)
        else:
            np.savez(demo / "trajectory.npz", **payload)
    return edit


def _raw_robot(ctx: Ctx, edit) -> Path:
    raw = ctx.raw()
    meta = json.loads((ctx.dataset_dir / "dabbing" / "robot.json").read_text())
    edit(meta)
    (raw / "robot.json").write_text(json.dumps(meta))
    return raw


def _import(ctx: Ctx, raw: Path, *extra: str) -> list[str]:
    return ["data", "import", str(raw), "--task", "dabbing", "--out", str(ctx.tmp / "o"), *extra]


def _nan_weights(ckpt: dict) -> None:
    for name, tensor in ckpt["state_dict"].items():
        if name.endswith("weight") and tensor.is_floating_point():
            tensor.fill_(float("nan"))
            return


def _int_buffer_as_float(ctx: Ctx) -> Path:
    """An export whose integer buffer is stored as float32 (the header names a dtype the model does not hold)."""
    from safetensors.torch import load_file, save_file

    path = ctx.export() / "model.safetensors"
    state = load_file(str(path))
    name = next(k for k, v in state.items() if not v.is_floating_point())
    state[name] = state[name].float()
    save_file(state, str(path), metadata={"format": "pt", "weaklfd": "weaklfd-export"})
    return ctx.export()


def _no_space(target: str):
    def case(ctx: Ctx, argv: list[str]) -> list[str]:
        from unittest import mock

        ctx.stack.enter_context(mock.patch(target, side_effect=OSError(errno.ENOSPC, "No space left on device")))
        return argv
    return case


def _robot(edit):
    return lambda meta: edit(meta) or meta


def _set(mapping_path: tuple, value):
    def edit(meta):
        node = meta
        for key in mapping_path[:-1]:
            node = node[key]
        node[mapping_path[-1]] = value
    return edit


def _pose(i, j, value):
    def edit(meta):
        meta["camera"]["pose_in_base_link"][i][j] = value
    return edit


def _card(ctx: Ctx, edit, *extra: str) -> list[str]:
    metrics = json.loads((Path(__file__).resolve().parents[1] / "fixtures" / "metrics_dabbing.json").read_text())
    path = ctx.tmp / "metrics.json"
    path.write_text(json.dumps(edit(metrics)))
    return ["card", "--model", str(ctx.export()), "--metrics", str(path), "--out", str(ctx.tmp / "card.md"), *extra]


MORE = {
    # data build: counts and the user's folders
    "build-demos-per-label-huge": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--demos-per-label", "100000"],
                                   "must be an integer from 1 to 500"),
    "build-demos-per-label-1e9": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--demos-per-label", "1e9"], "not an integer"),
    "build-demos-per-label-zero": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--demos-per-label", "0"],
                                   "must be an integer from 1 to 500"),
    "build-overwrite-readme-and-thesis": (
        lambda c: ["data", "build", "--out", str(c.user_folder("README.md", "thesis.tex")), "--overwrite"], "holds thesis.tex"),
    "build-overwrite-dataset-with-notes": (
        lambda c: (c.data() / "dabbing" / "notes.txt").write_text("mine") and ["data", "build", "--out", str(c.data()), "--overwrite"],
        "holds dabbing/notes.txt"),
    "build-overwrite-dataset-with-link": (
        lambda c: (c.data() / "elsewhere").symlink_to(c.tmp) or ["data", "build", "--out", str(c.data()), "--overwrite"],
        "holds elsewhere"),
    "build-unknown-variability": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--variability", "wild"], "invalid choice"),
    "build-unknown-cooccurrence": (lambda c: ["data", "build", "--out", str(c.tmp / "o"), "--cooccurrence", "even"], "invalid choice"),
    # data import: the user's folders, sizes, garbled recordings
    "import-overwrite-user-folder": (lambda c: _import(c, c.raw()) [:-2] + ["--out", str(c.user_folder("README.md", "thesis.tex")), "--overwrite"],
                                     "holds thesis.tex"),
    "import-out-exists": (lambda c: _import(c, c.raw())[:-2] + ["--out", str(c.user_folder("thesis.tex"))], "pass --overwrite"),
    "import-frame-bomb": (lambda c: _import(c, c.raw(lambda d: shutil.copy(c.bomb(), d / "frame.png"))), "decompression bomb"),
    "import-frame-wrong-size": (
        lambda c: _import(c, c.raw(lambda d: cv2.imwrite(str(d / "frame.png"), np.zeros((64, 64, 3), np.uint8)))), "expected 128x128"),
    "import-frame-missing": (lambda c: _import(c, c.raw(lambda d: (d / "frame.png").unlink())), "frame.png: missing"),
    "import-npz-garbled": (lambda c: _import(c, c.raw(_raw_npz(b"PK\x03\x04 garbled" * 20))), "not a readable .npz"),
    "import-npz-text": (lambda c: _import(c, c.raw(_raw_npz(b"joint_positions,joint_efforts\n1,2\n"))), "not a readable .npz"),
    "import-npz-strings": (
        lambda c: _import(c, c.raw(_raw_npz({"joint_positions": np.full((10, 7), "a"), "joint_efforts": np.zeros((10, 7))}))),
        "holds <U1 values, expected numbers"),
    "import-npz-wrong-shape": (
        lambda c: _import(c, c.raw(_raw_npz({"joint_positions": np.zeros((10, 6)), "joint_efforts": np.zeros((10, 7))}))),
        "expected (T, 7)"),
    "import-npz-missing-array": (lambda c: _import(c, c.raw(_raw_npz({"joint_positions": np.zeros((10, 7))}))), "missing array"),
    "import-npz-lengths-differ": (
        lambda c: _import(c, c.raw(_raw_npz({"joint_positions": np.zeros((10, 7)), "joint_efforts": np.zeros((9, 7))}))), "differ in length"),
    "import-csv-and-npz": (
        lambda c: _import(c, c.raw(lambda d: np.savez(d / "trajectory.npz", joint_positions=np.zeros((3, 7)), joint_efforts=np.zeros((3, 7))))),
        "both trajectory.csv and trajectory.npz"),
    "import-csv-header-wrong": (
        lambda c: _import(c, c.raw(lambda d: (d / "trajectory.csv").write_text("a,b\n1,2\n"))), "header does not match"),
    "import-csv-text-cell": (
        lambda c: _import(c, c.raw(lambda d: (d / "trajectory.csv").write_text(
            (d / "trajectory.csv").read_text().splitlines()[0] + "\n" + ",".join(["x"] * 14) + "\n"))), "trajectory.csv"),
    "import-raw-empty": (lambda c: (c.tmp / "raw").mkdir() or _import(c, c.tmp / "raw"), "holds no demonstration folders"),
    "import-robot-fx-zero": (lambda c: _import(c, _raw_robot(c, _set(("camera", "fx"), 0))), "fx and fy must be positive"),
    "import-robot-pose-nan": (lambda c: _import(c, _raw_robot(c, _pose(0, 3, float("nan")))), "finite 4x4"),
    "import-robot-not-json": (lambda c: (c.raw() / "robot.json").write_text("{") and _import(c, c.tmp / "raw"), "not a readable JSON"),
    "import-unknown-task": (lambda c: ["data", "import", str(c.raw()), "--task", "wiping", "--out", str(c.tmp / "o")], "invalid choice"),
    # data show / agreement / push: metadata that lies, paths out of the dataset
    "show-scene-out-not-png": (lambda c: _show(c, "--scene-out", str(c.tmp / "x.foo")), "name it *.png"),
    "show-out-not-png": (lambda c: _show(c, "--out", str(c.tmp / "demo.jpg")), "name it *.png"),
    "show-stats-zero-range": (lambda c: _show(c, data=c.edit_stats(_flat_stats)), "zero range"),
    "show-robot-fx-zero": (lambda c: _show(c, data=c.edit_robot(_set(("camera", "fx"), 0))), "fx and fy must be positive"),
    "show-robot-fy-negative": (lambda c: _show(c, data=c.edit_robot(_set(("camera", "fy"), -150.0))), "fx and fy must be positive"),
    "show-robot-cx-nan": (lambda c: _show(c, data=c.edit_robot(_set(("camera", "cx"), float("nan")))), "cx and cy must be finite"),
    "show-robot-pose-nan": (lambda c: _show(c, data=c.edit_robot(_pose(1, 2, float("nan")))), "finite 4x4"),
    "show-robot-pose-3x3": (
        lambda c: _show(c, data=c.edit_robot(lambda m: m["camera"].update(pose_in_base_link=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]))), "4x4"),
    "show-robot-pose-not-rotation": (lambda c: _show(c, data=c.edit_robot(_pose(0, 0, 5.0))), "is not a rotation"),
    "show-robot-width-zero": (lambda c: _show(c, data=c.edit_robot(_set(("camera", "width"), 0))), "width and height"),
    "show-robot-rate-negative": (lambda c: _show(c, data=c.edit_robot(_set(("sampling_rate_hz",), -10))), "sampling_rate_hz must be positive"),
    "show-robot-table-text": (lambda c: _show(c, data=c.edit_robot(_set(("table_z_m",), "low"))), "table_z_m must be a finite number"),
    "show-robot-not-json": (
        lambda c: _show(c) if (c.data() / "dabbing" / "robot.json").write_text("{oops") else [], "not a readable JSON"),
    "show-robot-missing-camera": (lambda c: _show(c, data=c.edit_robot(lambda m: m.pop("camera"))), "missing camera"),
    "show-data-files-up": (lambda c: _show(c, data=c.edit_card(_card_path("../outside/*.parquet"))), "must be a relative path inside"),
    "show-data-files-absolute": (lambda c: _show(c, data=c.edit_card(_card_path("/etc/*.parquet"))), "must be a relative path inside"),
    "show-parquet-links-out": (lambda c: _show(c, data=_parquet_links_out(c)), "links out of the dataset folder"),
    "show-card-not-utf8": (lambda c: _show(c) if _write(c.data() / "README.md", b"---\n\xff\xfe\n---\n") else [], "not UTF-8"),
    "show-card-no-front-matter": (lambda c: _show(c) if (c.data() / "README.md").write_text("# a dataset\n") else [], "no YAML front matter"),
    "show-index-negative": (lambda c: _show(c, "--index", "-1"), "out of range"),
    "agreement-robot-fx-zero": (lambda c: ["data", "agreement", str(c.edit_robot(_set(("camera", "fx"), 0))), "--task", "dabbing"],
                                "fx and fy must be positive"),
    "agreement-robot-pose-nan": (lambda c: ["data", "agreement", str(c.edit_robot(_pose(2, 3, float("inf")))), "--task", "dabbing"],
                                 "finite 4x4"),
    "agreement-stats-zero-range": (lambda c: ["data", "agreement", str(c.edit_stats(_flat_stats)), "--task", "dabbing"], "zero range"),
    "agreement-missing-folder": (lambda c: ["data", "agreement", str(c.tmp / "none"), "--task", "dabbing"], "no such dataset folder"),
    "push-stats-zero-range": (lambda c: ["data", "push", str(c.edit_stats(_flat_stats)), "--repo-id", "me/x"], "zero range"),
    "push-missing-folder": (lambda c: ["data", "push", str(c.tmp / "none"), "--repo-id", "me/x"], "no such dataset folder"),
    # generate: sizes, files that are not what they say
    "generate-image-bomb": (lambda c: c.generate(image=c.bomb()), "decompression bomb"),
    "generate-image-dev-zero": (lambda c: c.generate(image=Path("/dev/zero")), "is not a regular file"),
    "generate-image-folder": (lambda c: c.generate(image=c.tmp), "is a folder"),
    "generate-image-empty-file": (lambda c: c.generate(image=_write(c.tmp / "e.png", b"")), "not an image"),
    "generate-rate-subnormal": (lambda c: c.generate("--rate-hz", "1e-320"), "--rate-hz must be a positive number from"),
    "generate-rate-huge": (lambda c: c.generate("--rate-hz", "1e300"), "--rate-hz must be a positive number from"),
    "generate-rate-inf": (lambda c: c.generate("--rate-hz", "inf"), "--rate-hz must be a positive number"),
    "generate-num-text": (lambda c: c.generate("--num", "many"), "invalid int value"),
    "generate-seed-huge": (lambda c: c.generate("--seed", str(2**33)), "seed must be"),
    "generate-spread-nan": (lambda c: c.generate("--spread", "nan"), "--spread must be a finite number"),
    "generate-emphasis-inf": (lambda c: c.generate("--emphasis", "inf"), "--emphasis must be a finite number"),
    "generate-spec-empty": (lambda c: c.generate(spec=""), "empty specification"),
    "generate-spec-too-long": (lambda c: c.generate(spec="press hard " * 200), "at most 1000 characters"),
    "generate-spec-pouring-words": (lambda c: c.generate(spec="pour into the red cup"), "unknown word"),
    "generate-ckpt-dev-zero": (lambda c: c.generate(ckpt=Path("/dev/zero")), "is not a regular file"),
    "generate-ckpt-folder-not-export": (lambda c: c.generate(ckpt=c.user_folder("thesis.tex")), "not a weaklfd export folder"),
    "generate-ckpt-nan-weights": (lambda c: c.generate(ckpt=c.tampered_ckpt(_nan_weights)), "hold NaN or inf"),
    "generate-ckpt-width-huge": (
        lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k["hyper_parameters"]["network"].update(decoder_width=10**7))),
        "decoder_width must be an integer in [1, 4096]"),
    "generate-ckpt-latent-huge": (
        lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k["hyper_parameters"]["network"].update(latent_dim=10**9))),
        "latent_dim must be an integer in [1, 4096]"),
    "generate-ckpt-trajectory-huge": (
        lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k["hyper_parameters"].update(trajectory_shape=[10**8, 14]))),
        "trajectory size must be an integer in [1, 4096]"),
    "generate-ckpt-hparams-number": (
        lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k.update(hyper_parameters=5))), "not a weaklfd model"),
    "generate-ckpt-network-number": (
        lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k["hyper_parameters"].update(network=5))), "does not describe a weaklfd model"),
    "generate-ckpt-state-missing-tensor": (
        lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k["state_dict"].pop(next(iter(k["state_dict"]))))), "do not fit its config"),
    "generate-export-model-number": (lambda c: c.generate(ckpt=c.edit_export(lambda j: {**j, "model": 5})), "no model configuration"),
    "generate-export-config-list": (lambda c: c.generate(ckpt=c.edit_export(lambda j: [j])), "not a weaklfd export"),
    "generate-export-config-nan": (
        lambda c: c.generate(ckpt=c.edit_export(lambda j: {**j, "float16_check": float("nan")})), "strict JSON does not allow"),
    "generate-export-config-not-json": (
        lambda c: c.generate(ckpt=c.export()) if (c.export() / "config.json").write_text("{oops") else [], "not valid JSON"),
    "generate-export-version-text": (
        lambda c: c.generate(ckpt=c.edit_export(lambda j: {**j, "format_version": "two"})), "not an integer"),
    "generate-export-version-future": (
        lambda c: c.generate(ckpt=c.edit_export(lambda j: {**j, "format_version": 99})), "this weaklfd reads up to"),
    "generate-export-width-huge": (
        lambda c: c.generate(ckpt=c.edit_export(lambda j: {**j, "model": {**j["model"], "decoder_width": 10**7}})),
        "decoder_width must be an integer in [1, 4096]"),
    "generate-export-int-as-float": (lambda c: c.generate(ckpt=_int_buffer_as_float(c)), "is stored as float32, expected"),
    "generate-export-weights-garbage": (
        lambda c: c.generate(ckpt=c.export()) if _write(c.export() / "model.safetensors", b"\x10\x00\x00\x00\x00\x00\x00\x00{garbage") else [],
        "not a readable safetensors file"),
    "generate-export-weights-missing": (
        lambda c: c.generate(ckpt=c.export()) if (c.export() / "model.safetensors").unlink() is None else [], "has no model.safetensors"),
    "generate-disk-full": (lambda c: _no_space("numpy.savez")(c, c.generate()), "No space left on device"),
    # evaluate: sizes
    "evaluate-num-huge": (lambda c: c.evaluate("--num", "1000000"), "--num must be an integer from 1 to 10000"),
    "evaluate-num-1e9": (lambda c: c.evaluate("--num", "1e9"), "--num must be an integer from 1 to 10000"),
    "evaluate-num-zero": (lambda c: c.evaluate("--num", "0"), "--num must be an integer from 1 to 10000"),
    "evaluate-seed-negative": (lambda c: c.evaluate("--seed", "-1"), "--seed must be an integer from 0"),
    "evaluate-ckpt-missing": (lambda c: c.evaluate(ckpt=c.tmp / "none.ckpt"), "does not exist"),
    "evaluate-ckpt-dev-zero": (lambda c: c.evaluate(ckpt=Path("/dev/zero")), "is not a regular file"),
    "evaluate-data-missing": (lambda c: ["evaluate", "--ckpt", str(c.ckpt), "--data", str(c.tmp / "none"), "--quiet"], "does not exist"),
    # export: sizes, the user's folders, a full disk
    "export-check-num-huge": (lambda c: c.export_args("--dtype", "float16", "--data", str(c.dataset_dir), "--check-num", "1000000"),
                              "--check-num must be an integer from 1 to 1000"),
    "export-check-num-zero": (lambda c: c.export_args("--check-num", "0"), "--check-num must be"),
    "export-min-agreement-nan": (lambda c: c.export_args("--dtype", "float16", "--data", str(c.dataset_dir), "--min-agreement", "nan"),
                                 "--min-agreement must be a number from 0 to 1"),
    "export-min-agreement-above-one": (lambda c: c.export_args("--min-agreement", "1.5"), "--min-agreement must be a number from 0 to 1"),
    "export-overwrite-user-folder": (lambda c: c.export_args("--overwrite", out=c.user_folder("thesis.tex", "README.md")),
                                     "is not a weaklfd export folder"),
    "export-overwrite-export-with-notes": (
        lambda c: (c.export() / "notes.txt").write_text("mine") and c.export_args("--overwrite", out=c.export()), "holds notes.txt"),
    "export-overwrite-a-file": (lambda c: c.export_args("--overwrite", out=_write(c.tmp / "exp", b"x")), "is not a folder"),
    "export-exists": (lambda c: c.export_args(out=c.export()), "pass --overwrite"),
    "export-float16-without-data": (lambda c: c.export_args("--dtype", "float16"), "give --data"),
    "export-ckpt-dev-zero": (lambda c: ["export", "--ckpt", "/dev/zero", "--out", str(c.tmp / "exp")], "is not a regular file"),
    "export-disk-full": (lambda c: _no_space("weaklfd.pretrained.save_file")(c, c.export_args()), "No space left on device"),
    # fit: the data's metadata, a file that is not a checkpoint
    "fit-robot-fx-zero": (lambda c: c.fit(data=c.edit_robot(_set(("camera", "fx"), 0))), "fx and fy must be positive"),
    "fit-robot-pose-nan": (lambda c: c.fit(data=c.edit_robot(_pose(0, 0, float("nan")))), "finite 4x4"),
    "fit-stats-zero-range": (lambda c: c.fit(data=c.edit_stats(_flat_stats)), "zero range"),
    "fit-data-files-up": (lambda c: c.fit(data=c.edit_card(_card_path("../outside/*.parquet"))), "must be a relative path inside"),
    "fit-ckpt-dev-zero": (lambda c: c.fit("--ckpt_path", "/dev/zero"), "is not a regular file"),
    "fit-devices-1000": (lambda c: c.fit("--trainer.devices", "1000"), "--trainer.devices 1000 is more than weaklfd runs (64)"),
    "fit-num-nodes-100": (lambda c: c.fit("--trainer.num_nodes", "100"), "--trainer.num_nodes 100 is more than"),
    "fit-run-name-up": (lambda c: c.fit("--run_name", "../../elsewhere"), "must be a single folder name"),
    "fit-logger-version-up": (lambda c: c.fit("--trainer.logger.init_args.version", "../x"), "must be a single folder name"),
    "fit-ckpt-epoch-text": (lambda c: c.fit("--ckpt_path", str(c.tampered_ckpt(lambda k: k.update(epoch="three")))), "epoch"),
    "fit-ckpt-last-no-run": (lambda c: c.fit("--ckpt_path", "last"), "--ckpt_path last"),
    # card: metrics.json that is not what evaluate writes
    "card-metrics-part-a-number": (lambda c: _card(c, lambda m: {**m, "single": 5}), "'single' is a int, expected an object"),
    "card-metrics-label-a-list": (lambda c: _card(c, lambda m: {**m, "single": {"soft": [0.5]}}), "single['soft'] is not an object"),
    "card-metrics-nan": (lambda c: _card(c, lambda m: {**m, "num": float("nan")}), "not strict JSON"),
    "card-metrics-other-task": (lambda c: _card(c, lambda m: {**m, "task": "pouring"}), "metrics.json is for pouring"),
    "card-load-id-code": (lambda c: _card(c, lambda m: m, "--load-id", 'x"); import os; ("'), "is neither a Hub repo id"),
    "generate-export-v1-hparams-number": (
        lambda c: c.generate(ckpt=c.edit_export(lambda j: {**j, "format_version": 1, "hyper_parameters": 5})), "are a int, not a mapping"),
    # reproduce: counts checked before anything trains
    "reproduce-num-huge": (lambda c: ["reproduce", "--out", str(c.tmp / "s"), "--num", "1000000"], "--num must be an integer from 1 to 10000"),
    "reproduce-epochs-zero": (lambda c: ["reproduce", "--out", str(c.tmp / "s"), "--epochs", "0"], "--epochs must be"),
    "reproduce-seed-negative": (lambda c: ["reproduce", "--out", str(c.tmp / "s"), "--seeds", "0", "-1"], "--seeds must be"),
    "reproduce-jobs-huge": (lambda c: ["reproduce", "--out", str(c.tmp / "s"), "--jobs", "1000"], "--jobs must be an integer from 1 to 64"),
    "reproduce-unknown-variant": (lambda c: ["reproduce", "--out", str(c.tmp / "s"), "--variants", "vae", "beta_vae"], "invalid choice"),
    "generate-ckpt-epoch-text": (lambda c: c.generate(ckpt=c.tampered_ckpt(lambda k: k.update(global_step=-5))), "global_step"),
}
CASES.update(MORE)


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def test_the_corpus_is_large_enough():
    assert len(CASES) >= 150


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
