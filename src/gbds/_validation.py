"""Validation of array and scalar arguments, shared by every public entry point.

Each check returns the value in its canonical type or raises an :class:`~gbds.exceptions.InvalidInput`
(a :class:`~gbds.exceptions.ShapeError` or :class:`~gbds.exceptions.NonFiniteError` for arrays) whose
message names the argument.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError

__all__ = [
    "as_float",
    "as_int",
    "as_matrix",
    "as_vector",
    "positive_float",
    "probability",
    "task_dimension",
]


def as_vector(value: ArrayLike, size: int, name: str) -> NDArray[np.float64]:
    """``value`` as a finite float64 vector.

    Args:
        value: what the caller gave.
        size: the length required.
        name: the argument's name, for the message.

    Returns:
        A float64 array of shape ``(size,)`` (``value`` itself if it already is one).
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a numeric array of shape ({size},): {exc}") from None
    if arr.ndim == 1 and arr.size != size:
        raise ShapeError(f"{name} must have {size} values (shape ({size},)), got {arr.size}")
    if arr.shape != (size,):
        raise ShapeError(f"{name} must be a vector of {size} values (shape ({size},)), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        bad = np.flatnonzero(~np.isfinite(arr))
        raise NonFiniteError(f"{name} holds NaN or inf at index {', '.join(str(i) for i in bad[:5])}")
    return arr


def as_matrix(value: ArrayLike, cols: int, name: str) -> NDArray[np.float64]:
    """``value`` as a finite float64 matrix.

    Args:
        value: what the caller gave.
        cols: the number of columns required.
        name: the argument's name, for the message.

    Returns:
        A float64 array of shape ``(N, cols)``.
    """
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


def as_float(value: object, name: str, unit: str = "") -> float:
    """``value`` as a float (NaN and inf pass; see :func:`positive_float`).

    Args:
        value: what the caller gave.
        name: the argument's name, for the message.
        unit: its unit for the message, e.g. ``"m"``.

    Returns:
        ``float(value)``.
    """
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"{name} must be a number{_unit(unit)}, got {value!r}") from None


def positive_float(value: object, name: str, unit: str = "") -> float:
    """``value`` as a finite float > 0.

    Args:
        value: what the caller gave (:func:`as_float` reads it).
        name: the argument's name, for the message.
        unit: its unit for the message, e.g. ``"m"``.

    Returns:
        ``float(value)``.
    """
    v = as_float(value, name, unit)
    if not (math.isfinite(v) and v > 0.0):
        raise InvalidInput(f"{name} must be a finite number > 0{_unit(unit)}, got {value!r}")
    return v


def probability(value: object, name: str) -> float:
    """``value`` as a float in [0, 1].

    Args:
        value: what the caller gave.
        name: the argument's name, for the message.

    Returns:
        ``float(value)``.
    """
    v = as_float(value, name)
    if not 0.0 <= v <= 1.0:
        raise InvalidInput(f"{name} must be between 0 and 1, got {value!r}")
    return v


def as_int(value: object, name: str, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int within [minimum, maximum]; bools, floats and strings are refused.

    Args:
        value: what the caller gave (a Python or numpy integer).
        name: the argument's name, for the message.
        minimum: the smallest value allowed (None: no bound).
        maximum: the largest value allowed (None: no bound).

    Returns:
        ``int(value)``.
    """
    if not isinstance(value, bool) and isinstance(value, int | np.integer):
        v = int(value)
        if (minimum is None or v >= minimum) and (maximum is None or v <= maximum):
            return v
    if minimum is not None and maximum is not None:
        bound = f"from {minimum} to {maximum}"
    elif minimum is not None:
        bound = f">= {minimum}"
    elif maximum is not None:
        bound = f"<= {maximum}"
    else:
        bound = "value"
    raise InvalidInput(f"{name} must be an integer {bound}, got {value!r}")


def task_dimension(k: object, maximum: int = 3) -> int:
    """k, the task-space dimension, as an int from 1 to ``maximum``.

    Args:
        k: what the caller gave.
        maximum: the largest k the caller takes (3: positions; the local linear map takes poses, 6).

    Returns:
        ``int(k)``.
    """
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 1 <= k <= maximum:
        allowed = "1, 2 or 3" if maximum == 3 else f"from 1 to {maximum}"
        raise InvalidInput(f"task dimension k must be {allowed}, got {k!r}")
    return int(k)


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""
