"""The local linear map's online update in numba: insertion of a prototype, then the gradient step.

The kernel checks its arguments itself, before changing anything, and reports a bad one by a negative
return code (:mod:`gbds.learning._llm_codes`), as the prediction's do (:mod:`gbds.learning._llm_predict`).
"""

from __future__ import annotations

import math

import numpy as np

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import cell_of as _cell_of
from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray
from gbds.learning._llm_codes import (
    _BAD_Q_SHAPE,
    _BAD_WEIGHT,
    _BAD_X_SHAPE,
    _INSERTED,
    _INSERTED_NEW_CELL,
    _X_TOO_FAR,
    _check_vector,
)
from gbds.learning._llm_forest import forest_insert
from gbds.learning._llm_grid import (
    _AXES,
    _CELL_MARGIN,
    _INSERT_LIMIT,
    MapArrays,
    Pad,
    Padded,
    _link,
    with_padded,
)
from gbds.learning._llm_predict import _blend, _linear, _unit_offset
from gbds.learning._llm_search import Work, _gather, _nearest, new_work


@entry
def _update_kernel(
    x: FloatArray,
    q: FloatArray,
    w: float,
    k: int,
    pad: Pad,
    q_home: FloatArray,
    arrays: MapArrays,
    P: int,
    cells: int,
    d: float,
    cutoff: float,
    eta: float,
) -> int:
    """Insert a prototype at x if none is within d, then take the weighted gradient step.

    k is the map's task dimension and ``pad`` its pad, P prototypes in ``cells`` cells so far; the caller
    guarantees room for one more prototype in C and F, one more bucket in links and slots and one more cell
    in the table (load <= 1/2). Returns 0, _INSERTED or _INSERTED_NEW_CELL, or a negative code for a bad
    argument (nothing is changed then).
    """
    work = new_work(arrays[6].shape[1] - 1, q_home.shape[0])  # the table's grid dimension
    code, _ = _update_row(x, q, w, k, pad, q_home, arrays, P, cells, d, cutoff, eta, work)
    return code


@inlined
def _update_row(
    x: FloatArray,
    q: FloatArray,
    w: float,
    k: int,
    pad: Pad,
    q_home: FloatArray,
    arrays: MapArrays,
    P: int,
    cells: int,
    d: float,
    cutoff: float,
    eta: float,
    work: Work,
) -> tuple[int, Work]:
    """:func:`_update_kernel` with the caller's work buffers: returns its code and the buffers (a new
    record if the neighbour buffers grew)."""
    code = _check_vector(x, k, _BAD_X_SHAPE)
    if code == 0:
        code = _check_vector(q, q_home.shape[0], _BAD_Q_SHAPE)
    if code != 0:
        return code, work
    if not (w >= 0.0 and math.isfinite(w)):
        return _BAD_WEIGHT, work
    return with_padded(_update_padded, pad, x, (q, w, q_home, arrays, P, cells, d, cutoff, eta, work))


@helper
def _update_padded(
    x: FloatArray,
    xs: Padded,
    q: FloatArray,
    w: float,
    q_home: FloatArray,
    arrays: MapArrays,
    P: int,
    cells: int,
    d: float,
    cutoff: float,
    eta: float,
    work: Work,
) -> tuple[int, Work]:
    """:func:`_update_row` after its checks, with x padded to the rows' A axes (xs)."""
    C, F, links, slots, kd_order, kd_rows, table = arrays
    a = len(xs)
    n = q_home.shape[0]
    cut = cutoff * d
    cell = cut * _CELL_MARGIN
    in_grid = _cell_of(x, cell, _INSERT_LIMIT, work.cell_x)
    if not in_grid:
        return _X_TOO_FAR, work
    inv_d = 1.0 / d
    count = 0
    s = 0.0
    near_d2 = np.inf
    far_p = _EMPTY
    far_d2 = np.inf
    p_near = _EMPTY
    if P > 0:
        count, s, work, far_p, far_d2, near_d2 = _gather(x, xs, arrays, work, cell, cut, d)
    idx, bw, g = work.idx, work.bw, work.g
    if count > 0:
        _blend(xs, C, F, idx, bw, count, s, inv_d, g)
    elif P > 0:
        p_near = _nearest(x, xs, arrays, P, cells, cut, in_grid, work.cell_x, far_p, far_d2)
        _linear(xs, C, F, p_near, inv_d, g)
    else:
        for i in range(n):
            g[i] = q_home[i]

    code = 0
    if near_d2 > d * d:
        # new prototype P at x with o = g(x), so g(x) itself does not move; W blends the neighbours' W
        for j in range(a):
            C[P, j] = xs[j]
        for i in range(n):
            F[P, i] = g[i]
        for c in range(n, F.shape[1]):  # p_near is set only when no neighbour is within the cutoff
            F[P, c] = F[p_near, c] if p_near != _EMPTY else 0.0
        for m in range(count):
            f = bw[m] / s
            for c in range(n, F.shape[1]):
                F[P, c] += f * F[idx[m], c]
        code = _INSERTED_NEW_CELL if _link(table, cells, links, slots, work.cell_x, C, P) else _INSERTED
        if a > _AXES:
            forest_insert(C, kd_order, kd_rows, P + 1)
        idx[count] = P
        bw[count] = 1.0
        s += 1.0
        count += 1

    if w > 0.0:
        step = eta * w / s
        for m in range(count):
            p = idx[m]
            f = step * bw[m]
            us = _unit_offset(C, p, xs, inv_d)
            for i in range(n):
                fe = f * (q[i] - g[i])
                F[p, i] += fe
                row = n + a * i
                for j in range(a):
                    F[p, row + j] += fe * us[j]  # a zero axis stays zero: u is 0 there
    return code, work
