"""A model file that deflates a few megabytes into gigabytes: the bounded read of model files is tested
with it (tests/test_model_file.py) and measured on the issue's 3 GiB (scripts/bad_inputs.py)."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np


def deflate_bomb(
    source: Path, out: Path, size: int, shape: tuple[int, ...] | None = None, level: int = 9
) -> Path:
    """A copy of a model file with one more entry, ``padding.npy``, deflated.

    Args:
        source: the model file copied.
        out: the file written.
        size: the zero bytes after the entry's ``.npy`` header (3 GiB: 3.2 MB at level 9, ~1 min).
        shape: the float64 shape the header declares (default: ``size`` bytes of them; another one lies).
        level: the deflate level.

    Returns:
        ``out``.
    """
    header = io.BytesIO()
    declared = shape if shape is not None else (size // 8,)
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": declared})
    deflated = zipfile.ZIP_DEFLATED
    with zipfile.ZipFile(source) as z, zipfile.ZipFile(out, "w", deflated, compresslevel=level) as o:
        for info in z.infolist():
            o.writestr(info.filename, z.read(info.filename))
        with o.open("padding.npy", "w", force_zip64=True) as f:
            f.write(header.getvalue())
            chunk = bytes(1 << 24)
            for start in range(0, size, len(chunk)):
                f.write(chunk[: min(len(chunk), size - start)])
    return out
