"""The local linear map's numba kernels called from :class:`~gbds.learning.local_linear_map.LocalLinearMap`:
prediction g(x) (one target or a batch) and the online update (insertion, then the gradient step).

The kernels check their arguments themselves, before changing anything, and report a bad one by a
negative return code (:mod:`gbds.learning._llm_codes`), which ``_raise_for`` turns into the exception of
the shared checks: the loop's fast path then costs no Python-side checks. They take the task dimension k
(1 to 6) explicitly and work on the query padded to the A axes of the prototype rows
(:mod:`gbds.learning._llm_grid`), one compiled version per A.
"""

from __future__ import annotations

import math

import numpy as np
from numba.cpython.unsafe.tuple import tuple_setitem

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import cell_of as _cell_of
from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds.learning._llm_codes import (
    _BAD_Q_SHAPE,
    _BAD_WEIGHT,
    _BAD_X_SHAPE,
    _INSERTED,
    _INSERTED_NEW_CELL,
    _X_TOO_FAR,
    _check_vector,
    _check_x_out,
)
from gbds.learning._llm_grid import (
    _AXES,
    _CELL_MARGIN,
    _GRID_LIMIT,
    _INSERT_LIMIT,
    _WIDE_AXES,
    Padded,
    _link,
    _padded,
    _padded_wide,
)
from gbds.learning._llm_search import _BUFFER, _gather, _nearest


@helper
def _unit_offset(F: FloatArray, p: int, xs: Padded, inv_d: float) -> Padded:
    """(x - c_p) / d as A scalars (a tuple like xs: the loops over it unroll on registers)."""
    us = xs
    for j in range(len(xs)):
        us = tuple_setitem(us, j, (xs[j] - F[p, j]) * inv_d)  # type: ignore[call-arg]
    return us


@helper
def _local(F: FloatArray, p: int, n: int, i: int, us: Padded) -> float:
    """Joint i of prototype p's linear model, o_pi + W_p[i] . u, summed in axis order."""
    a = len(us)
    row = a + n + a * i
    v = F[p, a + i]
    for j in range(a):
        v += F[p, row + j] * us[j]
    return v


