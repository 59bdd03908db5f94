"""Atomic file writes, shared by the run folder, the learner's files, tables, figures and the viewer.

A file is written to ``NAME.tmp``, flushed to disk and renamed over ``NAME``, and the folder is synced so
that the rename itself survives a crash: a reader sees the old file or the new one, never a part. A disk
that is full (or a quota that is exhausted) gives a :class:`~gbds.exceptions.DiskFull` naming the file,
the bytes it needed and the space free, and leaves no ``.tmp`` file behind.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import shutil
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray

from gbds.exceptions import DiskFull, WriteError

__all__ = [
    "CACHE_ENV",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_npy",
    "atomic_writer",
    "cache_folder",
    "free_bytes",
    "human_bytes",
    "json_bytes",
    "npz_bytes",
    "sync_folder",
]

#: The environment variable that moves gbds's caches (ground truths, compiled kernels) elsewhere.
CACHE_ENV = "GBDS_CACHE_DIR"
#: The errors of a full disk or an exhausted quota.
_NO_SPACE = {errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)}


@contextlib.contextmanager
def atomic_writer(path: Path, size: int | None = None) -> Iterator[BinaryIO]:
    """Write ``path`` atomically through a file object: what the block writes replaces ``path`` when it
    ends, and nothing when it fails (no ``.tmp`` file is left behind).

    The temporary file ``NAME.tmp`` is created exclusively and never through a symbolic link
    (``O_CREAT | O_EXCL | O_NOFOLLOW``): one there already (left by a killed writer, or planted) is
    removed, not written through, and the rename replaces a link at ``path`` itself, never its target.

    Args:
        path: the file to (over)write.
        size: the bytes it will hold, for the message of a full disk (None: those written when it failed).

    Yields:
        The temporary file, open for binary writing.

    Raises:
        DiskFull: the disk (or the user's quota) has no room; ``path`` keeps its old content.
        WriteError: ``path`` cannot be written (its folder is missing or read-only, or it is a folder).
    """
    tmp = path.with_name(path.name + ".tmp")
    try:
        fh = os.fdopen(_create_exclusive(tmp), "wb")
    except OSError as exc:
        raise _write_error(path, exc, 0) from None
    try:
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        tmp.replace(path)  # onto a folder: IsADirectoryError
    except OSError as exc:
        error = _write_error(path, exc, size if size is not None else _written(tmp))
        tmp.unlink(missing_ok=True)
        raise error from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    sync_folder(path.parent)


def _create_exclusive(tmp: Path) -> int:
    """A new temporary file at ``tmp``, created by this call (a stale one, or a link, is removed first)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
    try:
        return os.open(tmp, flags, 0o644)
    except FileExistsError:
        tmp.unlink()  # a link is removed itself: its target is left as it is
        return os.open(tmp, flags, 0o644)


def _written(tmp: Path) -> int:
    try:
        return tmp.stat().st_size
    except OSError:
        return 0


def _write_error(path: Path, exc: OSError, size: int) -> WriteError:
    """The one-line error of a failed write of ``path`` (``size`` [B] written when it failed)."""
    if exc.errno in _NO_SPACE:
        return DiskFull(
            f"no space left to write {path}: it needs {human_bytes(size)}, {_free_text(path)} on its disk"
        )
    if path.is_dir():
        reason = "it is a folder"
    elif not path.parent.is_dir():
        reason = f"its folder {path.parent} does not exist"
    elif exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        reason = f"{path.parent} is not writable"
    else:
        reason = exc.strerror or str(exc)
    return WriteError(f"cannot write {path}: {reason}")


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (:func:`atomic_writer`); a failed write leaves no ``.tmp``
    file behind.

    Args:
        path: the file to (over)write.
        data: its new content.

    Raises:
        DiskFull: the disk (or the user's quota) has no room for it; ``path`` keeps its old content.
        WriteError: ``path`` cannot be written (its folder is missing or read-only, or it is a folder).
    """
    with atomic_writer(path, len(data)) as fh:
        fh.write(data)


def free_bytes(path: Path) -> int | None:
    """The space free on the disk that holds (or would hold) ``path``.

    Args:
        path: a file or folder; it need not exist (its nearest existing ancestor is asked).

    Returns:
        The free bytes [B] (None when the disk cannot be asked).
    """
    folder = Path(path).absolute()
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        return int(shutil.disk_usage(folder).free)
    except OSError:
        return None


def _free_text(path: Path) -> str:
    free = free_bytes(path)
    return "an unknown space is free" if free is None else f"{human_bytes(free)} are free"


def human_bytes(n: float) -> str:
    """A size as people read it: ``"512 B"``, ``"1.5 MB"``, ``"65.0 TB"`` (powers of 1000).

    Args:
        n: the size [B].

    Returns:
        The size with its unit.
    """
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    raise AssertionError("unreachable")  # pragma: no cover


def sync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable; not every platform can open a directory.

    Args:
        folder: the folder whose entries changed.
    """
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def json_bytes(obj: Any) -> bytes:
    """``obj`` as the indented JSON text :func:`atomic_write_json` writes.

    Args:
        obj: anything ``json.dumps`` takes.

    Returns:
        The file's bytes (UTF-8).
    """
    return (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode()


def atomic_write_json(path: Path, obj: Any) -> None:
    """``obj`` as indented JSON text (:func:`json_bytes`), atomically.

    Args:
        path: the file to (over)write.
        obj: anything ``json.dumps`` takes.
    """
    atomic_write_bytes(path, json_bytes(obj))


def atomic_write_npy(path: Path, array: NDArray[Any]) -> None:
    """``np.save`` of one array, atomically.

    Args:
        path: the ``.npy`` file to (over)write.
        array: the array.
    """
    buf = io.BytesIO()
    np.save(buf, array)
    atomic_write_bytes(path, buf.getvalue())


def npz_bytes(arrays: Mapping[str, NDArray[Any]]) -> bytes:
    """The bytes of an uncompressed ``.npz`` archive of ``arrays``.

    Args:
        arrays: the arrays by name.

    Returns:
        What ``np.savez`` writes.
    """
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]  # numpy's stub types **kwds as bool
    return buf.getvalue()


def cache_folder(name: str) -> Path:
    """A folder of gbds's caches: ``$GBDS_CACHE_DIR/NAME``, else ``$XDG_CACHE_HOME/gbds/NAME``, else
    ``~/.cache/gbds/NAME``.

    Args:
        name: the cache's name (``"ground_truth"``, ``"kernels"``).

    Returns:
        The folder (not created).
    """
    root = os.environ.get(CACHE_ENV)
    if root:
        return Path(root) / name
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "gbds" / name
