"""The inverse estimate g(x*) of Goal Babbling, learned online as a local linear map (LLM).

Rolf, Steil & Gienger's Online Goal Babbling needs a regressor from task positions x [m] (k = 2 or 3 dims,
1 works too) to joint commands q (n joints, [rad] or [m]) that starts as the home posture q_home and is
trained one weighted sample at a time. :class:`InverseModel` is the interface the babbling loop uses;
:class:`LocalLinearMap` implements it with prototypes c_p on a spatial hash grid, compiled with numba so
one ``predict`` + ``update`` costs a few microseconds even with 10^5 prototypes.
"""

from __future__ import annotations

import math
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import cell_of as _cell_of
from gbds._hashgrid import claim as _claim
from gbds._hashgrid import new_table as _new_table
from gbds._hashgrid import rehash as _rehash
from gbds._hashgrid import slot as _slot
from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray, IntArray
from gbds._validation import as_matrix, as_vector
from gbds.exceptions import InvalidInput, ShapeError

__all__ = ["LocalLinearMap"]

PathLike = str | os.PathLike[str]

_F64 = np.dtype(np.float64)
#: Columns reserved per prototype for the centre, and per joint for the slopes (k <= 3, zero-padded).
_AXES = 3
#: Grid cells are this much larger than the cutoff, so that rounding in floor(x / cell) can never put a
#: prototype within the cutoff two cells away from the query (float64 error < 1e-7 cells below the limit).
_CELL_MARGIN = 1.0 + 1e-6
#: |x_j| / cell must stay below this for the grid; farther queries go straight to the pass over all cells.
_GRID_LIMIT = 2.0**30
#: Prototypes stay two cells inside the grid limit, so a query outside it has no prototype within the cutoff.
_INSERT_LIMIT = _GRID_LIMIT - 2.0
#: Probing the hash table for one cell costs about as much as this many rows of a pass over the list of
#: cells (measured), which decides when the nearest-prototype search stops growing shells of cells.
_PROBE_COST = 8
#: Closest-first picks of the nearest-prototype cell pass before it walks the remaining candidates as
#: they come (bounds its cost when many cells lie at about the same distance).
_SELECTIONS = 32
#: Initial length of the per-call neighbour buffers (grown by doubling; in 3-D the cutoff ball of the
#: default cutoff holds at most ~250 prototypes that are pairwise more than d apart).
_BUFFER = 256
_INITIAL_TABLE = 16
_STATE_VERSION = 1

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


# ---------------------------------------------------------------------------------------------------------
# numba kernels. Prototype p is row p of F = [c_p (3) | o_p (n) | W_p row-major (n, 3)], one row so that a
# kernel takes one array less (numba's call overhead grows with every array argument); axes beyond k are
# zero in c_p and W_p, so the inner loops run unrolled over three axes without branching on k (a zero axis
# adds exact zeros, and branching on k made the neighbour search 1.6x slower). nxt[p] links the
# prototypes of one grid cell, newest first. The grid over the prototypes is a gbds._hashgrid table whose
# value column holds each cell's newest prototype (or _EMPTY); its dense list of cells serves the
# nearest-prototype search. Lists only ever grow by prepending prototype P = n_prototypes, so rebuilding
# the grid by inserting 0..P-1 reproduces every list
# exactly, whatever the table size: iteration order is part of the state.
# ---------------------------------------------------------------------------------------------------------


@helper
def _link(table: IntArray, cells: int, nxt: IntArray, key: IntArray, p: int) -> bool:
    """Prepend prototype p to the list of cell ``key`` (``cells`` cells so far); True if that cell was new."""
    k = key.shape[0]
    size = table.shape[0] // 2
    s = _slot(table, key, size - 1)
    new_cell = table[s, k] == _EMPTY
    if new_cell:
        _claim(table, cells, s, key)
    nxt[p] = table[s, k]
    table[s, k] = p
    return new_cell


