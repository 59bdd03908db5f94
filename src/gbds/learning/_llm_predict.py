"""The local linear map's prediction g(x) in numba (one target or a batch), and the blend and the
nearest-prototype model it shares with the update (:mod:`gbds.learning._llm_update`).

The kernels check their arguments themselves, before changing anything, and report a bad one by a
negative return code (:mod:`gbds.learning._llm_codes`), which ``_raise_for`` turns into the exception of
the shared checks: the loop's fast path then costs no Python-side checks. They take the task dimension k
(1 to 6) explicitly and work on the query padded to the A axes of the prototype rows
(:mod:`gbds.learning._llm_grid`), one compiled version per A, chosen by the map's pad.
"""

from __future__ import annotations

import numpy as np
from numba.cpython.unsafe.tuple import tuple_setitem

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import cell_of as _cell_of
from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds.learning._llm_codes import _check_x_out
from gbds.learning._llm_grid import (
    _CELL_MARGIN,
    _GRID_LIMIT,
    MapArrays,
    Pad,
    Padded,
    with_padded,
)
from gbds.learning._llm_search import Work, _gather, _nearest, new_work


@helper
def _unit_offset(C: FloatArray, p: int, xs: Padded, inv_d: float) -> Padded:
    """(x - c_p) / d as A scalars (a tuple like xs: the loops over it unroll on registers)."""
    us = xs
    for j in range(len(xs)):
        us = tuple_setitem(us, j, (xs[j] - C[p, j]) * inv_d)  # type: ignore[call-arg]
    return us


@helper
def _local(F: FloatArray, p: int, n: int, i: int, us: Padded) -> float:
    """Joint i of prototype p's linear model, o_pi + W_p[i] . u, summed in axis order."""
    row = n + len(us) * i
    v = F[p, i]
    for j in range(len(us)):
        v += F[p, row + j] * us[j]
    return v


@helper
def _blend(
    xs: Padded,
    C: FloatArray,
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
        us = _unit_offset(C, p, xs, inv_d)
        for i in range(n):
            out[i] += b * _local(F, p, n, i, us)
    for i in range(n):
        out[i] /= s


@helper
def _linear(xs: Padded, C: FloatArray, F: FloatArray, p: int, inv_d: float, out: FloatArray) -> None:
    """out = W_p (x - c_p) / d + o_p, prototype p's linear model alone."""
    n = out.shape[0]
    us = _unit_offset(C, p, xs, inv_d)
    for i in range(n):
        out[i] = _local(F, p, n, i, us)


@helper
def _predict_row(
    x: FloatArray,
    xs: Padded,
    out: FloatArray,
    arrays: MapArrays,
    P: int,
    cells: int,
    d: float,
    cutoff: float,
    work: Work,
) -> Work:
    """out = g(x) with at least one prototype, x padded to the rows' axes (xs; :func:`with_padded` calls
    it); returns the work buffers (a new record if the neighbour buffers grew).

    x (k,) is a valid query of the map (its k fixes the rows' axes).
    """
    C, F = arrays[0], arrays[1]
    cut = cutoff * d
    cell = cut * _CELL_MARGIN
    in_grid = _cell_of(x, cell, _GRID_LIMIT, work.cell_x)
    count = 0
    s = 0.0
    far_p = _EMPTY
    far_d2 = np.inf
    if in_grid:
        count, s, work, far_p, far_d2, _ = _gather(x, xs, arrays, work, cell, cut, d)
    if count > 0:
        _blend(xs, C, F, work.idx, work.bw, count, s, 1.0 / d, out)
    else:
        p = _nearest(x, xs, arrays, P, cells, cut, in_grid, work.cell_x, far_p, far_d2)
        _linear(xs, C, F, p, 1.0 / d, out)
    return work


@entry
def _predict_kernel(
    x: FloatArray,
    k: int,
    out: FloatArray,
    pad: Pad,
    arrays: MapArrays,
    P: int,
    cells: int,
    d: float,
    cutoff: float,
) -> int:
    """out = g(x) with at least one prototype (in ``cells`` cells) of a map with task dimension k and pad
    ``pad``; 0 or the code for a bad x or out."""
    _, F, _, _, _, _, table = arrays
    code = _check_x_out(x, k, out, F.shape[1] // (len(pad) + 1))  # n: the rows are n + n A columns
    if code != 0:
        return code
    work = new_work(table.shape[1] - 1, np.int64(0))  # int64: the update's new_work, not one for 0
    with_padded(_predict_row, pad, x, (out, arrays, P, cells, d, cutoff, work))
    return 0


@entry
def _predict_batch_kernel(
    X: FloatArray, out: FloatArray, pad: Pad, arrays: MapArrays, P: int, cells: int, d: float, cutoff: float
) -> None:
    """out[r] = g(X[r]) for every row (X (N, k) checked), with at least one prototype (in ``cells`` cells)."""
    work = new_work(arrays[6].shape[1] - 1, np.int64(0))  # int64: the update's new_work, not one for 0
    for r in range(X.shape[0]):
        work = with_padded(_predict_row, pad, X[r], (out[r], arrays, P, cells, d, cutoff, work))
