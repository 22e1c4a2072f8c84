"""``weaklfd fit|validate|test|predict`` (also installed as ``lightning``): LightningCLI over recipes.

    weaklfd fit --config recipes/vae_weak.yaml
    lightning fit --config recipes/aae_weak.yaml --trainer.max_epochs 5
    weaklfd fit --config recipes/vae_weak.yaml --ckpt_path last      # resume the newest run exactly, in its folder
    weaklfd test --config recipes/vae_weak.yaml --ckpt_path last     # test-split metrics of that run's last.ckpt
    weaklfd predict --config recipes/vae_weak.yaml --ckpt_path CKPT  # reconstructions and codes: <run>/predictions.pt
    weaklfd fit --config recipes/vae_weak.yaml --trainer.logger TensorBoardLogger   # pip install "weaklfd[tensorboard]"

Sizes that come from the data (concept groups, their latent axes, the trajectory shape, the task)
are linked from the DataModule into the model, so a recipe never writes them twice.

What the CLI adds to LightningCLI: the data folder is validated before the Trainer starts; every
checkpoint is read once with ``weights_only=True`` (no pickled code runs, see weaklfd.checkpoint);
one process at a time writes a run folder, and a resume (or a validate or test into a run's folder)
keeps the earlier metrics rows (weaklfd.run_folder); ``--ckpt_path last`` without a logger version
resumes the newest run of the recipe that has a last.ckpt, and refuses when there is none; a run name
or version that is not one folder name is refused; predict writes ``predictions.pt`` into its run
folder; a rich progress bar with the loss unless ``--trainer.enable_progress_bar false``; and a
closing summary of where the checkpoints are and the final metrics.
"""

from __future__ import annotations

import io
import logging
import math
import os
import re
import sys
import warnings
from collections.abc import Sequence
from contextlib import ExitStack, contextmanager
from pathlib import Path

from typing import Optional

import torch
from jsonargparse import ArgumentError, Namespace
from lightning.fabric.plugins import TorchCheckpointIO
from lightning.fabric.utilities.exceptions import MisconfigurationException
from lightning.pytorch import Trainer
from lightning.pytorch.callbacks import ModelCheckpoint, ProgressBar
from lightning.pytorch.cli import LightningArgumentParser, LightningCLI

from datamodules import WeakLabelDataModule
from weaklfd.atomic import atomic_write_bytes
from weaklfd.checkpoint import read_checkpoint
from weaklfd.limits import MAX_DEVICES, LimitError
from weaklfd.commands import LIGHTNING_VERBS as VERBS
from weaklfd.errors import CheckpointError, WeakLFDError
from weaklfd.model.upgrade import is_flat, upgrade_hparams, upgrade_state
from weaklfd.module import WeakLabelModule
from weaklfd.progress import LossProgressBar
from weaklfd.run_folder import MetricsHistory, RunFolderError, run_folder_lock

SPECIAL_CKPT = ("last", "best", "hpc", "registry")
LAST_FILE = "last.ckpt"  # the recipes' every-epoch ModelCheckpoint (filename: last)
PREDICTIONS_FILE = "predictions.pt"  # weaklfd predict's output, in the run folder
_OLD_RESUME = ("checkpoint {path} was written before weaklfd split the network from its loss terms: it loads for "
               "validate, test, generate, evaluate and export, but a fit cannot resume from it; start the fit afresh")
DEFAULT_LOG_NAME = "lightning_logs"  # CSVLogger's and TensorBoardLogger's default name


def read_current_checkpoint(path, task: str | None, resuming: bool) -> dict:
    """:func:`~weaklfd.checkpoint.read_checkpoint`, a file written before the network was split from its loss terms
    mapped onto them (:mod:`weaklfd.model.upgrade`); refused in one line when a fit would resume from it."""
    ckpt = read_checkpoint(path, task=task)
    flat = ckpt["hyper_parameters"]
    if is_flat(flat):
        if resuming:
            raise CheckpointError(_OLD_RESUME.format(path=path))
        ckpt["hyper_parameters"] = upgrade_hparams(flat, f"checkpoint {path}")
        ckpt["state_dict"] = upgrade_state(ckpt["state_dict"], flat)
    return ckpt


