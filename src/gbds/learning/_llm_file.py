"""The local linear map's model file: reading what :meth:`LocalLinearMap.save` wrote, or why not.

(:class:`~gbds.learning.local_linear_map.LocalLinearMap` is meant; moved here unchanged to keep that module
under the size limit.)
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds.exceptions import InvalidInput


def _read_model_file(path: Path) -> dict[str, NDArray[Any]]:
    """The arrays of a model file :meth:`LocalLinearMap.save` wrote, or one line saying what it is not."""
    try:
        with path.open("rb") as f:
            magic = f.read(4)
    except OSError as exc:
        why = "not found" if isinstance(exc, FileNotFoundError) else (exc.strerror or str(exc))
        raise InvalidInput(f"cannot read model file {path}: {why}") from None
    why = {b"": "it is empty", b"\x93NUM": "a single .npy array"}.get(magic, "not an .npz archive")
    state: dict[str, NDArray[Any]] = {}
    if magic == b"PK\x03\x04":
        try:
            with np.load(path, allow_pickle=False) as data:
                state = {key: data[key] for key in data.files}
            why = f"an .npz archive of other arrays: {', '.join(sorted(state)[:6]) or 'none'}"
        except ValueError as exc:  # numpy refuses object arrays without pickles
            why = "it holds Python objects" if "bject" in str(exc) else "a damaged .npz archive"
        except (OSError, EOFError, KeyError, zipfile.BadZipFile, RuntimeError):
            why = "a damaged or truncated .npz archive"
    if str(state.get("model")) != "LocalLinearMap":  # the marker state() writes
        raise InvalidInput(f"{path} is not a gbds model file ({why})")
    return state
