"""A fit's run folder (``runs/<name>/version_N``): one writer at a time, and the whole metrics history.

- :func:`run_folder_lock`: an exclusive ``flock`` on ``<run folder>/.lock`` for the whole command, so
  a second fit, validate or test writing into the same folder refuses with one line instead of
  mixing its files with the first's. The kernel drops the lock when the last process holding the file
  open dies (``kill -9`` included); when the pid that took it is dead but a process it forked (a data-loader
  worker) still holds the file, the next command takes the folder over. The lock file is removed when the
  command ends. A folder this command created and that holds no
  result (no checkpoint, no metrics) is removed again when the command fails.
- :class:`MetricsHistory`: on a resumed fit, the rows of ``metrics.csv`` logged before the checkpoint
  are carried into the new ``metrics.csv`` (Lightning's CSV logger starts the file afresh); a resumed fit
  with nothing left to train, and a validate or test into the same folder, keep the earlier rows too.
"""

from __future__ import annotations

import csv
import fcntl
import io
import os
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import lightning as L
from lightning.pytorch.loggers import CSVLogger

from weaklfd.atomic import atomic_write_text, pid_alive
from weaklfd.errors import WeakLFDError

LOCK_FILE = ".lock"
METRICS_FILE = "metrics.csv"


class RunFolderError(WeakLFDError, ValueError):
    """A run folder that another process is writing, or that cannot be created."""


def _holds_results(folder: Path) -> bool:
    return any(folder.rglob("*.ckpt")) or (folder / METRICS_FILE).is_file()