class SafeCheckpointIO(TorchCheckpointIO):
    """Lightning's checkpoint loading through :func:`weaklfd.checkpoint.read_checkpoint`: bytes read
    once, ``weights_only=True``, one CheckpointError line for a corrupt, truncated or foreign file
    (``--ckpt_path last`` included)."""

    def __init__(self, task: str | None = None, resuming: bool = False):
        self.task, self.resuming = task, resuming

    def load_checkpoint(self, path, map_location=None, weights_only=None) -> dict:
        return read_current_checkpoint(path, self.task, self.resuming)

    def save_checkpoint(self, checkpoint: dict, path, storage_options=None) -> None:
        """Written whole to a temporary sibling, then renamed: a kill mid-write leaves the old file."""
        buffer = io.BytesIO()
        torch.save(checkpoint, buffer)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, buffer.getvalue())


class WeakLFDCLI(LightningCLI):
    """LightningCLI with the DataModule's label schema linked into the model."""

    release_logs = staticmethod(lambda: None)  # set by run(): shows the held start-up log lines

    def add_arguments_to_parser(self, parser: LightningArgumentParser) -> None:
        parser.add_argument(
            "--run_name", type=Optional[str], default=None,
            help="name of the logger's run folder (runs/<run_name>/version_N) unless the logger names one",
        )
        parser.link_arguments("data.task", "model.task")
        for name in ("group_sizes", "group_axes", "trajectory_shape"):
            parser.link_arguments(f"data.{name}", f"model.{name}", apply_on="instantiate")

    def _settle_run_folder(self) -> None:
        """The run folder's name from ``run_name``, checked, and ``--ckpt_path last`` resolved to a run."""
        subcommand = self.config.get("subcommand")
        config = self.config.get(subcommand or "", self.config)
        init_args = _logger_args(config)
        # recipes share one trainer file (recipes/shared/trainer.yaml) and name their run folder
        # with run_name; a name given to the logger itself (--trainer.logger.init_args.name) wins
        name = config.get("run_name")
        if name and init_args is not None and init_args.get("name", DEFAULT_LOG_NAME) in (None, DEFAULT_LOG_NAME):
            init_args.name = name
        check_folder_name(name, "--run_name")
        check_devices(config.get("trainer"))
        for key in ("name", "version") if init_args is not None else ():
            check_folder_name(init_args.get(key), f"--trainer.logger.init_args.{key}")
        if config.get("ckpt_path") == "last" and init_args is not None and init_args.get("version") is None and not _fixed_dirpath(config):
            save_dir, name = init_args.get("save_dir") or ".", init_args.get("name", DEFAULT_LOG_NAME)
            run = latest_run(Path(save_dir) / name if name else Path(save_dir))
            last = run / "checkpoints" / LAST_FILE
            if subcommand == "fit":  # resumed in its own folder, so its metrics history goes on there
                init_args.version = _version(run.name)
                print(f"resuming {last} (--trainer.logger.init_args.version {init_args.version})")
            else:  # evaluated from that file; the logs go to a new folder as for any checkpoint
                config.ckpt_path = str(last)
                print(f"{subcommand}: {last} (the newest run's last checkpoint)")

    def _parse_ckpt_path(self) -> None:
        # LightningCLI's own version loads the file a second time; here it is read (and checked)
        # once, and hyper-parameters that do not parse are one CheckpointError line
        self._settle_run_folder()
        subcommand = self.config.get("subcommand")
        config = self.config.get(subcommand or "", {})
        path = config.get("ckpt_path") if config else None
        if not path or path in SPECIAL_CKPT or str(path).startswith("registry:"):
            return
        ckpt = read_current_checkpoint(path, config.get("data", {}).get("task"), resuming=subcommand == "fit")
        hparams = {k: v for k, v in ckpt["hyper_parameters"].items() if k != "_instantiator"}
        if "_class_path" in hparams:
            hparams = {"class_path": hparams.pop("_class_path"), "dict_kwargs": hparams}
        try:
            self.config = self.parser.parse_object({subcommand: {"model": hparams}}, self.config)
        except (ArgumentError, SystemExit, TypeError, ValueError) as err:
            raise CheckpointError(f"checkpoint {path}: its hyper-parameters do not fit the model ({_one_line(str(err))})") from None

    def _set_seed(self) -> None:
        # the data folder is checked first: a bad folder is one line, before Lightning's start-up lines
        config = self.config.get(self.config.get("subcommand") or "", self.config)
        data = config.get("data")
        if isinstance(data, Namespace) and self.datamodule_class is WeakLabelDataModule:
            WeakLabelDataModule.validate_folder(data.get("path", "weak-label-lfd"), data.get("task", "dabbing"))
        super()._set_seed()

    def instantiate_trainer(self, **kwargs) -> Trainer:
        config = self._get(self.config_init, "trainer", default={})
        callbacks = config.get("callbacks") or []
        callbacks = callbacks if isinstance(callbacks, list) else [callbacks]
        if config.get("enable_progress_bar", True) is not False and not any(isinstance(c, ProgressBar) for c in callbacks):
            kwargs["callbacks"] = [*callbacks, LossProgressBar()]
        trainer = super().instantiate_trainer(**kwargs)
        task = getattr(self.datamodule, "hparams", {}).get("task")
        trainer.strategy.checkpoint_io = SafeCheckpointIO(task, resuming=self.config.get("subcommand") == "fit")
        return trainer

    def _prepare_subcommand_kwargs(self, subcommand: str) -> dict:
        kwargs = super()._prepare_subcommand_kwargs(subcommand)
        if "weights_only" in kwargs or subcommand in VERBS:
            kwargs["weights_only"] = True  # a checkpoint never unpickles code
        return kwargs

    def _run_subcommand(self, subcommand: str) -> None:
        if self.config[subcommand].get("ckpt_path") == "last":  # check it before anything is written
            last = _last_checkpoint(self.trainer)
            if last is None:  # Lightning would warn and start afresh
                where = Path(self.trainer.log_dir or self.trainer.default_root_dir) / "checkpoints"
                raise RunFolderError(f"--ckpt_path last: there is no last checkpoint in {where}; drop --ckpt_path last to start afresh")
            read_checkpoint(last, task=getattr(self.datamodule, "hparams", {}).get("task"))
        with ExitStack() as stack:
            log_dir = self.trainer.log_dir  # None under fast_dev_run (a dummy logger writes nothing)
            if log_dir is not None and (self.trainer.loggers or subcommand == "fit"):
                kept = subcommand != "fit" or self.config[subcommand].get("ckpt_path")  # MetricsHistory keeps the rows
                if kept or not Path(log_dir).exists():  # else only our .lock will be in it: not "a folder with old logs"
                    stack.enter_context(warnings.catch_warnings())
                    warnings.filterwarnings("ignore", message="Experiment logs directory .* exists and is not empty")
                stack.enter_context(run_folder_lock(log_dir))
            history = MetricsHistory(MetricsHistory.snapshot(log_dir) if log_dir is not None else {})
            if subcommand == "fit" and log_dir is not None:
                self.trainer.callbacks.append(history)
            self.release_logs()  # every check passed: now Lightning's start-up lines may show
            try:
                super()._run_subcommand(subcommand)
            except BaseException:
                history.restore_lost()
                raise
            # a fit carries its earlier rows itself (MetricsHistory.on_train_start); validate, test and predict
            # into a run folder add their rows after the fit's
            history.keep_history(merge=subcommand != "fit")
            if subcommand == "predict":
                written = write_predictions(self.trainer)
        if subcommand == "fit":
            _report_fit(self.trainer)
        if subcommand == "predict":
            print(written)