@entry
def _build_grid(F: FloatArray, P: int, cell: float, table: IntArray) -> tuple[IntArray, IntArray, int]:
    """Grid over the first P centres, inserted in index order into the empty ``table``.

    Returns (nxt, table, number of cells); the table is rehashed as needed.
    """
    k = table.shape[1] - 1
    nxt = np.empty(F.shape[0], dtype=np.int64)
    for p in range(F.shape[0]):
        nxt[p] = _EMPTY
    key = np.empty(k, dtype=np.int64)
    cells = 0
    for p in range(P):
        if 2 * (cells + 1) > table.shape[0] // 2:
            table = _rehash(table, cells, table.shape[0])
        for j in range(k):
            key[j] = math.floor(F[p, j] / cell)
        cells += _link(table, cells, nxt, key, p)
    return nxt, table, cells


@helper
def _padded(x: FloatArray) -> tuple[float, float, float]:
    """x (k <= 3,) as three scalars, zero-padded: the distance loops then run unrolled on registers."""
    k = x.shape[0]
    return x[0], x[1] if k > 1 else 0.0, x[2] if k > 2 else 0.0


@helper
def _dist2(F: FloatArray, p: int, x0: float, x1: float, x2: float) -> float:
    """|x - c_p|^2, summed over the axes in order."""
    a = x0 - F[p, 0]
    b = x1 - F[p, 1]
    c = x2 - F[p, 2]
    return a * a + b * b + c * c


@helper
def _neighbour_gap2(x: FloatArray, cell_x: IntArray, key: IntArray, cell: float) -> float:
    """Squared distance from x (in cell ``cell_x``) to the box of the adjacent cell ``key``."""
    gap2 = 0.0
    for j in range(key.shape[0]):
        if key[j] < cell_x[j]:
            gap = x[j] - cell_x[j] * cell
            gap2 += gap * gap
        elif key[j] > cell_x[j]:
            gap = key[j] * cell - x[j]
            gap2 += gap * gap
    return gap2


@helper
def _scan(
    x: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    cell_x: IntArray,
    key: IntArray,
    cell: float,
    cut2: float,
    half_inv_d2: float,
    idx: IntArray,
    bw: FloatArray,
) -> tuple[int, float, int, float, float]:
    """Prototypes within the cutoff of x, from the 3^k cells around x's cell ``cell_x``, in grid order.

    Cells whose box lies farther than one cell width from x are skipped (a quarter of them in 3-D; the
    cell is wider than the cutoff, so rounding cannot skip a neighbour). Stores the first len(idx)
    neighbours and their responsibilities b_p in idx, bw (never growing them here: reassigning the buffers
    inside this loop makes numba's code several times slower) and returns (count, sum of b, nearest
    prototype outside the cutoff among those seen, its squared distance, smallest squared distance inside).
    """
    k = key.shape[0]
    mask = table.shape[0] // 2 - 1
    room = idx.shape[0]
    reach2 = cell * cell
    count = 0
    s = 0.0
    far_p = _EMPTY
    far_d2 = np.inf
    near_d2 = np.inf
    x0, x1, x2 = _padded(x)
    for j in range(k):
        key[j] = cell_x[j] - 1
    for _ in range(3**k):
        if _neighbour_gap2(x, cell_x, key, cell) <= reach2:
            p = table[_slot(table, key, mask), k]
            while p != _EMPTY:
                d2 = _dist2(F, p, x0, x1, x2)
                if d2 <= cut2:
                    b = math.exp(-d2 * half_inv_d2)
                    if count < room:
                        idx[count] = p
                        bw[count] = b
                    s += b
                    count += 1
                    near_d2 = min(near_d2, d2)
                elif d2 < far_d2 or (d2 == far_d2 and p < far_p):
                    far_p = p
                    far_d2 = d2
                p = nxt[p]
        for j in range(k):  # odometer over the offsets -1, 0, 1 per axis
            if key[j] <= cell_x[j]:
                key[j] += 1
                break
            key[j] = cell_x[j] - 1
    return count, s, far_p, far_d2, near_d2


