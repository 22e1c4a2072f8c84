"""Folders written whole: staged beside their target, swapped in complete, their leftovers cleaned.

Dataset builds and imports (:mod:`datamodules.build`) and model exports (:mod:`weaklfd.pretrained`)
write through :func:`staged_folder`. It writes into ``<out>.tmp-<pid>`` and, with ``--overwrite``,
moves the previous folder to ``<out>.old-<pid>`` for the moment of the swap. A process killed with
``kill -9`` runs no cleanup, so the next build calls :func:`clean_stale` first: a staging folder of a
dead process is removed; a swap folder of a dead process is removed when ``<out>`` exists, and moved
back to ``<out>`` when the kill fell between the two renames (the previous dataset is restored,
never lost). Folders of live processes (a concurrent build) are left alone.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from weaklfd.atomic import pid_alive
from weaklfd.errors import DatasetError


def stale_siblings(out_dir: str | Path) -> list[tuple[str, int, Path]]:
    """(kind ``tmp`` or ``old``, pid, path) of the staging/swap folders of ``out_dir`` whose process is dead."""
    out_dir = Path(out_dir)
    pattern = re.compile(rf"^{re.escape(out_dir.name)}\.(tmp|old)-(\d+)$")
    found = []
    parent = out_dir.parent if str(out_dir.parent) else Path(".")
    if not parent.is_dir():
        return found
    for entry in sorted(parent.iterdir()):
        match = pattern.match(entry.name)
        if match and entry.is_dir() and not entry.is_symlink():
            pid = int(match.group(2))
            if pid != os.getpid() and not pid_alive(pid):
                found.append((match.group(1), pid, entry))
    return found


def clean_stale(out_dir: str | Path) -> list[Path]:
    """Remove (or restore, see the module doc) what dead builds of ``out_dir`` left; returns the paths handled."""
    out_dir = Path(out_dir)
    handled = []
    stale = stale_siblings(out_dir)
    for kind, _, path in sorted(stale, key=lambda s: s[0] != "old"):  # swap folders first: they may restore
        if kind == "old" and not out_dir.exists():
            os.replace(path, out_dir)  # the kill fell between moving out the old and moving in the new
        else:
            shutil.rmtree(path, ignore_errors=True)
        handled.append(path)
    return handled


def foreign_entries(folder: Path, ours: Callable[[Path], bool]) -> list[str]:
    """Paths (relative, sorted) inside ``folder`` that ``ours`` does not recognise as written by weaklfd;
    a symbolic link is never ours (replacing the folder would drop what it points to from view)."""
    found = []
    for path in sorted(folder.rglob("*")):
        relative = path.relative_to(folder)
        if path.is_symlink() or not ours(relative):
            found.append(str(relative))
    return found


def check_replaceable(out: Path, overwrite: bool, what: str, marked: Callable[[Path], bool], ours: Callable[[Path], bool],
                      writer: str, error: type[Exception] = DatasetError) -> None:
    """``error`` when ``out`` may not be (re)placed by a folder weaklfd writes: it exists without ``overwrite``,
    is not a folder, is not ``what`` (``marked(out)`` false, a non-empty folder), or holds a path ``ours``
    does not recognise (a user's file, a link). An empty folder may be replaced.

    Args:
        what: the kind of folder and its marker, for the message ("a dataset folder (no README.md)").
        marked: whether the folder carries the marker of its kind.
        ours: whether a relative path inside it is one the writer writes (:func:`foreign_entries`).
        writer: who writes such folders, for the message ("dataset build", "export").
    """
    if not out.exists():
        return
    if not overwrite:
        raise error(f"{out} exists; pass --overwrite to replace it")
    if not out.is_dir():
        raise error(f"{out} exists and is not a folder; refusing to replace it")
    if not any(out.iterdir()):
        return
    if not marked(out):
        raise error(f"{out} exists and is not {what}; refusing to replace it")
    foreign = foreign_entries(out, ours)
    if foreign:
        raise error(f"{out} holds {foreign[0]}, which no {writer} writes; refusing to replace the folder "
                    "(move it away or choose another --out)")


@contextmanager
def staged_folder(out_dir: str | Path, check: Callable[[Path], None]) -> Iterator[Path]:
    """Yield a temporary sibling folder that replaces ``out_dir`` only if the block completes.

    On any exception (KeyboardInterrupt included) the temporary folder is removed and ``out_dir``
    is left as it was. An existing ``out_dir`` is swapped out only once the new one is complete,
    and only if ``check(out_dir)`` (which raises to refuse) lets it, before and after the block.
    """
    out_dir = Path(out_dir)
    clean_stale(out_dir)  # what writes killed earlier left
    check(out_dir)
    tmp = out_dir.with_name(f"{out_dir.name}.tmp-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)  # a leftover of this very process id
    tmp.mkdir(parents=True)
    try:
        yield tmp
        check(out_dir)  # it may have appeared meanwhile
        if out_dir.exists():
            old = out_dir.with_name(f"{out_dir.name}.old-{os.getpid()}")
            os.replace(out_dir, old)
            try:
                os.replace(tmp, out_dir)
            except BaseException:
                os.replace(old, out_dir)
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
