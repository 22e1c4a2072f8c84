"""Atomic writes: a file appears complete under its name, or not at all (temp file + rename).

    from weaklfd.atomic import atomic_path, atomic_write_text, atomic_files

    atomic_write_text("out/record.json", json.dumps(record))
    with atomic_path("out/figure.png") as tmp:    # tmp keeps the suffix (matplotlib, OpenCV pick the format by it)
        fig.savefig(tmp)
    with atomic_files(["a.npz", "a.json"]) as tmps:   # all or none: renamed only once every one is written
        ...

The temporary file is a hidden sibling named with the writer's pid (``.<name>.tmp-<pid><suffix>``, e.g.
``.demo.png.tmp-42.png``), so the rename stays on one file system; on any exception (KeyboardInterrupt,
a full disk) it is removed and the target is left as it was, and folders the write created for it are
removed again. A process killed with ``kill -9`` runs no cleanup: the next write of the same target
removes the siblings of dead processes first (:func:`clean_stale`), as ``datamodules.staging`` does for
dataset builds; those of live processes (a concurrent writer) are left alone.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from weaklfd.errors import WeakLFDError


def pid_alive(pid: int) -> bool:
    """Whether a process with this id exists (on this machine)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def temp_sibling(path: str | Path, pid: int | None = None) -> Path:
    """The hidden temporary name next to ``path`` that keeps its suffix (and its whole name, so an
    error about the temporary file still names the target), with the writer's pid in it.

    Args:
        path: the final file (or folder).
        pid: the writer's process id (default: this process).
    """
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{os.getpid() if pid is None else pid}{path.suffix}")


def stale_siblings(path: str | Path) -> list[Path]:
    """The temporary siblings of ``path`` (files or staging folders) left by processes that are dead."""
    path = Path(path)
    parent = path.parent
    pattern = re.compile(rf"^\.{re.escape(path.name)}\.tmp-(\d+){re.escape(path.suffix)}$")
    try:
        entries = sorted(parent.iterdir())
    except OSError:  # no folder yet: nothing left in it
        return []
    return [e for e in entries if (m := pattern.match(e.name)) and int(m.group(1)) != os.getpid() and not pid_alive(int(m.group(1)))]


def clean_stale(path: str | Path) -> list[Path]:
    """Remove what killed writers of ``path`` left beside it; returns the paths removed."""
    removed = []
    for entry in stale_siblings(path):
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
        removed.append(entry)
    return removed


def _make_parents(finals: Sequence[Path]) -> list[Path]:
    """Create the missing folders of ``finals``; returns those created, deepest first."""
    created: list[Path] = []
    for final in finals:
        missing = [p for p in [final.parent, *final.parent.parents] if not p.exists()]
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
        except (FileExistsError, NotADirectoryError):
            _remove_empty(sorted(created, key=lambda p: len(p.parts), reverse=True))
            blocker = next((p for p in reversed([final.parent, *final.parent.parents]) if p.exists() and not p.is_dir()), final.parent)
            raise WeakLFDError(f"cannot write {final}: {blocker} is a file, not a folder") from None
        created += [p for p in missing if p not in created]
    return sorted(created, key=lambda p: len(p.parts), reverse=True)


@contextmanager
def atomic_files(paths: Sequence[str | Path]) -> Iterator[list[Path]]:
    """Yield temporary paths for ``paths``; rename them all into place only if the block completes.

    Args:
        paths: the final files (missing folders are created, and removed again if the write fails).
    """
    finals = [Path(p) for p in paths]
    created = _make_parents(finals)
    for final in finals:
        clean_stale(final)
    tmps = [temp_sibling(p) for p in finals]
    done = False
    try:
        yield tmps
        for tmp, final in zip(tmps, finals):
            if not tmp.is_file():
                raise FileNotFoundError(f"{tmp} was not written")
            if final.is_dir():  # checked for all before any rename: all or none
                raise IsADirectoryError(f"{final} is a folder")
        for tmp, final in zip(tmps, finals):
            os.replace(tmp, final)
        done = True
    finally:
        for tmp in tmps:
            tmp.unlink(missing_ok=True)
        if not done:
            _remove_empty(created)


def _remove_empty(folders: Sequence[Path]) -> None:
    """Remove ``folders`` (deepest first) that are still empty: another writer may have put something in one."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            pass


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path that replaces ``path`` only if the block completes."""
    with atomic_files([path]) as (tmp,):
        yield tmp


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns ``path``."""
    return atomic_write_bytes(path, text.encode(encoding))
