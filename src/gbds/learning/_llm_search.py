"""The local linear map's neighbour searches: the prototypes within the cutoff of a query, and the nearest.

A query x looks at the 3^g grid cells around its own (cells are wider than the cutoff ``cutoff * d``; g =
min(k, 3), the grid's dimension, see :mod:`gbds.learning._llm_grid`), so one neighbour search costs the
same however many prototypes there are. When none lies within the cutoff, the nearest prototype is found
in shells of cells of growing radius around x, and past a few shells in a pass over the list of occupied
cells, closest box first. Every bound on a cell is one on the distance in its g coordinates, a lower
bound of the k-D distance, so the searches stay exact for k > 3; but there the nearest prototype comes
from :mod:`gbds.learning._llm_forest`, since shells over the position must reach as far as the nearest
prototype lies in all k coordinates. The distances themselves take the query as its padded tuple ``xs``
(:data:`~gbds.learning._llm_grid.Padded`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import slot as _slot
from gbds._numba import helper, inlined
from gbds._typing import FloatArray, IntArray
from gbds.learning._llm_forest import forest_nearest
from gbds.learning._llm_grid import _AXES, _CELL_MARGIN, MapArrays, Padded
from gbds.learning._llm_lanes import _bucket_dist2

#: Probing the hash table for one cell costs about as much as this many rows of a pass over the list of
#: cells (measured), which decides when the nearest-prototype search stops growing shells of cells.
_PROBE_COST = 8
#: Closest-first picks of the nearest-prototype cell pass before it walks the remaining candidates as
#: they come (bounds its cost when many cells lie at about the same distance).
_SELECTIONS = 32
#: Initial length of the per-call neighbour buffers (grown by doubling; in 3-D the cutoff ball of the
#: default cutoff holds at most ~250 prototypes that are pairwise more than d apart).
_BUFFER = 256


class Work(NamedTuple):
    """A query's work buffers (numba takes the record as it is)."""

    #: The grid cell of x (g,), g = min(k, 3).
    cell_x: IntArray
    #: A neighbouring cell's key while the searches walk them (g,).
    key: IntArray
    #: The neighbours' indices, grown by the searches (a new record then).
    idx: IntArray
    #: Their blend weights b_p, grown with idx.
    bw: FloatArray
    #: g(x) (n,), the update's prediction.
    g: FloatArray


@helper
def new_work(dim: int, n: int) -> Work:
    """Work buffers for the queries of one map (for kernels).

    Args:
        dim: the grid's dimension g = min(k, 3).
        n: the map's joints (0 for predictions alone).

    Returns:
        The buffers, the neighbour buffers at their initial length.
    """
    return Work(
        np.empty(dim, np.int64),
        np.empty(dim, np.int64),
        np.empty(_BUFFER, np.int64),
        np.empty(_BUFFER),
        np.empty(n),
    )


