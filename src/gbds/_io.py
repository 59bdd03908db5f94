"""Atomic file writes, shared by the run folder, the learner's files, tables, figures and the viewer.

A file is written to ``NAME.tmp``, flushed to disk and renamed over ``NAME``, and the folder is synced so
that the rename itself survives a crash: a reader sees the old file or the new one, never a part.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["atomic_write_bytes", "atomic_write_json", "atomic_write_npy", "npz_bytes"]


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically; a failed write leaves no ``.tmp`` file behind.

    Args:
        path: the file to (over)write.
        data: its new content.
    """
    tmp = path.with_name(path.name + ".tmp")
    try:
        with tmp.open("wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _sync_folder(path.parent)


def _sync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable; not every platform can open a directory."""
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


def atomic_write_json(path: Path, obj: Any) -> None:
    """``obj`` as indented JSON text, atomically.

    Args:
        path: the file to (over)write.
        obj: anything ``json.dumps`` takes.
    """
    atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode())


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