def check_folder_name(value, flag: str) -> None:
    """A run's name or version is one folder name: ``..`` or a path separator would write outside save_dir."""
    if isinstance(value, str) and (".." in value or "/" in value or "\\" in value or os.sep in value):
        raise RunFolderError(f"{flag} {value!r} must be a single folder name (no '..', no path separator)")


def check_devices(trainer: Namespace | None) -> None:
    """``--trainer.devices`` and ``--trainer.num_nodes`` within :data:`weaklfd.limits.MAX_DEVICES` (each device of a
    CPU fit is a process with its own copy of the data: a typo such as 1000 would exhaust the memory)."""
    for key in ("devices", "num_nodes"):
        value = trainer.get(key) if isinstance(trainer, Namespace) else None
        count = len(value) if isinstance(value, (list, tuple)) else value
        if isinstance(count, str) and count.strip().lstrip("-").isdigit():
            count = int(count)
        if isinstance(count, int) and not isinstance(count, bool) and count > MAX_DEVICES:
            raise LimitError(f"--trainer.{key} {count} is more than weaklfd runs ({MAX_DEVICES})")


def latest_run(root: Path) -> Path:
    """The newest run folder under ``root`` (``save_dir/<name>``) with a ``checkpoints/last.ckpt``: the highest
    ``version_N``, else (folders named otherwise, such as reproduce's ``seed_0``) the most recently written."""
    runs = [d for d in (root.iterdir() if root.is_dir() else []) if (d / "checkpoints" / LAST_FILE).is_file()]
    if not runs:
        raise RunFolderError(f"--ckpt_path last: no run folder under {root} has checkpoints/{LAST_FILE}; "
                             "drop --ckpt_path last to start afresh, or name a checkpoint file")

    def newest(d: Path) -> tuple:
        version = _version(d.name)
        return (1, version) if isinstance(version, int) else (0, (d / "checkpoints" / LAST_FILE).stat().st_mtime)

    return max(runs, key=newest)


