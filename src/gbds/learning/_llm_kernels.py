"""The local linear map's numba kernels called from :class:`~gbds.learning.local_linear_map.LocalLinearMap`:
prediction g(x) (one target or a batch) and the online update (insertion, then the gradient step).

The kernels check their arguments themselves, before changing anything, and report a bad one by a
negative return code, which :func:`_raise_for` turns into the exception of the shared checks: the loop's
fast path then costs no Python-side checks.
"""

from __future__ import annotations

import math
from typing import NoReturn

import numpy as np

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import cell_of as _cell_of
from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds._validation import as_vector
from gbds.exceptions import InvalidInput, ShapeError
from gbds.learning._llm_grid import _AXES, _CELL_MARGIN, _GRID_LIMIT, _INSERT_LIMIT, _link, _padded
from gbds.learning._llm_search import _BUFFER, _gather, _nearest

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
        raise InvalidInput(f"x = {np.asarray(x)} lies beyond {limit:g} m from the origin (d = {d} m)")
    raise InvalidInput(f"invalid argument (kernel code {code})")


@helper
def _unit_offset(
    F: FloatArray, p: int, x0: float, x1: float, x2: float, inv_d: float
) -> tuple[float, float, float]:
    """(x - c_p) / d as three scalars."""
    return (x0 - F[p, 0]) * inv_d, (x1 - F[p, 1]) * inv_d, (x2 - F[p, 2]) * inv_d


@helper
def _local(F: FloatArray, p: int, n: int, i: int, u0: float, u1: float, u2: float) -> float:
    """Joint i of prototype p's linear model, o_pi + W_p[i] . u."""
    row = _AXES + n + _AXES * i
    return F[p, _AXES + i] + F[p, row] * u0 + F[p, row + 1] * u1 + F[p, row + 2] * u2


@helper
def _blend(
    x: FloatArray,
    F: FloatArray,
    idx: IntArray,
    bw: FloatArray,
    count: int,
    s: float,
    inv_d: float,
    out: FloatArray,
) -> None:
    """out = sum_p b_p (W_p (x - c_p) / d + o_p) / sum_p b_p over the gathered neighbours."""
    n = out.shape[0]
    x0, x1, x2 = _padded(x)
    for i in range(n):
        out[i] = 0.0
    for m in range(count):
        p = idx[m]
        b = bw[m]
        u0, u1, u2 = _unit_offset(F, p, x0, x1, x2, inv_d)
        for i in range(n):
            out[i] += b * _local(F, p, n, i, u0, u1, u2)
    for i in range(n):
        out[i] /= s


@helper
def _linear(x: FloatArray, F: FloatArray, p: int, inv_d: float, out: FloatArray) -> None:
    """out = W_p (x - c_p) / d + o_p, prototype p's linear model alone."""
    n = out.shape[0]
    x0, x1, x2 = _padded(x)
    u0, u1, u2 = _unit_offset(F, p, x0, x1, x2, inv_d)
    for i in range(n):
        out[i] = _local(F, p, n, i, u0, u1, u2)


@helper
def _predict_row(
    x: FloatArray,
    out: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    cells: int,
    d: float,
    cutoff: float,
    cell_x: IntArray,
    key: IntArray,
    idx: IntArray,
    bw: FloatArray,
) -> tuple[IntArray, FloatArray]:
    """out = g(x) with at least one prototype; returns the (possibly grown) neighbour buffers."""
    cut = cutoff * d
    cell = cut * _CELL_MARGIN
    in_grid = _cell_of(x, cell, _GRID_LIMIT, cell_x)
    count = 0
    s = 0.0
    far_p = _EMPTY
    far_d2 = np.inf
    if in_grid:
        count, s, idx, bw, far_p, far_d2, _ = _gather(
            x, F, nxt, table, cell_x, key, cell, cut * cut, 0.5 / (d * d), idx, bw
        )
    if count > 0:
        _blend(x, F, idx, bw, count, s, 1.0 / d, out)
    else:
        p = _nearest(x, F, nxt, table, cells, cut, in_grid, cell_x, far_p, far_d2)
        _linear(x, F, p, 1.0 / d, out)
    return idx, bw


@helper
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