@contextmanager
def run_folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold ``folder`` for this process for the duration of the block.

    Args:
        folder: the run folder (created if missing).

    Raises:
        RunFolderError: another live process holds the folder, or it cannot be created.
    """
    folder = Path(folder)
    created = not folder.exists()
    top = folder  # the outermost folder this call creates (runs/<name>/ too on a first run)
    while not top.parent.exists():
        top = top.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise RunFolderError(f"cannot create the run folder {folder} ({' '.join(str(err).split())})") from None
    lock = folder / LOCK_FILE
    fd = _acquire(lock, folder)
    try:
        try:
            yield folder
        except BaseException:
            if created and not _holds_results(folder):  # a failed run leaves no empty run folder
                shutil.rmtree(folder, ignore_errors=True)
                for parent in [folder.parent, *folder.parent.parents]:
                    if parent == top.parent:
                        break
                    try:
                        parent.rmdir()  # only if empty: another run may have appeared in it
                    except OSError:
                        break
            raise
    finally:
        lock.unlink(missing_ok=True)  # while still held: a waiter that opened it sees a new inode and retries
        os.close(fd)


def _acquire(lock: Path, folder: Path) -> int:
    """An fd holding the flock of ``lock``, the file currently at that path (retried if it was replaced)."""
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            if holder is not None and not pid_alive(holder) and _still_held_by(fd, holder):
                # the pid that took the lock is dead and a process it forked (a data-loader worker) kept the
                # lock's file open: take the folder over under a new lock file (the old one's lock dies with it)
                if _same_file(lock, fd):  # not a new lock file another taker has made meanwhile
                    lock.unlink(missing_ok=True)
                os.close(fd)
                continue
            os.close(fd)
            raise RunFolderError(
                f"run folder {folder} is in use by another process (pid {holder or '?'}); wait for it to finish"
                " or write elsewhere (e.g. --trainer.logger.init_args.version N)"
            ) from None
        if _same_file(lock, fd):
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
            return fd
        os.close(fd)  # the holder removed it as we locked: lock the new file


def _table(text: str) -> tuple[list[str], list[dict]]:
    reader = csv.DictReader(io.StringIO(text))
    rows = list(reader)
    return list(reader.fieldnames or []), rows


def _holder(fd: int) -> int | None:
    """The pid written in a lock file (None while its holder has not written it yet)."""
    text = os.pread(fd, 32, 0).decode(errors="replace").strip()
    return int(text) if text.isdigit() else None


def _still_held_by(fd: int, pid: int, settle: float = 0.2) -> bool:
    """The lock file still names ``pid`` after a moment: not a new holder that locked the file of a dead one
    and has yet to write its own pid."""
    time.sleep(settle)
    return _holder(fd) == pid


def _same_file(lock: Path, fd: int) -> bool:
    """Whether ``fd`` is open on the file now at ``lock``."""
    try:
        return os.stat(lock).st_ino == os.fstat(fd).st_ino
    except FileNotFoundError:
        return False


def _rows_before(text: str, epoch: int, step: int) -> tuple[list[str], list[dict]]:
    """Header and rows of a metrics.csv logged before (epoch, step): the history a checkpoint saw."""
    header, rows = _table(text)
    keep = []
    for row in rows:
        try:
            row_epoch = int(float(row.get("epoch") or "nan"))
        except ValueError:  # no epoch in this row: keep it by step alone
            row_epoch = -1
        try:
            row_step = int(float(row.get("step") or "0"))
        except ValueError:
            continue
        if row_epoch < epoch or (row_epoch in (epoch, -1) and row_step < step):
            keep.append(row)
    return header, keep


class MetricsHistory(L.Callback):
    """Carry the earlier metrics.csv rows into a resumed fit's CSV logs.

    Args:
        snapshots: metrics.csv path -> its text, read before the loggers started (the CSV logger
            deletes the metrics.csv of a run folder it writes into again).
    """

    def __init__(self, snapshots: dict[Path, str] | None = None):
        self.snapshots = dict(snapshots or {})
        self.carried: set[Path] = set()  # the metrics.csv files whose earlier rows on_train_start wrote back

    @staticmethod
    def snapshot(folder: str | Path) -> dict[Path, str]:
        """The metrics.csv of a run folder, if any, keyed by its resolved path."""
        path = Path(folder) / METRICS_FILE
        return {path.resolve(): path.read_bytes().decode("utf-8")} if path.is_file() else {}  # bytes: "\r\n" rows kept as written

    def keep_history(self, merge: bool) -> None:
        """After a command that ended well: the earlier metrics rows stay in every snapshotted metrics.csv.

        A file the CSV logger dropped and did not write again (a resumed fit of a finished run: nothing is
        left to train) is written back; with ``merge`` (validate, test, predict into the same run folder, or
        a resumed fit whose earlier rows :meth:`on_train_start` did not carry over), a file the logger started
        afresh gets the earlier rows back in front of its new ones.

        Args:
            merge: put the earlier rows in front of a rewritten file's rows.
        """
        self.restore_lost()
        for path, text in self.snapshots.items():
            if not merge or path in self.carried or not path.is_file():
                continue
            new = path.read_bytes().decode("utf-8")
            if new == text or new.startswith(text):
                continue
            old_header, old_rows = _table(text)
            new_header, new_rows = _table(new)
            keys = list(dict.fromkeys([*old_header, *new_header]))
            out = io.StringIO()
            table = csv.DictWriter(out, fieldnames=keys)
            table.writeheader()
            table.writerows([*old_rows, *new_rows])
            atomic_write_text(path, out.getvalue())

    def restore_lost(self) -> None:
        """Write back a snapshotted metrics.csv that is gone: the CSV logger drops it when it starts,
        and a fit refused before training (a checkpoint it cannot resume) would otherwise lose it."""
        for path, text in self.snapshots.items():
            if not path.exists():
                atomic_write_text(path, text)

    def on_train_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not trainer.ckpt_path or not trainer.is_global_zero:
            return
        source = Path(trainer.ckpt_path).resolve().parent.parent / METRICS_FILE  # <run>/checkpoints/x.ckpt
        text = self.snapshots.get(source)
        if text is None and source.is_file():
            text = source.read_bytes().decode("utf-8")
        if not text:
            return
        step = getattr(trainer.fit_loop.epoch_loop, "_batches_that_stepped", trainer.global_step)  # the logger's step
        header, rows = _rows_before(text, trainer.current_epoch, step)
        if not rows:
            return
        for logger in trainer.loggers:
            if not isinstance(logger, CSVLogger):
                continue
            writer = logger.experiment  # creates the folder (and drops its old metrics.csv)
            keys = list(dict.fromkeys([*header, *writer.metrics_keys]))
            out = io.StringIO()
            table = csv.DictWriter(out, fieldnames=keys)  # "\r\n" rows, as Lightning writes them
            table.writeheader()
            table.writerows(rows)
            atomic_write_text(writer.metrics_file_path, out.getvalue())
            writer.metrics_keys[:] = keys  # appended rows then keep this header
            self.carried.add(Path(writer.metrics_file_path).resolve())