def _version(folder: str) -> int | str:
    """The logger's ``version`` that names ``folder``: N for ``version_N``, else the name itself."""
    match = re.fullmatch(r"version_(\d+)", folder)
    return int(match.group(1)) if match else folder


def _logger_args(config: Namespace) -> Namespace | None:
    logger = config.get("trainer", {}).get("logger")
    init_args = logger.get("init_args") if isinstance(logger, Namespace) else None
    return init_args if isinstance(init_args, Namespace) else None


def _fixed_dirpath(config: Namespace) -> bool:
    """A checkpoint callback writes to a folder of its own: Lightning finds last.ckpt there, whatever the version."""
    callbacks = config.get("trainer", {}).get("callbacks") or []
    callbacks = callbacks if isinstance(callbacks, list) else [callbacks]
    return any(isinstance(cb, Namespace) and (cb.get("init_args") or {}).get("dirpath") for cb in callbacks)


def write_predictions(trainer: Trainer) -> str:
    """``predictions.pt`` in the run folder: each of ``predict_step``'s values over the whole predict split,
    concatenated along the batch; returns the line to print."""
    batches = trainer.predict_loop.predictions or []
    if batches and isinstance(batches[0], list):  # several dataloaders: one list each
        batches = [b for loader in batches for b in loader]
    if not batches:
        return "predictions: none (the predict split is empty)"
    out = {k: torch.cat([b[k] for b in batches]) for k in batches[0]}
    path = Path(trainer.log_dir or trainer.default_root_dir) / PREDICTIONS_FILE
    buffer = io.BytesIO()
    torch.save(out, buffer)
    atomic_write_bytes(path, buffer.getvalue())
    shapes = ", ".join(f"{k} {tuple(v.shape)}" for k, v in out.items())
    return f"predictions: {path} ({len(next(iter(out.values())))} samples; {shapes})"


def _last_checkpoint(trainer: Trainer) -> str | None:
    """The file ``--ckpt_path last`` resolves to, as Lightning resolves it (newest last*.ckpt)."""
    candidates: set[str] = set()
    for cb in trainer.checkpoint_callbacks:
        find = getattr(cb, "_find_last_checkpoints", None)  # Lightning's own lookup (2.x)
        if callable(find):
            candidates |= set(find(trainer))
    return max(candidates, key=lambda p: Path(p).stat().st_mtime) if candidates else None