@helper
def _gather(
    x: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    cell_x: IntArray,
    key: IntArray,
    cell: float,
    cut2: float,
    half_inv_d2: float,
    idx: IntArray,
    bw: FloatArray,
) -> tuple[int, float, IntArray, FloatArray, int, float, float]:
    """:func:`_scan` into buffers with room for every neighbour and one more: (count, sum b, idx, bw, ...)."""
    count, s, far_p, far_d2, near_d2 = _scan(x, F, nxt, table, cell_x, key, cell, cut2, half_inv_d2, idx, bw)
    if count >= idx.shape[0]:
        idx = np.empty(2 * count, dtype=np.int64)
        bw = np.empty(2 * count, dtype=np.float64)
        count, s, far_p, far_d2, near_d2 = _scan(
            x, F, nxt, table, cell_x, key, cell, cut2, half_inv_d2, idx, bw
        )
    return count, s, idx, bw, far_p, far_d2, near_d2


@helper
def _closer_in_cell(
    x: FloatArray, F: FloatArray, nxt: IntArray, p: int, best_p: int, best_d2: float
) -> tuple[int, float]:
    """Nearest of (best_p, the list starting at p); ties go to the lower index so every search agrees."""
    x0, x1, x2 = _padded(x)
    while p != _EMPTY:
        d2 = _dist2(F, p, x0, x1, x2)
        if best_p == _EMPTY or d2 < best_d2 or (d2 == best_d2 and p < best_p):
            best_p = p
            best_d2 = d2
        p = nxt[p]
    return best_p, best_d2


@inlined
def _box_gap2(x: FloatArray, table: IntArray, row: int, cell: float) -> float:
    """Squared distance from x to the box of the cell in ``row``, shrunk by a rounding allowance."""
    slack = (_CELL_MARGIN - 1.0) * cell
    gap2 = 0.0
    for j in range(x.shape[0]):  # branch-free: this runs once per occupied cell
        lo = table[row, j] * cell
        gap = max(max(lo - x[j], x[j] - lo - cell) - slack, 0.0)
        gap2 += gap * gap
    return gap2


