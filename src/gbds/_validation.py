"""Validation of array arguments, shared by every public entry point."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds.exceptions import NonFiniteError, ShapeError


def as_vector(value: ArrayLike, size: int, name: str) -> NDArray[np.float64]:
    """``value`` as a finite float64 array of shape ``(size,)``, or a ShapeError / NonFiniteError."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric array of shape ({size},): {exc}") from None
    if arr.shape != (size,):
        raise ShapeError(f"{name} must have shape ({size},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise NonFiniteError(f"{name} holds NaN or inf: {arr}")
    return arr


def as_matrix(value: ArrayLike, cols: int, name: str) -> NDArray[np.float64]:
    """``value`` as a finite float64 array of shape ``(N, cols)``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric array of shape (N, {cols}): {exc}") from None
    if arr.ndim != 2 or arr.shape[1] != cols:
        raise ShapeError(f"{name} must have shape (N, {cols}), got {arr.shape}")
    if not np.isfinite(arr).all():
        bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
        raise NonFiniteError(f"{name} holds NaN or inf in {bad.size} rows (first: row {bad[0]})")
    return arr