def _report_fit(trainer: Trainer) -> None:
    """Where the checkpoints are and the final metrics, after a fit."""
    from rich.console import Console

    console = Console(soft_wrap=True)  # paths stay whole on narrow terminals
    if trainer.interrupted:
        console.print("fit interrupted")
    paths = []
    for cb in trainer.checkpoint_callbacks:
        if isinstance(cb, ModelCheckpoint):
            for path in (cb.best_model_path, cb.last_model_path):
                if path and path not in paths:
                    paths.append(path)
    if paths:
        console.print("checkpoints: " + ", ".join(paths))
    logs = [getattr(lg, "log_dir", None) for lg in trainer.loggers]
    if any(logs):
        console.print("logs: " + ", ".join(str(d) for d in logs if d))
    metrics = {k: float(v) for k, v in sorted(trainer.callback_metrics.items()) if v.numel() == 1}
    shown = [f"{k} {v:.4g}" for k, v in metrics.items() if k.endswith(("/loss", "/mse", "/acc")) or math.isnan(v)]
    if shown:
        console.print(f"final (epoch {trainer.current_epoch - 1}): " + ", ".join(shown))


class RecipeError(WeakLFDError, ValueError):
    """A recipe or command line that LightningCLI cannot parse or the Trainer refuses."""


def _one_line(message: str) -> str:
    """jsonargparse's multi-line error, reduced to what went wrong (drop usage-like detail lines)."""
    lines = [ln.strip(" -") for ln in str(message).splitlines()]
    noise = ("Subtypes:", "Errors:", "Given value", "Expected a <class", "Does not validate against any of the Union")
    return " ".join(ln for ln in lines if ln and not ln.startswith(noise))


class _Held(logging.Handler):
    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@contextmanager
def held_startup_logs():
    """Hold Lightning's start-up log lines ("Seed set to 0", "GPU available: ...") until every
    check has passed; yields the function that shows them. A command that fails first shows only
    its one error line."""
    loggers = [logging.getLogger(name) for name in ("lightning.pytorch", "lightning.fabric")]
    saved = {lg.name: lg.handlers[:] for lg in loggers}
    held = _Held()
    for lg in loggers:
        lg.handlers = [held] if saved[lg.name] else []
    released = []

    def release() -> None:
        if released:
            return
        released.append(True)
        for lg in loggers:
            lg.handlers = saved[lg.name]
        for record in held.records:
            logging.getLogger(record.name).handle(record)

    try:
        yield release
    finally:
        for lg in loggers:  # after a failure the held lines are dropped
            lg.handlers = saved[lg.name]


def run(argv: Sequence[str]) -> int:
    """Run one LightningCLI subcommand; a bad recipe or argument raises RecipeError (one line)."""
    no_exit = {"exit_on_error": False}
    saved_argv = sys.argv
    sys.argv = [sys.argv[0], *argv]  # LightningCLI reads sys.argv itself: no args= to reconcile with it
    try:
        with held_startup_logs() as release:
            WeakLFDCLI.release_logs = staticmethod(release)
            WeakLFDCLI(
                WeakLabelModule,
                WeakLabelDataModule,
                save_config_kwargs={"overwrite": True},
                auto_configure_optimizers=False,
                parser_kwargs={**no_exit, **{verb: no_exit for verb in VERBS}},
            )
    except ArgumentError as err:
        raise RecipeError(_one_line(str(err))) from None
    except MisconfigurationException as err:
        raise RecipeError(" ".join(str(err).split())) from None
    except ValueError as err:  # jsonargparse's instantiation errors (a class that cannot be built)
        if isinstance(err, WeakLFDError):
            raise
        message = _one_line(str(err))
        if "Neither `tensorboard` nor `tensorboardX`" in message:
            message = "TensorBoardLogger needs the tensorboard package: pip install 'weaklfd[tensorboard]'"
        raise RecipeError(message) from None
    finally:
        sys.argv = saved_argv
    return 0