@helper
def _blend(
    xs: Padded,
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
    for i in range(n):
        out[i] = 0.0
    for m in range(count):
        p = idx[m]
        b = bw[m]
        us = _unit_offset(F, p, xs, inv_d)
        for i in range(n):
            out[i] += b * _local(F, p, n, i, us)
    for i in range(n):
        out[i] /= s


@helper
def _linear(xs: Padded, F: FloatArray, p: int, inv_d: float, out: FloatArray) -> None:
    """out = W_p (x - c_p) / d + o_p, prototype p's linear model alone."""
    n = out.shape[0]
    us = _unit_offset(F, p, xs, inv_d)
    for i in range(n):
        out[i] = _local(F, p, n, i, us)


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
    """out = g(x) with at least one prototype; returns the (possibly grown) neighbour buffers.

    x (k,) is a valid query of the map (its k fixes the rows' axes); cell_x and key are (min(k, 3),).
    """
    if x.shape[0] <= _AXES:
        return _predict_padded(x, _padded(x), out, F, nxt, table, cells, d, cutoff, cell_x, key, idx, bw)
    return _predict_padded(x, _padded_wide(x), out, F, nxt, table, cells, d, cutoff, cell_x, key, idx, bw)


@helper
def _predict_padded(
    x: FloatArray,
    xs: Padded,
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
    """:func:`_predict_row` with x padded to the rows' axes (xs)."""
    cut = cutoff * d
    cell = cut * _CELL_MARGIN
    in_grid = _cell_of(x, cell, _GRID_LIMIT, cell_x)
    count = 0
    s = 0.0
    far_p = _EMPTY
    far_d2 = np.inf
    if in_grid:
        count, s, idx, bw, far_p, far_d2, _ = _gather(
            x, xs, F, nxt, table, cell_x, key, cell, cut * cut, 0.5 / (d * d), idx, bw
        )
    if count > 0:
        _blend(xs, F, idx, bw, count, s, 1.0 / d, out)
    else:
        p = _nearest(x, xs, F, nxt, table, cells, cut, in_grid, cell_x, far_p, far_d2)
        _linear(xs, F, p, 1.0 / d, out)
    return idx, bw


@helper
def _joints(F: FloatArray, k: int) -> int:
    """n, the joints of prototype rows F of a map with task dimension k."""
    a = _AXES if k <= _AXES else _WIDE_AXES
    return (F.shape[1] - a) // (a + 1)


@entry
def _predict_kernel(
    x: FloatArray,
    k: int,
    out: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    cells: int,
    d: float,
    cutoff: float,
) -> int:
    """out = g(x) with at least one prototype (in ``cells`` cells) of a map with task dimension k; 0 or the
    code for a bad x or out."""
    code = _check_x_out(x, k, out, _joints(F, k))
    if code != 0:
        return code
    g = table.shape[1] - 1
    cell_x = np.empty(g, dtype=np.int64)
    key = np.empty(g, dtype=np.int64)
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
    """out[r] = g(X[r]) for every row (X (N, k) checked), with at least one prototype (in ``cells`` cells)."""
    g = table.shape[1] - 1
    cell_x = np.empty(g, dtype=np.int64)
    key = np.empty(g, dtype=np.int64)
    idx = np.empty(_BUFFER, dtype=np.int64)
    bw = np.empty(_BUFFER, dtype=np.float64)
    for r in range(X.shape[0]):
        idx, bw = _predict_row(X[r], out[r], F, nxt, table, cells, d, cutoff, cell_x, key, idx, bw)


@entry
def _update_kernel(
    x: FloatArray,
    q: FloatArray,
    w: float,
    k: int,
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

    k is the map's task dimension, P prototypes in ``cells`` cells so far; the caller guarantees room for
    one more prototype in F and nxt and one more cell in the table (load <= 1/2). Returns 0, _INSERTED or
    _INSERTED_NEW_CELL, or a negative code for a bad argument (nothing is changed then).
    """
    g = table.shape[1] - 1
    cell_x = np.empty(g, dtype=np.int64)
    key = np.empty(g, dtype=np.int64)
    idx = np.empty(_BUFFER, dtype=np.int64)
    bw = np.empty(_BUFFER, dtype=np.float64)
    gx = np.empty(q_home.shape[0], dtype=np.float64)
    code, _, _ = _update_row(
        x, q, w, k, q_home, F, nxt, table, P, cells, d, cutoff, eta, cell_x, key, idx, bw, gx
    )
    return code


@helper
def _update_row(
    x: FloatArray,
    q: FloatArray,
    w: float,
    k: int,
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
    """:func:`_update_kernel` with the caller's work buffers (cell_x, key (min(k, 3),), idx, bw, g (n,)):
    returns its code and the (possibly grown) neighbour buffers."""
    n = q_home.shape[0]
    code = _check_vector(x, k, _BAD_X_SHAPE)
    if code == 0:
        code = _check_vector(q, n, _BAD_Q_SHAPE)
    if code != 0:
        return code, idx, bw
    if not (w >= 0.0 and math.isfinite(w)):
        return _BAD_WEIGHT, idx, bw
    if k <= _AXES:
        return _update_padded(
            x, _padded(x), q, w, q_home, F, nxt, table, P, cells, d, cutoff, eta, cell_x, key, idx, bw, g
        )
    return _update_padded(
        x, _padded_wide(x), q, w, q_home, F, nxt, table, P, cells, d, cutoff, eta, cell_x, key, idx, bw, g
    )


@helper
def _update_padded(
    x: FloatArray,
    xs: Padded,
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
    """:func:`_update_row` after its checks, with x padded to the rows' A axes (xs)."""
    a = len(xs)
    n = q_home.shape[0]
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
            x, xs, F, nxt, table, cell_x, key, cell, cut * cut, 0.5 / (d * d), idx, bw
        )
    if count > 0:
        _blend(xs, F, idx, bw, count, s, inv_d, g)
    elif P > 0:
        p_near = _nearest(x, xs, F, nxt, table, cells, cut, in_grid, cell_x, far_p, far_d2)
        _linear(xs, F, p_near, inv_d, g)
    else:
        for i in range(n):
            g[i] = q_home[i]

    code = 0
    if near_d2 > d * d:
        # new prototype P at x with o = g(x), so g(x) itself does not move; W blends the neighbours' W
        for j in range(a):
            F[P, j] = xs[j]
        for i in range(n):
            F[P, a + i] = g[i]
        for c in range(a + n, F.shape[1]):  # p_near is set only when no neighbour is within the cutoff
            F[P, c] = F[p_near, c] if p_near != _EMPTY else 0.0
        for m in range(count):
            f = bw[m] / s
            for c in range(a + n, F.shape[1]):
                F[P, c] += f * F[idx[m], c]
        code = _INSERTED_NEW_CELL if _link(table, cells, nxt, cell_x, P) else _INSERTED
        idx[count] = P
        bw[count] = 1.0
        s += 1.0
        count += 1

    if w > 0.0:
        step = eta * w / s
        for m in range(count):
            p = idx[m]
            f = step * bw[m]
            us = _unit_offset(F, p, xs, inv_d)
            for i in range(n):
                fe = f * (q[i] - g[i])
                F[p, a + i] += fe
                row = a + n + a * i
                for j in range(a):
                    F[p, row + j] += fe * us[j]  # a zero axis stays zero: u is 0 there
    return code, idx, bw
