"""A new run folder, created atomically: built in a hidden sibling, then renamed into place.

The folder's files (its copies, ``config.json``, ``progress.json``, the empty ``samples/`` and
``checkpoints/``) are written into ``.NAME.creating-PID-RANDOM`` beside it, under the folder's lock, and
the sibling is renamed to ``NAME`` in one step: a process killed at any moment of the creation leaves no
folder at ``NAME`` (only the sibling), and of two processes creating the same folder exactly one
succeeds; the other's rename finds a folder there and it gets "already holds a run". A sibling left by a
killed creation is removed by the next creation or resume of the same name once its creator (the pid in
its name) is dead, or it has been unlocked for a minute (a sibling is unlocked only for the moment between
its mkdir and its lock).
"""

from __future__ import annotations

import errno
import os
import secrets
import shutil
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from gbds import _io
from gbds.exceptions import RunError
from gbds.runs.lock import FolderLock, is_locked
from gbds.runs.records import sha256

__all__ = ["new_folder", "remove_leftovers"]

#: Seconds after which an unlocked, half-built sibling counts as left by a killed creation.
LEFTOVER_AGE = 60.0


def new_folder(
    path: Path, config: Mapping[str, Any], files: Mapping[str, bytes]
) -> tuple[dict[str, Any], dict[str, Any], FolderLock]:
    """Create a run folder at ``path`` atomically, with no samples, and hold its lock.

    Args:
        path: the folder (it must not exist, or be an empty folder).
        config: what ``config.json`` holds; a ``run_id`` (uuid4 hex) is added unless it has one.
        files: further files by path relative to the folder (the run's copies).

    Returns:
        The config written (with its run id), the progress record written, and the folder's lock.
    """
    if (path / "config.json").exists():
        raise RunError(f"{path} already holds a run: use --resume to continue it, or another --out")
    parent = path.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        remove_leftovers(path)
        tmp = parent / f".{path.name}.creating-{os.getpid()}-{secrets.token_hex(4)}"
        tmp.mkdir()
    except OSError as exc:
        raise RunError(f"cannot create the run folder {path}: {exc.strerror}") from None
    lock = FolderLock.acquire(tmp)
    try:
        written = {**config, "run_id": config.get("run_id") or uuid.uuid4().hex}
        progress = _build(tmp, written, files)
        _rename_into_place(tmp, path)
    except BaseException:
        lock.release()
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    lock.folder = path
    return written, progress, lock


def _build(tmp: Path, config: dict[str, Any], files: Mapping[str, bytes]) -> dict[str, Any]:
    """Write a new folder's files into ``tmp``; returns its progress record."""
    (tmp / "samples").mkdir()
    (tmp / "checkpoints").mkdir()
    for rel, data in files.items():
        (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
        _io.atomic_write_bytes(tmp / rel, data)
    text = _io.json_bytes(config)
    _io.atomic_write_bytes(tmp / "config.json", text)
    record = {"config.json": sha256(text), **{rel: sha256(data) for rel, data in files.items()}}
    progress: dict[str, Any] = {
        "format": 2,
        "run_id": config["run_id"],
        "samples": 0,
        "chunks": [],
        "checkpoints": [],
        "evaluations": [],
        "files": record,
    }
    _io.atomic_write_json(tmp / "progress.json", progress)
    return progress


def _rename_into_place(tmp: Path, path: Path) -> None:
    """Move the built folder to ``path`` in one rename; a folder there already (a racing run) wins."""
    try:
        tmp.rename(path)
    except OSError as exc:
        if (path / "config.json").exists():
            raise RunError(
                f"{path} already holds a run: use --resume to continue it, or another --out"
            ) from None
        if exc.errno in (errno.ENOTEMPTY, errno.EEXIST):
            raise RunError(
                f"{path} exists and is not empty (it holds no run): choose another --out"
            ) from None
        raise RunError(f"cannot create the run folder {path}: {exc.strerror}") from None
    _io.sync_folder(path.absolute().parent)


def remove_leftovers(path: Path) -> None:
    """Remove the half-built siblings of the run folder ``path`` that killed creations left: those whose
    creator (the pid in their name) is dead, and those unlocked for a minute (a pid reused since).

    Args:
        path: the run folder (being created, or resumed).
    """
    now = time.time()
    for sibling in path.absolute().parent.glob(f".{path.name}.creating-*"):
        try:
            old = now - sibling.stat().st_mtime > LEFTOVER_AGE
        except OSError:
            continue
        dead = old or not _alive(sibling.name.rsplit("-", 2)[-2])
        if dead and sibling.is_dir() and not sibling.is_symlink() and not is_locked(sibling):
            shutil.rmtree(sibling, ignore_errors=True)


def _alive(pid: str) -> bool:
    """Whether the process ``pid`` (as a sibling's name gives it) may still be running."""
    if not pid.isdigit():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # another user's process: alive
    return True