@helper
def _neighbour_gap2(x: FloatArray, cell_x: IntArray, key: IntArray, cell: float) -> float:
    """Squared distance from x (in cell ``cell_x``) to the box of the adjacent cell ``key``, over the
    grid's coordinates."""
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
    xs: Padded,
    links: IntArray,
    slots: FloatArray,
    table: IntArray,
    cell_x: IntArray,
    key: IntArray,
    cell: float,
    cut2: float,
    half_inv_d2: float,
    idx: IntArray,
    bw: FloatArray,
) -> tuple[int, float, int, float, float]:
    """Prototypes within the cutoff of x (padded: xs), from the 3^g cells around x's cell ``cell_x``, in
    grid order.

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
    for j in range(k):
        key[j] = cell_x[j] - 1
    for _ in range(3**k):
        if _neighbour_gap2(x, cell_x, key, cell) <= reach2:
            bucket = table[_slot(table, key, mask), k]
            while bucket != _EMPTY:
                acc, low = _bucket_dist2(slots, bucket, xs)
                if low > cut2 and low > far_d2:  # nothing within, nothing nearer than far_p (nor tied)
                    bucket = links[bucket, 0]
                    continue
                for t in range(links[bucket, 1] - 1, -1, -1):  # newest first
                    p = links[bucket, 2 + t]
                    d2 = acc[t]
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
                bucket = links[bucket, 0]
        for j in range(k):  # odometer over the offsets -1, 0, 1 per axis
            if key[j] <= cell_x[j]:
                key[j] += 1
                break
            key[j] = cell_x[j] - 1
    return count, s, far_p, far_d2, near_d2


@helper
def _gather(
    x: FloatArray, xs: Padded, arrays: MapArrays, work: Work, cell: float, cut: float, d: float
) -> tuple[int, float, Work, int, float, float]:
    """:func:`_scan` of the map's grid (cells ``cell`` wide, cutoff ``cut``, radius d [m]) into work buffers
    with room for every neighbour and one more: (count, sum b, the buffers (a new record if grown), ...)."""
    _, _, links, slots, _, _, table = arrays
    cut2 = cut * cut
    half_inv_d2 = 0.5 / (d * d)
    cell_x, key, idx, bw = work.cell_x, work.key, work.idx, work.bw
    count, s, far_p, far_d2, near_d2 = _scan(
        x, xs, links, slots, table, cell_x, key, cell, cut2, half_inv_d2, idx, bw
    )
    if count >= idx.shape[0]:
        idx = np.empty(2 * count, dtype=np.int64)
        bw = np.empty(2 * count, dtype=np.float64)
        count, s, far_p, far_d2, near_d2 = _scan(
            x, xs, links, slots, table, cell_x, key, cell, cut2, half_inv_d2, idx, bw
        )
        work = Work(cell_x, key, idx, bw, work.g)
    return count, s, work, far_p, far_d2, near_d2


@helper
def _closer_in_cell(
    xs: Padded, links: IntArray, slots: FloatArray, bucket: int, best_p: int, best_d2: float
) -> tuple[int, float]:
    """Nearest to x (padded: xs) of (best_p, the list starting at ``bucket``); ties go to the lower index so
    every search agrees."""
    while bucket != _EMPTY:
        acc, low = _bucket_dist2(slots, bucket, xs)
        if low <= best_d2 or best_p == _EMPTY:
            for t in range(links[bucket, 1]):
                p = links[bucket, 2 + t]
                d2 = acc[t]
                if best_p == _EMPTY or d2 < best_d2 or (d2 == best_d2 and p < best_p):
                    best_p = p
                    best_d2 = d2
        bucket = links[bucket, 0]
    return best_p, best_d2


@inlined
def _box_gap2(x: FloatArray, table: IntArray, row: int, cell: float) -> float:
    """Squared distance from x to the box of the cell in ``row`` (over the grid's coordinates), shrunk by a
    rounding allowance."""
    slack = (_CELL_MARGIN - 1.0) * cell
    gap2 = 0.0
    for j in range(table.shape[1] - 1):  # branch-free: this runs once per occupied cell
        lo = table[row, j] * cell
        gap = max(max(lo - x[j], x[j] - lo - cell) - slack, 0.0)
        gap2 += gap * gap
    return gap2


@helper
def _nearest(
    x: FloatArray,
    xs: Padded,
    arrays: MapArrays,
    P: int,
    cells: int,
    cut: float,
    in_grid: bool,
    cell_x: IntArray,
    best_p: int,
    best_d2: float,
) -> int:
    """Index of the prototype nearest to x (padded: xs; at least one of the P exists), given the best one
    :func:`_scan` saw: from the forest of k-d trees for k > 3, from the grid for k <= 3.

    The grid's search first searches shells of cells of growing Chebyshev radius r around cell_x (a
    prototype in shell r + 1 or beyond is farther than r * cut from x), while that is cheaper than a pass
    over the list of cells; that pass walks the cell whose box is closest to x, then every cell whose box
    could hold a closer one.
    """
    C, _, links, slots, kd_order, kd_rows, table = arrays
    if len(xs) > _AXES:
        return forest_nearest(xs, C, kd_order, kd_rows, P, best_p, best_d2)
    k = table.shape[1] - 1  # the grid's dimension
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
                        best_p, best_d2 = _closer_in_cell(xs, links, slots, head, best_p, best_d2)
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
    best_p, best_d2 = _closer_in_cell(xs, links, slots, table[table[size + closest, k], k], best_p, best_d2)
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
            best_p, best_d2 = _closer_in_cell(xs, links, slots, table[table[size + i, k], k], best_p, best_d2)
        elif closest_first:  # the closest remaining box is already too far
            break
    return best_p
