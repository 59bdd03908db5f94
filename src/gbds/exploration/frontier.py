"""The frontier of visited task space: the cells an explorer reached, and the unvisited cells next to them.

Cells are the voxels of :mod:`gbds.voxels` (edge ``cell`` [m], origin 0, half-open), kept in a
:mod:`gbds._hashgrid` table whose value column says what a cell is: visited, or a frontier cell's row in
the arrays of frontier centres [m] and attempt counts. A frontier cell stays in the table when it is
dropped (given up as unreachable), so it never comes back as a fresh frontier cell; it still becomes
visited if the robot gets there after all.

The per-sample work of an active explorer (mark a cell visited, add its unvisited neighbours) and its
per-direction work (count an attempt, pick the nearest live frontier cell, point at it) are numba
kernels, one call each, so that steering costs a few microseconds: the nearest live cells are found
through an index of blocks of cells, searched outwards from the robot, not by a scan of the frontier.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds import _hashgrid as hg
from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds._validation import as_vector
from gbds.exceptions import CorruptRun, InvalidInput

__all__ = ["Frontier"]


#: Value of a visited cell in the table (frontier cells hold their row >= 0, hg.EMPTY = -1 is free).
_VISITED = -2
#: Kernel return codes.
_NEED_ROOM = -1  # a table or the frontier arrays must grow first; nothing was changed
_OUT_OF_RANGE = -2  # x is NaN/inf or beyond the key range
#: |x_j| / cell must stay below this (the cell coordinates of gbds.voxels keys).
_LIMIT = float(2**20 - 2)
#: Edge of a block of the goal search's index, in cells (0.8 m at 0.1 m cells: COMAN's whole workspace is
#: about 70 blocks, so that even a search across all of it probes few).
_BLOCK = 8
#: Block value of a block whose list of live cells is empty (a row >= 0 heads a non-empty list).
_NO_LIVE = -2
# meta: cells in the table, frontier rows, the goal's row (-1: none), live rows, blocks in the block
# index, and the block coordinates' bounding box (lo, hi; 3 axes, zero beyond k)
_CELLS, _ROWS, _GOAL, _N_LIVE, _BLOCKS, _LO, _HI = 0, 1, 2, 3, 4, 5, 8
_META = 11
# status columns: a row's attempts, whether it is live (not visited, not dropped), and the next and
# previous live rows of its block (-1: none)
_TRIES, _ALIVE, _NEXT, _PREV = 0, 1, 2, 3
_STATUS_COLUMNS = 4
# The goal search must not scan every live cell (thousands) for each new goal: a second table lists the
# live cells of each block of _BLOCK^k cells, and the search visits blocks in shells around the robot's
# block, nearest first, skipping blocks farther than the goals found so far, until no block farther out
# can hold anything nearer.


@helper
def _block_slot(blocks: IntArray, meta: IntArray, key: IntArray) -> int:
    """The block index's slot of the block holding cell ``key``, the block created if new."""
    k = key.shape[0]
    block = np.empty(k, dtype=np.int64)
    for j in range(k):
        block[j] = key[j] // _BLOCK
    s = hg.slot(blocks, block, blocks.shape[0] // 2 - 1)
    if blocks[s, k] == hg.EMPTY:
        for j in range(k):
            if meta[_BLOCKS] == 0 or block[j] < meta[_LO + j]:
                meta[_LO + j] = block[j]
            if meta[_BLOCKS] == 0 or block[j] > meta[_HI + j]:
                meta[_HI + j] = block[j]
        hg.claim(blocks, meta[_BLOCKS], s, block)
        blocks[s, k] = _NO_LIVE
        meta[_BLOCKS] += 1
    return s


@helper
def _cell_key(centres: FloatArray, row: int, cell: float) -> IntArray:
    k = centres.shape[1]
    key = np.empty(k, dtype=np.int64)
    for j in range(k):
        key[j] = math.floor(centres[row, j] / cell)  # the centre is mid-cell: no rounding doubt
    return key


@helper
def _add_live(status: IntArray, meta: IntArray, blocks: IntArray, row: int, key: IntArray) -> None:
    """Put a new frontier row at the head of its block's list."""
    k = key.shape[0]
    s = _block_slot(blocks, meta, key)
    head = blocks[s, k]
    status[row, _ALIVE] = 1
    status[row, _PREV] = -1
    status[row, _NEXT] = head if head >= 0 else -1
    if head >= 0:
        status[head, _PREV] = row
    blocks[s, k] = row
    meta[_N_LIVE] += 1


@helper
def _kill(
    status: IntArray, meta: IntArray, blocks: IntArray, centres: FloatArray, cell: float, row: int
) -> None:
    """Take a row off its block's list of live cells (it was visited or dropped)."""
    if not status[row, _ALIVE]:
        return
    status[row, _ALIVE] = 0
    prev, nxt = status[row, _PREV], status[row, _NEXT]
    if prev >= 0:
        status[prev, _NEXT] = nxt
    else:
        k = centres.shape[1]
        blocks[_block_slot(blocks, meta, _cell_key(centres, row, cell)), k] = nxt if nxt >= 0 else _NO_LIVE
    if nxt >= 0:
        status[nxt, _PREV] = prev
    status[row, _PREV] = status[row, _NEXT] = -1
    meta[_N_LIVE] -= 1


@entry
def _visit_kernel(
    x: FloatArray,
    cell: float,
    table: IntArray,
    blocks: IntArray,
    meta: IntArray,
    centres: FloatArray,
    status: IntArray,
    deltas: IntArray,
) -> int:
    """Mark the cell of x visited and add its unvisited neighbours: 1 if the cell is new, else 0."""
    k = x.shape[0]
    size = table.shape[0] // 2
    cells, rows = meta[_CELLS], meta[_ROWS]
    m = deltas.shape[0]
    if (
        2 * (cells + m + 1) > size
        or 2 * (meta[_BLOCKS] + m + 1) > blocks.shape[0] // 2
        or rows + m > centres.shape[0]
    ):
        return _NEED_ROOM
    key = np.empty(k, dtype=np.int64)
    if not hg.cell_of(x, cell, _LIMIT, key):
        return _OUT_OF_RANGE
    s = hg.slot(table, key, size - 1)
    value = table[s, k]
    if value == _VISITED:
        return 0
    if value == hg.EMPTY:
        hg.claim(table, cells, s, key)
        cells += 1
    else:
        _kill(status, meta, blocks, centres, cell, value)
        if meta[_GOAL] == value:
            meta[_GOAL] = -1
    table[s, k] = _VISITED
    neighbour = np.empty(k, dtype=np.int64)
    for i in range(m):
        for j in range(k):
            neighbour[j] = key[j] + deltas[i, j]
        t = hg.slot(table, neighbour, size - 1)
        if table[t, k] == hg.EMPTY:
            hg.claim(table, cells, t, neighbour)
            cells += 1
            table[t, k] = rows
            for j in range(k):
                centres[rows, j] = (neighbour[j] + 0.5) * cell
            status[rows, _TRIES] = 0
            _add_live(status, meta, blocks, rows, neighbour)
            rows += 1
    meta[_CELLS], meta[_ROWS] = cells, rows
    return 1


@helper
def _offer(best_rows: IntArray, best_d2: FloatArray, count: int, row: int, d2: float) -> int:
    """Put (row, d2) into the ascending top-m buffer (m its length; ties keep the earlier candidate);
    returns the number of entries."""
    m = best_rows.shape[0]
    if count < m:
        j = count
        count += 1
    elif d2 < best_d2[m - 1]:
        j = m - 1
    else:
        return count
    while j > 0 and best_d2[j - 1] > d2:
        best_rows[j], best_d2[j] = best_rows[j - 1], best_d2[j - 1]
        j -= 1
    best_rows[j], best_d2[j] = row, d2
    return count


@helper
def _try_block(
    x: FloatArray,
    a: int,
    b: int,
    c: int,
    cell: float,
    blocks: IntArray,
    centres: FloatArray,
    status: IntArray,
    best_rows: IntArray,
    best_d2: FloatArray,
    count: int,
) -> int:
    """Offer the live cells of block (a, b, c) (padded coordinates) to the top-m buffer, unless the
    block lies farther from x than the m-th best so far."""
    k = x.shape[0]
    m = best_rows.shape[0]
    key = np.empty(k, dtype=np.int64)
    gap2 = 0.0
    for j in range(k):
        key[j] = a if j == 0 else (b if j == 1 else c)
        lo = key[j] * _BLOCK * cell
        gap = max(lo - x[j], x[j] - (lo + _BLOCK * cell), 0.0)
        gap2 += gap * gap
    if count == m and gap2 >= best_d2[m - 1]:
        return count
    row = blocks[hg.slot(blocks, key, blocks.shape[0] // 2 - 1), k]
    while row >= 0:
        d2 = 0.0
        for j in range(k):
            d2 += (centres[row, j] - x[j]) ** 2
        count = _offer(best_rows, best_d2, count, row, d2)
        row = status[row, _NEXT]
    return count


@helper
def _choose(
    x: FloatArray,
    u: float,
    table: IntArray,
    blocks: IntArray,
    meta: IntArray,
    centres: FloatArray,
    status: IntArray,
    cell: float,
    choices: int,
) -> int:
    """One of the ``choices`` live frontier cells nearest to x (Euclidean, between centres), drawn by u in
    [0, 1); -1 if there is none."""
    k = x.shape[0]
    if meta[_N_LIVE] == 0:
        return -1
    key = np.empty(k, dtype=np.int64)
    if not hg.cell_of(x, cell, _LIMIT, key):
        return -1
    here = np.zeros(3, dtype=np.int64)
    lo = np.zeros(3, dtype=np.int64)
    hi = np.zeros(3, dtype=np.int64)
    reach = 0
    for j in range(k):
        here[j] = key[j] // _BLOCK
        lo[j], hi[j] = meta[_LO + j], meta[_HI + j]
        reach = max(reach, here[j] - lo[j], hi[j] - here[j])
    best_rows = np.empty(choices, dtype=np.int64)
    best_d2 = np.empty(choices)
    count = 0
    span = _BLOCK * cell
    for r in range(reach + 1):
        # the blocks at Chebyshev distance r from the robot's, inside the bounding box, in a fixed order:
        # where (a, b) is on the square's edge every c, inside it only the top and bottom faces
        for a in range(max(here[0] - r, lo[0]), min(here[0] + r, hi[0]) + 1):
            for b in range(max(here[1] - r, lo[1]), min(here[1] + r, hi[1]) + 1):
                if abs(a - here[0]) == r or abs(b - here[1]) == r:
                    for c in range(max(here[2] - r, lo[2]), min(here[2] + r, hi[2]) + 1):
                        count = _try_block(
                            x, a, b, c, cell, blocks, centres, status, best_rows, best_d2, count
                        )
                else:
                    for c in (here[2] - r, here[2] + r):
                        if lo[2] <= c <= hi[2]:
                            count = _try_block(
                                x, a, b, c, cell, blocks, centres, status, best_rows, best_d2, count
                            )
        # every cell of a block farther out lies at least r block edges away from x
        if count == choices and best_d2[choices - 1] <= (r * span) ** 2:
            break
    return best_rows[min(int(u * count), count - 1)] if count else -1


@helper
def _uniform(z: float) -> float:
    """A standard normal z mapped to [0, 1] by its CDF: uniformly distributed (one generator call per
    direction draws every number the choice needs)."""
    return 0.5 * math.erfc(-z / math.sqrt(2.0))


@helper
def _unit(v: FloatArray, out: FloatArray) -> None:
    norm = 0.0
    for j in range(v.shape[0]):
        norm += v[j] * v[j]
    norm = math.sqrt(norm)
    for j in range(v.shape[0]):
        out[j] = v[j] / norm


@entry
def _aim_kernel(
    x: FloatArray,
    draws: FloatArray,
    table: IntArray,
    blocks: IntArray,
    meta: IntArray,
    centres: FloatArray,
    status: IntArray,
    params: FloatArray,
    out: FloatArray,
) -> int:
    """Write a unit direction from x into ``out``; returns the goal row, or -1 for a uniform direction.

    draws: k + 2 standard normals: the first two, through the normal CDF, are the uniforms that decide a
    uniform direction and which of the nearest goals; the other k the random direction (or spread);
    params: [cell, p_random, spread, max_tries, choices].
    """
    k = x.shape[0]
    g = draws[2 : 2 + k]
    cell, p_random, spread = params[0], params[1], params[2]
    max_tries, choices = int(params[3]), int(params[4])
    if _uniform(draws[0]) < p_random:
        _unit(g, out)
        return -1
    goal = meta[_GOAL]
    if goal >= 0:
        # the last direction towards this goal ended before the goal was visited
        status[goal, _TRIES] += 1
        if status[goal, _TRIES] >= max_tries:
            _kill(status, meta, blocks, centres, cell, goal)
            goal = -1
    if goal < 0:
        goal = _choose(x, _uniform(draws[1]), table, blocks, meta, centres, status, cell, choices)
    meta[_GOAL] = goal
    if goal < 0:
        _unit(g, out)
        return -1
    d = np.empty(k)
    norm = 0.0
    for j in range(k):
        d[j] = centres[goal, j] - x[j]
        norm += d[j] * d[j]
    norm = math.sqrt(norm)
    if norm == 0.0:  # x at the goal's centre: any direction leaves it
        _unit(g, out)
        return goal
    for j in range(k):
        d[j] = d[j] / norm + spread * g[j]
    _unit(d, out)
    return goal


@helper
def _is_visited(table: IntArray, x: FloatArray, cell: float, key: IntArray) -> bool:
    if not hg.cell_of(x, cell, _LIMIT, key):
        return False
    return bool(table[hg.slot(table, key, table.shape[0] // 2 - 1), key.shape[0]] == _VISITED)


@entry
def _known_kernel(a: FloatArray, d: FloatArray, step: float, cell: float, table: IntArray) -> bool:
    """Whether a and a + step d both lie in visited cells."""
    key = np.empty(a.shape[0], dtype=np.int64)
    if not _is_visited(table, a, cell, key):
        return False
    b = np.empty(a.shape[0])
    for j in range(a.shape[0]):
        b[j] = a[j] + step * d[j]
    return _is_visited(table, b, cell, key)


@entry
def _index_heads(
    blocks: IntArray, meta: IntArray, status: IntArray, centres: FloatArray, cell: float
) -> None:
    """Point the empty block index at the heads of the blocks' lists (restoring a state): the lists
    themselves are in ``status``."""
    k = centres.shape[1]
    for row in range(meta[_ROWS]):
        if status[row, _ALIVE] and status[row, _PREV] == -1:
            blocks[_block_slot(blocks, meta, _cell_key(centres, row, cell)), k] = row


def _lists_fit(status: IntArray, centres: FloatArray, cell: float) -> bool:
    """Whether the live rows form consistent doubly linked lists, one per block, that reach every live
    row from a head (no cycles), and the dead rows are in none."""
    rows = len(status)
    alive, nxt, prv = status[:, _ALIVE], status[:, _NEXT], status[:, _PREV]
    if not (np.isin(alive, (0, 1)).all() and (status[:, _TRIES] >= 0).all()):
        return False
    live = alive == 1
    if not ((nxt[~live] == -1).all() and (prv[~live] == -1).all()):
        return False
    if not (((nxt >= -1) & (nxt < rows)).all() and ((prv >= -1) & (prv < rows)).all()):
        return False
    blocks = np.floor(centres / cell).astype(np.int64) // _BLOCK
    for r in np.flatnonzero(live & (nxt >= 0)):
        n = nxt[r]
        if not (alive[n] and prv[n] == r and (blocks[n] == blocks[r]).all()):
            return False
    heads = np.flatnonzero(live & (prv == -1))
    if len({tuple(b) for b in blocks[heads].tolist()}) != len(heads):
        return False
    reached = 0
    for head in heads:
        r = head
        while r >= 0 and reached <= rows:
            reached += 1
            r = nxt[r]
    return reached == int(live.sum())


def _table_size(entries: int, extra: int) -> int:
    """Slots (a power of two, >= 64) for ``entries`` cells plus ``extra`` more at load <= 1/2."""
    size = 64
    while 2 * (entries + extra + 1) > size:
        size *= 2
    return size


class Frontier:
    """Visited cells of edge ``cell`` [m] in k-D task space and their frontier, with goal selection.

    ``visit(x)`` marks the cell of x (k,) [m] visited; ``aim(x, draws, ...)`` picks a direction towards
    the current goal, a live frontier cell, choosing a new one when the goal was visited or tried out.
    """

    def __init__(self, cell: float, k: int) -> None:
        if not (isinstance(cell, int | float) and math.isfinite(cell) and cell > 0):
            raise InvalidInput(f"cell must be a finite number > 0 [m], got {cell!r}")
        if k not in (1, 2, 3):
            raise InvalidInput(f"task dimension k must be 1, 2 or 3, got {k!r}")
        self.cell, self.k = float(cell), int(k)
        self._deltas = np.array(
            [d for d in itertools.product((-1, 0, 1), repeat=self.k) if any(d)], dtype=np.int64
        )
        self._table = hg.new_table(64, self.k)
        self._blocks = hg.new_table(64, self.k)
        self._meta = np.zeros(_META, dtype=np.int64)
        self._meta[_GOAL] = -1
        self._centres = np.zeros((64, self.k))
        self._status = np.zeros((64, _STATUS_COLUMNS), dtype=np.int64)

    # -- queries ---------------------------------------------------------------------------------------
    @property
    def n_visited(self) -> int:
        """Number of visited cells."""
        return int(np.count_nonzero(self._values() == _VISITED))

    @property
    def goal(self) -> int:
        """Row of the current goal cell, -1 for none."""
        return int(self._meta[_GOAL])

    def live(self) -> FloatArray:
        """Centres [m] (M, k) of the frontier cells not yet visited or dropped, in order of discovery."""
        rows = int(self._meta[_ROWS])
        return self._centres[:rows][self._status[:rows, _ALIVE] == 1].copy()

    def centre(self, row: int) -> FloatArray:
        """Centre [m] (k,) of frontier row ``row``."""
        return self._centres[row].copy()

    def _values(self) -> IntArray:
        return hg.dense(self._table, int(self._meta[_CELLS]))[:, self.k]

    def known(self, a: FloatArray, d: FloatArray, step: float) -> bool:
        """Whether a [m] (k,) and a + step d (d (k,), step [m]) both lie in visited cells (float64
        arrays, unchecked: a point outside the key range counts as not visited)."""
        return bool(_known_kernel(a, d, step, self.cell, self._table))

    # -- updates ---------------------------------------------------------------------------------------
    def visit(self, x: ArrayLike) -> bool:
        """Mark the cell of x (k,) [m] visited; True if it was not visited before."""
        return self.visit_unchecked(as_vector(x, self.k, "x"))

    def visit_unchecked(self, x: FloatArray) -> bool:
        """:meth:`visit` for a float64 (k,) array, without Python-side checks (the kernel checks range)."""
        code = _visit_kernel(
            x, self.cell, self._table, self._blocks, self._meta, self._centres, self._status, self._deltas
        )
        if code == _NEED_ROOM:
            self._grow()
            code = _visit_kernel(
                x, self.cell, self._table, self._blocks, self._meta, self._centres, self._status, self._deltas
            )
        if code == _OUT_OF_RANGE:
            raise InvalidInput(
                f"x {x} is not finite or lies outside the cell key range at cell {self.cell} m"
            )
        return code == 1

    def aim(self, x: FloatArray, draws: FloatArray, params: FloatArray, out: FloatArray) -> int:
        """Unit direction (k,) from x [m] into ``out``; returns the goal's row, -1 for a uniform one.

        draws (k + 2,): standard normals (the first two decide, through the normal CDF, whether the
        direction is uniform and which of the nearest goals; the other k are the random direction or the
        spread); params: [cell, p_random, spread, max_tries, choices] as floats.
        """
        return int(
            _aim_kernel(
                x, draws, self._table, self._blocks, self._meta, self._centres, self._status, params, out
            )
        )

    def _grow(self) -> None:
        cells, rows, blocks = (int(self._meta[i]) for i in (_CELLS, _ROWS, _BLOCKS))
        m = len(self._deltas)
        size = _table_size(cells, m)
        if size > self._table.shape[0] // 2:
            self._table = hg.rehash(self._table, cells, size)
        size = _table_size(blocks, m)
        if size > self._blocks.shape[0] // 2:
            self._blocks = hg.rehash(self._blocks, blocks, size)
        if rows + m > len(self._centres):
            capacity = 2 * (rows + m)
            centres = np.zeros((capacity, self.k))
            status = np.zeros((capacity, _STATUS_COLUMNS), dtype=np.int64)
            centres[:rows], status[:rows] = self._centres[:rows], self._status[:rows]
            self._centres, self._status = centres, status

    # -- state -----------------------------------------------------------------------------------------
    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit: cells in insertion order, frontier rows, goal."""
        rows = int(self._meta[_ROWS])
        return {
            "cells": hg.dense(self._table, int(self._meta[_CELLS])),
            "centres": self._centres[:rows].copy(),
            "status": self._status[:rows].copy(),
            "goal": np.array(self._meta[_GOAL]),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Restore :meth:`state`; a state that does not fit together raises :class:`CorruptRun`."""
        try:
            cells = np.ascontiguousarray(state["cells"], dtype=np.int64)
            centres = np.ascontiguousarray(state["centres"], dtype=np.float64)
            status = np.ascontiguousarray(state["status"], dtype=np.int64)
            goal = int(state["goal"])
        except (KeyError, TypeError, ValueError) as exc:
            raise CorruptRun(f"frontier state is incomplete: {exc}") from None
        rows = len(centres)
        values = cells[:, self.k] if cells.ndim == 2 and cells.shape[1] == self.k + 1 else None
        if (
            values is None
            or centres.shape != (rows, self.k)
            or status.shape != (rows, _STATUS_COLUMNS)
            or not -1 <= goal < rows
            or not ((values == _VISITED) | ((values >= 0) & (values < rows))).all()
        ):
            raise CorruptRun("frontier state arrays do not fit together")
        if not _lists_fit(status, centres, self.cell) or (goal >= 0 and not status[goal, _ALIVE]):
            raise CorruptRun("frontier state's lists of live cells do not match its rows")
        n_live = int(status[:, _ALIVE].sum())
        table = hg.from_dense(cells, _table_size(len(cells), len(self._deltas)))
        if table.shape == (1, 1):
            raise CorruptRun("frontier state names a cell twice")
        capacity = max(64, 2 * rows)
        self._table = table
        self._centres = np.zeros((capacity, self.k))
        self._status = np.zeros((capacity, _STATUS_COLUMNS), dtype=np.int64)
        self._centres[:rows], self._status[:rows] = centres, status
        self._meta = np.zeros(_META, dtype=np.int64)
        self._meta[[_CELLS, _ROWS, _GOAL, _N_LIVE]] = len(cells), rows, goal, n_live
        # the block index follows from the live rows (its layout never decides a search's result)
        self._blocks = hg.new_table(_table_size(n_live, len(self._deltas)), self.k)
        _index_heads(self._blocks, self._meta, self._status, self._centres, self.cell)
