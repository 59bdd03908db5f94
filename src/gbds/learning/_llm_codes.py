"""The return codes of the local linear map's kernels (:mod:`gbds.learning._llm_predict`,
:mod:`gbds.learning._llm_update`), their argument checks, and the exceptions the codes stand for.

A kernel checks its arguments before it changes anything and returns a negative code for a bad one;
:func:`_raise_for` raises what the shared Python checks would have, so the loop's fast path pays for no
checks of its own.
"""

from __future__ import annotations

import math
from typing import NoReturn

import numpy as np

from gbds._numba import entry, inlined
from gbds._typing import FloatArray
from gbds._validation import as_vector
from gbds.exceptions import InvalidInput, ShapeError
from gbds.learning._llm_grid import _AXES, _INSERT_LIMIT

# Kernel return codes: >= 0 success (how the update changed the structure), < 0 which argument is bad.
_INSERTED = 1
_INSERTED_NEW_CELL = 2
_BAD_X_SHAPE = -1
_BAD_X_VALUE = -2
_BAD_Q_SHAPE = -3
_BAD_Q_VALUE = -4
_BAD_WEIGHT = -5
_X_TOO_FAR = -6
_BAD_OUT_SHAPE = -7


def _raise_for(
    code: int,
    x: FloatArray,
    k: int,
    n: int,
    d: float,
    cutoff: float,
    q: FloatArray | None = None,
    out: FloatArray | None = None,
    weight: float = 0.0,
) -> NoReturn:
    """Raise the error a kernel reported (for x and q with the messages of the shared checks).

    k task axes, n joints, radius d [m] and cutoff of the map; q, out and weight as the kernel got them.
    """
    if code in (_BAD_X_SHAPE, _BAD_X_VALUE):
        as_vector(x, k, "x")
    if code in (_BAD_Q_SHAPE, _BAD_Q_VALUE) and q is not None:
        as_vector(q, n, "q")
    if code == _BAD_OUT_SHAPE and out is not None:
        raise ShapeError(f"out must have shape ({n},), got {out.shape}")
    if code == _BAD_WEIGHT:
        raise InvalidInput(f"weight must be a finite number >= 0, got {weight!r}")
    if code == _X_TOO_FAR:
        limit = _INSERT_LIMIT * cutoff * d
        which = "x" if k <= _AXES else "the position x[:3]"
        raise InvalidInput(
            f"{which} of x = {np.asarray(x)} lies beyond {limit:g} m from the origin (d = {d} m)"
        )
    raise InvalidInput(f"invalid argument (kernel code {code})")


@inlined  # inlined: called with each code, a literal, numba would compile one version per code
def _check_vector(v: FloatArray, size: int, bad_shape: int) -> int:
    """0, or ``bad_shape`` if v is not (size,), or ``bad_shape - 1`` if it holds NaN or inf."""
    if v.shape[0] != size:
        return bad_shape
    for i in range(size):
        if not math.isfinite(v[i]):
            return bad_shape - 1
    return 0


@entry
def _check_x_out(x: FloatArray, k: int, out: FloatArray, n: int) -> int:
    """0, or the code for a bad x (k,) or out (n,)."""
    code = _check_vector(x, k, _BAD_X_SHAPE)
    if code == 0 and out.shape[0] != n:
        return _BAD_OUT_SHAPE
    return code
