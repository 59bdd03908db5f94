"""The frontier's cell table and its kernels: visiting a cell, the block index of live cells, lookups.

Cells are the voxels of :mod:`gbds.voxels` (edge ``cell`` [m], origin 0, half-open), kept in a
:mod:`gbds._hashgrid` table whose value column says what a cell is: visited, or a frontier cell's row in
the arrays of frontier centres [m] and status (attempts, liveness, the links of its block's list of live
cells). The goal search over the block index is in :mod:`gbds.exploration._frontier_search`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gbds import _hashgrid as hg
from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray

#: Value of a visited cell in the table (frontier cells hold their row >= 0, hg.EMPTY = -1 is free).
_VISITED = -2


class FrontierArrays(NamedTuple):
    """The frontier's state, as its kernels take it.

    Attributes:
        table: the cell table (:mod:`gbds._hashgrid`): visited cells and frontier cells' rows.
        blocks: the block index of live frontier cells.
        meta: counts, the goal's row and the block coordinates' bounds (``_META``,).
        centres: the frontier rows' cell centres (rows, k) [m].
        status: the frontier rows' attempts, liveness and list links (rows, ``_STATUS_COLUMNS``).
        deltas: the offsets of a cell's 3^k - 1 neighbours (3^k - 1, k).
        cell: the cells' edge [m].
    """

    table: IntArray
    blocks: IntArray
    meta: IntArray
    centres: FloatArray
    status: IntArray
    deltas: IntArray
    cell: float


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


@helper
def needs_room(f: FrontierArrays) -> bool:
    """Whether a visit, which adds up to 3^k - 1 frontier cells, needs the tables or the arrays to grow
    first (:meth:`~gbds.exploration.frontier.Frontier.grow`).

    Args:
        f: the frontier's arrays.

    Returns:
        True when they must grow.
    """
    m = f.deltas.shape[0]
    return bool(
        2 * (f.meta[_CELLS] + m + 1) > f.table.shape[0] // 2
        or 2 * (f.meta[_BLOCKS] + m + 1) > f.blocks.shape[0] // 2
        or f.meta[_ROWS] + m > f.centres.shape[0]
    )


@entry
def visit(f: FrontierArrays, x: FloatArray) -> int:
    """Mark the cell of x visited and add its unvisited neighbours.

    Args:
        f: the frontier's arrays, updated.
        x: the position (k,) [m].

    Returns:
        1 if the cell is new, else 0; or ``_NEED_ROOM`` (nothing changed), ``_OUT_OF_RANGE``.
    """
    table, blocks, meta, centres, status, deltas, cell = f
    k = x.shape[0]
    size = table.shape[0] // 2
    cells, rows = meta[_CELLS], meta[_ROWS]
    m = deltas.shape[0]
    if needs_room(f):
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
def _is_visited(table: IntArray, x: FloatArray, cell: float, key: IntArray) -> bool:
    if not hg.cell_of(x, cell, _LIMIT, key):
        return False
    return bool(table[hg.slot(table, key, table.shape[0] // 2 - 1), key.shape[0]] == _VISITED)


@entry
def known(f: FrontierArrays, a: FloatArray, d: FloatArray, step: float) -> bool:
    """Whether a point and the point a step ahead both lie in visited cells.

    Args:
        f: the frontier's arrays.
        a: the point (k,) [m].
        d: the unit direction (k,).
        step: the step [m] along d.

    Returns:
        True if both cells are visited.
    """
    key = np.empty(a.shape[0], dtype=np.int64)
    if not _is_visited(f.table, a, f.cell, key):
        return False
    b = np.empty(a.shape[0])
    for j in range(a.shape[0]):
        b[j] = a[j] + step * d[j]
    return _is_visited(f.table, b, f.cell, key)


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