@helper
def _nearest(
    x: FloatArray,
    F: FloatArray,
    nxt: IntArray,
    table: IntArray,
    cells: int,
    cut: float,
    in_grid: bool,
    cell_x: IntArray,
    best_p: int,
    best_d2: float,
) -> int:
    """Index of the prototype nearest to x (at least one exists), given the best one :func:`_scan` saw.

    First searches shells of cells of growing Chebyshev radius r around cell_x (a prototype in shell r + 1
    or beyond is farther than r * cut from x), while that is cheaper than a pass over the list of cells;
    that pass walks the cell whose box is closest to x, then every cell whose box could hold a closer one.
    """
    k = x.shape[0]
    size = table.shape[0] // 2
    mask = size - 1
    cell = cut * _CELL_MARGIN
    if in_grid:
        key = np.empty(k, dtype=np.int64)
        off = np.empty(k, dtype=np.int64)
        r = 0
        while True:
            # every prototype not seen yet lies in shell r + 1 or beyond
            if best_p != _EMPTY and best_d2 <= (r * cut) ** 2:
                return best_p
            r += 1
            if _PROBE_COST * (2 * r + 1) ** k > cells:
                break
            # offsets of the first k-1 axes run over [-r, r]; the last axis only over {-r, r} unless one of
            # the others already sits on the shell
            for j in range(k - 1):
                off[j] = -r
            while True:
                on_shell = False
                for j in range(k - 1):
                    if abs(off[j]) == r:
                        on_shell = True
                step = 1 if on_shell else 2 * r
                for j in range(k - 1):
                    key[j] = cell_x[j] + off[j]
                last = -r
                while last <= r:
                    key[k - 1] = cell_x[k - 1] + last
                    # _scan walked the cells of shell 1 that it did not skip
                    if r > 1 or _neighbour_gap2(x, cell_x, key, cell) > cell * cell:
                        head = table[_slot(table, key, mask), k]
                        best_p, best_d2 = _closer_in_cell(x, F, nxt, head, best_p, best_d2)
                    last += step
                j = 0
                while j < k - 1 and off[j] == r:
                    off[j] = -r
                    j += 1
                if j == k - 1:
                    break
                off[j] += 1
    gaps = np.empty(cells, dtype=np.float64)
    closest = 0
    for i in range(cells):
        gaps[i] = _box_gap2(x, table, size + i, cell)
        if gaps[i] < gaps[closest]:
            closest = i
    best_p, best_d2 = _closer_in_cell(x, F, nxt, table[table[size + closest, k], k], best_p, best_d2)
    # the cells that could still hold a closer prototype, walked closest box first: best_d2 then soon
    # drops below the remaining gaps (after _SELECTIONS picks, the rest is walked in any order)
    todo = np.empty(cells, dtype=np.int64)
    m = 0
    for i in range(cells):
        if i != closest and gaps[i] <= best_d2:
            todo[m] = i
            m += 1
    picks = 0
    while m > 0:
        j = 0
        closest_first = picks < _SELECTIONS
        if closest_first:
            for t in range(1, m):
                if gaps[todo[t]] < gaps[todo[j]]:
                    j = t
            picks += 1
        i = todo[j]
        m -= 1
        todo[j] = todo[m]
        if gaps[i] <= best_d2:
            best_p, best_d2 = _closer_in_cell(x, F, nxt, table[table[size + i, k], k], best_p, best_d2)
        elif closest_first:  # the closest remaining box is already too far
            break
    return best_p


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
    n = q_home.shape[0]
    code = _check_vector(x, k, _BAD_X_SHAPE)
    if code == 0:
        code = _check_vector(q, n, _BAD_Q_SHAPE)
    if code != 0:
        return code
    if not (w >= 0.0 and math.isfinite(w)):
        return _BAD_WEIGHT
    cut = cutoff * d
    cell = cut * _CELL_MARGIN
    cell_x = np.empty(k, dtype=np.int64)
    in_grid = _cell_of(x, cell, _INSERT_LIMIT, cell_x)
    if not in_grid:
        return _X_TOO_FAR
    inv_d = 1.0 / d
    key = np.empty(k, dtype=np.int64)
    idx = np.empty(_BUFFER, dtype=np.int64)
    bw = np.empty(_BUFFER, dtype=np.float64)
    g = np.empty(n, dtype=np.float64)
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
    return code


# ---------------------------------------------------------------------------------------------------------


def _number(value: float, name: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name} must be a number, got {value!r}") from None