@entry
def _predict_kernel(
    x: FloatArray,
    out: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    cells: int,
    d: float,
    cutoff: float,
) -> int:
    """out = g(x) with at least one prototype (in ``cells`` cells); 0 or the code for a bad x or out."""
    k = table.shape[1] - 1
    code = _check_x_out(x, k, out, (F.shape[1] - _AXES) // (_AXES + 1))
    if code != 0:
        return code
    cell_x = np.empty(k, dtype=np.int64)
    key = np.empty(k, dtype=np.int64)
    idx = np.empty(_BUFFER, dtype=np.int64)
    bw = np.empty(_BUFFER, dtype=np.float64)
    _predict_row(x, out, F, nxt, table, cells, d, cutoff, cell_x, key, idx, bw)
    return 0


@entry
def _predict_batch_kernel(
    X: FloatArray,
    out: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    cells: int,
    d: float,
    cutoff: float,
) -> None:
    """out[r] = g(X[r]) for every row, with at least one prototype (in ``cells`` cells)."""
    k = table.shape[1] - 1
    cell_x = np.empty(k, dtype=np.int64)
    key = np.empty(k, dtype=np.int64)
    idx = np.empty(_BUFFER, dtype=np.int64)
    bw = np.empty(_BUFFER, dtype=np.float64)
    for r in range(X.shape[0]):
        idx, bw = _predict_row(X[r], out[r], F, nxt, table, cells, d, cutoff, cell_x, key, idx, bw)


@entry
def _update_kernel(
    x: FloatArray,
    q: FloatArray,
    w: float,
    q_home: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    P: int,
    cells: int,
    d: float,
    cutoff: float,
    eta: float,
) -> int:
    """Insert a prototype at x if none is within d, then take the weighted gradient step.

    P prototypes in ``cells`` cells so far; the caller guarantees room for one more prototype in F and nxt
    and one more cell in the table (load <= 1/2). Returns 0, _INSERTED or _INSERTED_NEW_CELL, or a
    negative code for a bad argument (nothing is changed then).
    """
    k = table.shape[1] - 1
    cell_x = np.empty(k, dtype=np.int64)
    key = np.empty(k, dtype=np.int64)
    idx = np.empty(_BUFFER, dtype=np.int64)
    bw = np.empty(_BUFFER, dtype=np.float64)
    g = np.empty(q_home.shape[0], dtype=np.float64)
    code, _, _ = _update_row(
        x, q, w, q_home, F, nxt, table, P, cells, d, cutoff, eta, cell_x, key, idx, bw, g
    )
    return code


@helper
def _update_row(
    x: FloatArray,
    q: FloatArray,
    w: float,
    q_home: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    P: int,
    cells: int,
    d: float,
    cutoff: float,
    eta: float,
    cell_x: IntArray,
    key: IntArray,
    idx: IntArray,
    bw: FloatArray,
    g: FloatArray,
) -> tuple[int, IntArray, FloatArray]:
    """:func:`_update_kernel` with the caller's work buffers (cell_x, key (k,), idx, bw, g (n,)): returns
    its code and the (possibly grown) neighbour buffers."""
    k = table.shape[1] - 1
    n = q_home.shape[0]
    code = _check_vector(x, k, _BAD_X_SHAPE)
    if code == 0:
        code = _check_vector(q, n, _BAD_Q_SHAPE)
    if code != 0:
        return code, idx, bw
    if not (w >= 0.0 and math.isfinite(w)):
        return _BAD_WEIGHT, idx, bw
    cut = cutoff * d
    cell = cut * _CELL_MARGIN
    in_grid = _cell_of(x, cell, _INSERT_LIMIT, cell_x)
    if not in_grid:
        return _X_TOO_FAR, idx, bw
    inv_d = 1.0 / d
    count = 0
    s = 0.0
    near_d2 = np.inf
    far_p = _EMPTY
    far_d2 = np.inf
    p_near = _EMPTY
    if P > 0:
        count, s, idx, bw, far_p, far_d2, near_d2 = _gather(
            x, F, nxt, table, cell_x, key, cell, cut * cut, 0.5 / (d * d), idx, bw
        )
    if count > 0:
        _blend(x, F, idx, bw, count, s, inv_d, g)
    elif P > 0:
        p_near = _nearest(x, F, nxt, table, cells, cut, in_grid, cell_x, far_p, far_d2)
        _linear(x, F, p_near, inv_d, g)
    else:
        for i in range(n):
            g[i] = q_home[i]

    code = 0
    if near_d2 > d * d:
        # new prototype P at x with o = g(x), so g(x) itself does not move; W blends the neighbours' W
        for j in range(_AXES):
            F[P, j] = x[j] if j < k else 0.0
        for i in range(n):
            F[P, _AXES + i] = g[i]
        for c in range(_AXES + n, F.shape[1]):  # p_near is set only when no neighbour is within the cutoff
            F[P, c] = F[p_near, c] if p_near != _EMPTY else 0.0
        for m in range(count):
            f = bw[m] / s
            for c in range(_AXES + n, F.shape[1]):
                F[P, c] += f * F[idx[m], c]
        code = _INSERTED_NEW_CELL if _link(table, cells, nxt, cell_x, P) else _INSERTED
        idx[count] = P
        bw[count] = 1.0
        s += 1.0
        count += 1

    if w > 0.0:
        step = eta * w / s
        x0, x1, x2 = _padded(x)
        for m in range(count):
            p = idx[m]
            f = step * bw[m]
            u0, u1, u2 = _unit_offset(F, p, x0, x1, x2, inv_d)
            for i in range(n):
                fe = f * (q[i] - g[i])
                F[p, _AXES + i] += fe
                row = _AXES + n + _AXES * i
                F[p, row] += fe * u0  # a zero axis stays zero: u is 0 there
                F[p, row + 1] += fe * u1
                F[p, row + 2] += fe * u2
    return code, idx, bw
