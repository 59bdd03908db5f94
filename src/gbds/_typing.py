"""Array type aliases shared by every module."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["FloatArray", "IntArray"]

#: float64 arrays: positions [m], joint values [m, rad], weights.
FloatArray = NDArray[np.float64]
#: int64 arrays: grid cells, hash tables, indices.
IntArray = NDArray[np.int64]