def _positive(value: float, name: str) -> float:
    v = _number(value, name)
    if not (math.isfinite(v) and v > 0.0):
        raise InvalidInput(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _writable_c(a: FloatArray) -> bool:
    flags = a.flags
    return bool(flags.writeable and flags.c_contiguous)


def _fast_vector(value: ArrayLike, size: int, name: str) -> FloatArray:
    """``value`` unchanged if the kernels can take it as is (they check length and finiteness)."""
    if type(value) is np.ndarray and value.dtype is _F64 and value.ndim == 1 and value.flags.c_contiguous:
        return value
    return np.ascontiguousarray(as_vector(value, size, name))


class LocalLinearMap:
    """Local linear map g(x*) of Online Goal Babbling (Rolf, Steil & Gienger).

    Prototypes c_p (k,) [m] each hold a linear model q ~ W_p (x - c_p) / d + o_p; W is in joint units per
    radius d, so that offsets and slopes learn at the same speed with one learning rate eta (for the plain
    gradient on a slope per metre a prototype would learn ~1/d^2 slower). The output is the blend

        g(x) = sum_p b_p (W_p (x - c_p) / d + o_p) / sum_p b_p,   b_p = exp(-|x - c_p|^2 / (2 d^2)),

    over the prototypes within ``cutoff * d`` of x. With none there, the nearest prototype's linear model is
    extrapolated alone (this is what makes targets far from everything seen fail, as in the paper); with no
    prototype at all, g(x) = q_home.

    :meth:`update` (x, q, w) first inserts a prototype at c = x if none lies within d of x, whatever the
    weight (the map's coverage follows the observed positions only): o = g(x) and W = the b-weighted mean of
    the neighbours' W (the nearest one's W if none is within the cutoff, zero for the first prototype), so
    g(x) does not jump (g changes near x by the mismatch of the new and the blended linear models). Then, if
    w > 0, it takes the exact gradient step on w/2 |q - g(x)|^2 over every prototype within the cutoff:
    with e = q - g(x) and psi_p = b_p / sum b,

        o_p += eta w psi_p e,     W_p += eta w psi_p e ((x - c_p) / d)^T.

    This moves g(x) by eta w S e with S = sum_p psi_p^2 (1 + |x - c_p|^2 / d^2) <= 1 + cutoff^2, so the
    error at x shrinks without overshoot while eta w (1 + cutoff^2) <= 1 (w <= 1 for the defaults) and
    cannot grow while eta w (1 + cutoff^2) < 2. A cap on eta w or normalising by S (NLMS) would make larger
    weights safe too, but would change the paper's learning dynamics, so the step is left plain.

    Speed: prototypes live in preallocated arrays doubled when full, on a spatial hash grid of cells
    ``cutoff * d`` wide, so a query only looks at the 3^k cells around it; the nearest-prototype fallback
    searches growing shells of cells, and past a few shells passes over the list of occupied cells instead.
    Everything runs in numba without fastmath: the same calls give bit-identical results, also after
    :meth:`state` / :meth:`from_state` or :meth:`save` / :meth:`load`. The fast paths for the babbling
    loop are :meth:`predict_into` and :meth:`update_unchecked`.

    Args:
        q_home: home posture (n,), the initial g everywhere.
        n_inputs: k, the task-space dimension (1 to 3).
        radius: d [m], prototype spacing and width of the responsibilities.
        learning_rate: eta > 0.
        cutoff: neighbours count within ``cutoff * d``; 1 to 10 (at least d, so that the insertion test
            sees every prototype within d; at most 10, so that b_p >= exp(-50) never underflows).
        initial_capacity: prototypes allocated up front (grown by doubling).
    """

    def __init__(
        self,
        q_home: ArrayLike,
        n_inputs: int,
        radius: float = 0.03,
        learning_rate: float = 0.1,
        cutoff: float = 3.0,
        initial_capacity: int = 1024,
    ) -> None:
        try:
            shape = np.shape(q_home)
        except ValueError as exc:
            raise ShapeError(f"q_home must be a vector (n,): {exc}") from None
        if len(shape) != 1 or shape[0] < 1:
            raise ShapeError(f"q_home must be a non-empty vector (n,), got shape {shape}")
        self._q_home = np.array(as_vector(q_home, shape[0], "q_home"), order="C")
        if isinstance(n_inputs, bool) or not isinstance(n_inputs, int | np.integer) or not 1 <= n_inputs <= 3:
            raise InvalidInput(f"n_inputs must be 1, 2 or 3, got {n_inputs!r}")
        if isinstance(initial_capacity, bool) or not isinstance(initial_capacity, int | np.integer):
            raise InvalidInput(f"initial_capacity must be an integer >= 1, got {initial_capacity!r}")
        if initial_capacity < 1:
            raise InvalidInput(f"initial_capacity must be an integer >= 1, got {initial_capacity!r}")
        self._k = int(n_inputs)
        self._d = _positive(radius, "radius")
        self._eta = _positive(learning_rate, "learning_rate")
        self._cutoff = _number(cutoff, "cutoff")
        if not 1.0 <= self._cutoff <= 10.0:
            raise InvalidInput(f"cutoff must be between 1 and 10 (in units of the radius), got {cutoff!r}")
        n = self._q_home.shape[0]
        cap = int(initial_capacity)
        self._F = np.zeros((cap, _AXES + n + n * _AXES))
        self._nxt = np.full(cap, _EMPTY, dtype=np.int64)
        self._table = _new_table(_INITIAL_TABLE, self._k)
        self._n = 0
        self._cells = 0

    # --- properties -----------------------------------------------------------------------------------

    @property
    def n_inputs(self) -> int:
        """k, the task-space dimension."""
        return self._k

    @property
    def n_outputs(self) -> int:
        """n, the number of joints."""
        return int(self._q_home.shape[0])

    @property
    def n_prototypes(self) -> int:
        """P, the number of prototypes."""
        return self._n

    @property
    def centres(self) -> FloatArray:
        """Prototype centres c_p (P, k) [m], a read-only view in insertion order."""
        view = self._F[: self._n, : self._k]
        view.flags.writeable = False
        return view

    @property
    def radius(self) -> float:
        """d [m]."""
        return self._d

    @property
    def learning_rate(self) -> float:
        """eta."""
        return self._eta

    @property
    def cutoff(self) -> float:
        """Neighbour cutoff in units of d."""
        return self._cutoff

    @property
    def q_home(self) -> FloatArray:
        """Home posture (n,), a copy."""
        return self._q_home.copy()

    # --- prediction -------------------------------------------------------------------------------------

    def predict(self, x: ArrayLike) -> FloatArray:
        """g(x) (n,) for one target x (k,) [m]."""
        out = np.empty(self._q_home.shape[0])
        self.predict_into(x, out)
        return out

    def predict_into(self, x: ArrayLike, out: FloatArray) -> FloatArray:
        """Write g(x) into ``out`` (float64, (n,)) and return it: the allocation-free path of the loop."""
        if type(out) is not np.ndarray or out.dtype is not _F64 or not _writable_c(out):
            raise InvalidInput("out must be a writable, C-contiguous float64 numpy array of shape (n,)")
        xv = _fast_vector(x, self._k, "x")
        if self._n == 0:  # the kernels assume P >= 1
            code = _check_x_out(xv, self._k, out, self._q_home.shape[0])
            if code == 0:
                out[:] = self._q_home
        else:
            code = _predict_kernel(
                xv, out, self._F, self._nxt, self._table, self._cells, self._d, self._cutoff
            )
        if code != 0:
            self._raise_for(code, xv, out=out)
        return out

    def predict_batch(self, X: ArrayLike) -> FloatArray:
        """g for each row of X (N, k) [m]: (N, n)."""
        Xv = np.ascontiguousarray(as_matrix(X, self._k, "X"))
        if self._n == 0:
            return np.tile(self._q_home, (Xv.shape[0], 1))
        out = np.empty((Xv.shape[0], self._q_home.shape[0]))
        _predict_batch_kernel(Xv, out, self._F, self._nxt, self._table, self._cells, self._d, self._cutoff)
        return out

    # --- learning ---------------------------------------------------------------------------------------

    def update(self, x: ArrayLike, q: ArrayLike, weight: float) -> None:
        """One online step on the observed position x (k,) [m], reached by the command q (n,), weight >= 0."""
        w = _number(weight, "weight")
        if not (math.isfinite(w) and w >= 0.0):
            raise InvalidInput(f"weight must be a finite number >= 0, got {weight!r}")
        self.update_unchecked(_fast_vector(x, self._k, "x"), _fast_vector(q, self._q_home.shape[0], "q"), w)

    def update_unchecked(self, x: FloatArray, q: FloatArray, weight: float) -> None:
        """:meth:`update` for C-contiguous float64 vectors and a float weight, without Python-side checks.

        The kernel still rejects wrong lengths, NaN/inf and negative weights before changing anything.
        """
        if self._n == self._F.shape[0]:
            self._grow()
        if 4 * (self._cells + 1) > self._table.shape[0]:  # hash load <= 1/2 (the table has 2 * size rows)
            self._table = _rehash(self._table, self._cells, self._table.shape[0])
        code = _update_kernel(
            x,
            q,
            weight,
            self._q_home,
            self._F,
            self._nxt,
            self._table,
            self._n,
            self._cells,
            self._d,
            self._cutoff,
            self._eta,
        )
        if code > 0:
            self._n += 1
            if code == _INSERTED_NEW_CELL:
                self._cells += 1
        elif code < 0:
            self._raise_for(code, x, q=q, weight=weight)

    def _grow(self) -> None:
        """Double the prototype capacity (copying: the kernels need contiguous arrays)."""
        cap = 2 * self._F.shape[0]
        F = np.zeros((cap, self._F.shape[1]))
        nxt = np.full(cap, _EMPTY, dtype=np.int64)
        F[: self._n] = self._F[: self._n]
        nxt[: self._n] = self._nxt[: self._n]
        self._F, self._nxt = F, nxt

    def _raise_for(
        self,
        code: int,
        x: FloatArray,
        q: FloatArray | None = None,
        out: FloatArray | None = None,
        weight: float = 0.0,
    ) -> None:
        """Raise the error a kernel reported (for x and q with the messages of the shared checks)."""
        n = self._q_home.shape[0]
        if code in (_BAD_X_SHAPE, _BAD_X_VALUE):
            as_vector(x, self._k, "x")
        if code in (_BAD_Q_SHAPE, _BAD_Q_VALUE) and q is not None:
            as_vector(q, n, "q")
        if code == _BAD_OUT_SHAPE and out is not None:
            raise ShapeError(f"out must have shape ({n},), got {out.shape}")
        if code == _BAD_WEIGHT:
            raise InvalidInput(f"weight must be a finite number >= 0, got {weight!r}")
        if code == _X_TOO_FAR:
            limit = _INSERT_LIMIT * self._cutoff * self._d
            raise InvalidInput(
                f"x = {np.asarray(x)} lies beyond {limit:g} m from the origin (d = {self._d} m)"
            )
        raise InvalidInput(f"invalid argument (kernel code {code})")

    # --- persistence -----------------------------------------------------------------------------------

    def state(self) -> dict[str, NDArray[Any]]:
        """Copies of everything needed to continue bit for bit (scalars as 0-d arrays).

        Keys: model, version, q_home (n,), n_inputs, radius, learning_rate, cutoff, centres (P, k),
        offsets o (P, n), slopes W (P, n, k). The grid is rebuilt from the centres in index order, which
        reproduces its iteration order.
        """
        n, k, P = self._q_home.shape[0], self._k, self._n
        return {
            "model": np.array("LocalLinearMap"),
            "version": np.array(_STATE_VERSION, dtype=np.int64),
            "q_home": self._q_home.copy(),
            "n_inputs": np.array(k, dtype=np.int64),
            "radius": np.array(self._d),
            "learning_rate": np.array(self._eta),
            "cutoff": np.array(self._cutoff),
            "centres": self._F[:P, :k].copy(),
            "offsets": self._F[:P, _AXES : _AXES + n].copy(),
            "slopes": self._F[:P, _AXES + n :].reshape(P, n, _AXES)[:, :, :k].copy(),
        }

    @classmethod
    def from_state(cls, state: Mapping[str, ArrayLike]) -> Self:
        """The model :meth:`state` described; InvalidInput if keys are missing or arrays inconsistent."""
        required = (
            "model",
            "version",
            "q_home",
            "n_inputs",
            "radius",
            "learning_rate",
            "cutoff",
            "centres",
            "offsets",
            "slopes",
        )
        missing = [key for key in required if key not in state]
        if missing:
            raise InvalidInput(f"model state lacks {', '.join(missing)}")
        if str(np.asarray(state["model"])) != "LocalLinearMap":
            raise InvalidInput(f"model state is for {np.asarray(state['model'])!s}, not LocalLinearMap")
        scalars = {}
        for key in ("version", "n_inputs", "radius", "learning_rate", "cutoff"):
            value = np.asarray(state[key])
            if value.shape != () or value.dtype.kind not in "iuf":
                raise InvalidInput(f"model state {key} must be a number, got {value!r}")
            scalars[key] = value.item()
        if scalars["version"] != _STATE_VERSION:
            raise InvalidInput(
                f"model state version {scalars['version']} is not supported (expected {_STATE_VERSION})"
            )
        model = cls(
            state["q_home"],
            scalars["n_inputs"],
            radius=scalars["radius"],
            learning_rate=scalars["learning_rate"],
            cutoff=scalars["cutoff"],
        )
        n, k = model.n_outputs, model.n_inputs
        try:
            C = as_matrix(state["centres"], k, "centres")
            P = C.shape[0]
            offsets = as_matrix(state["offsets"], n, "offsets")
            slopes = np.asarray(state["slopes"], dtype=np.float64)
        except (InvalidInput, TypeError, ValueError) as exc:
            raise InvalidInput(f"model state: {exc}") from None
        if offsets.shape[0] != P or slopes.shape != (P, n, k):
            raise InvalidInput(
                f"model state arrays disagree: centres {C.shape}, offsets {offsets.shape}, slopes "
                f"{slopes.shape} (expected ({P}, {n}, {k}))"
            )
        if not np.isfinite(slopes).all():
            raise InvalidInput("model state slopes hold NaN or inf")
        cell = model._cutoff * model._d * _CELL_MARGIN
        if P and not (np.abs(C) / cell < _INSERT_LIMIT).all():
            raise InvalidInput("model state centres lie too far from the origin for the radius")
        cap = P + max(_INITIAL_TABLE, P // 2)
        model._F = np.zeros((cap, _AXES + n + n * _AXES))
        model._F[:P, :k] = C
        model._F[:P, _AXES : _AXES + n] = offsets
        padded = np.zeros((P, n, _AXES))
        padded[:, :, :k] = slopes
        model._F[:P, _AXES + n :] = padded.reshape(P, n * _AXES)
        model._nxt, model._table, model._cells = _build_grid(model._F, P, cell, _new_table(_INITIAL_TABLE, k))
        model._n = P
        return model

    def save(self, path: PathLike) -> None:
        """Write :meth:`state` to ``path`` (npz) atomically: a ``.tmp`` sibling, fsync, then rename."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        try:
            with tmp.open("wb") as f:
                np.savez(f, **self.state())  # type: ignore[arg-type]  # numpy's stub types **kwds as bool
                f.flush()
                os.fsync(f.fileno())
            tmp.replace(path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        try:  # make the rename itself durable; not every platform can open a directory
            fd = os.open(path.parent, os.O_RDONLY)
        except OSError:
            return
        try:
            os.fsync(fd)
        finally:
            os.close(fd)

    @classmethod
    def load(cls, path: PathLike) -> Self:
        """The model :meth:`save` wrote to ``path``; InvalidInput naming the file if it is unusable."""
        path = Path(path)
        try:
            data = np.load(path, allow_pickle=False)
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise ValueError("not an npz archive")
            with data:
                state = {key: data[key] for key in data.files}
        except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile) as exc:
            raise InvalidInput(f"cannot read model file {path}: {exc}") from None
        try:
            return cls.from_state(state)
        except InvalidInput as exc:
            raise InvalidInput(f"model file {path} is unusable: {exc}") from None
