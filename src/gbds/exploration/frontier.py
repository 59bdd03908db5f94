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
The kernels are in :mod:`gbds.exploration._frontier_kernels` (the cells and the block index) and
:mod:`gbds.exploration._frontier_search` (the goal search and the direction).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds import _hashgrid as hg
from gbds._typing import FloatArray, IntArray
from gbds._validation import as_vector, positive_float, task_dimension
from gbds.exceptions import CorruptRun, InvalidInput
from gbds.exploration._frontier_kernels import (
    _ALIVE,
    _BLOCK,
    _BLOCKS,
    _CELLS,
    _GOAL,
    _META,
    _N_LIVE,
    _NEED_ROOM,
    _NEXT,
    _OUT_OF_RANGE,
    _PREV,
    _ROWS,
    _STATUS_COLUMNS,
    _TRIES,
    _VISITED,
    FrontierArrays,
    _index_heads,
    known,
    visit,
)
from gbds.exploration._frontier_search import aim

__all__ = ["MAX_FRONTIER_DIM", "Frontier"]

#: The largest task dimension of a frontier: a cell has 3^k - 1 neighbours to add on each visit.
MAX_FRONTIER_DIM = 3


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

    Its state is :attr:`arrays` (:class:`~gbds.exploration._frontier_kernels.FrontierArrays`), which the
    active explorer's kernels read and change in place.

    ``visit(x)`` marks the cell of x (k,) [m] visited; ``aim(x, draws, ...)`` picks a direction towards
    the current goal, a live frontier cell, choosing a new one when the goal was visited or tried out.

    Args:
        cell: the cells' edge [m].
        k: the task dimension (1, 2 or 3).
    """

    def __init__(self, cell: float, k: int) -> None:
        self.cell = positive_float(cell, "cell", "m")
        self.k = task_dimension(k, MAX_FRONTIER_DIM)
        deltas = np.array([d for d in itertools.product((-1, 0, 1), repeat=self.k) if any(d)], dtype=np.int64)
        meta = np.zeros(_META, dtype=np.int64)
        meta[_GOAL] = -1
        self.arrays = FrontierArrays(
            hg.new_table(64, self.k),
            hg.new_table(64, self.k),
            meta,
            np.zeros((64, self.k)),
            np.zeros((64, _STATUS_COLUMNS), dtype=np.int64),
            deltas,
            self.cell,
        )

    # -- queries ---------------------------------------------------------------------------------------
    @property
    def n_visited(self) -> int:
        """Number of visited cells."""
        return int(np.count_nonzero(self._values() == _VISITED))

    @property
    def goal(self) -> int:
        """Row of the current goal cell, -1 for none."""
        return int(self.arrays.meta[_GOAL])

    def live(self) -> FloatArray:
        """The live frontier cells: those not yet visited or dropped.

        Returns:
            Their centres (M, k) [m], in order of discovery.
        """
        rows = int(self.arrays.meta[_ROWS])
        return self.arrays.centres[:rows][self.arrays.status[:rows, _ALIVE] == 1].copy()

    def centre(self, row: int) -> FloatArray:
        """The centre of a frontier cell.

        Args:
            row: the cell's frontier row (as :attr:`goal` and :meth:`aim` name it).

        Returns:
            Its centre (k,) [m].
        """
        return self.arrays.centres[row].copy()

    def _values(self) -> IntArray:
        return hg.dense(self.arrays.table, int(self.arrays.meta[_CELLS]))[:, self.k]

    def known(self, a: FloatArray, d: FloatArray, step: float) -> bool:
        """Whether a point and the point a step ahead both lie in visited cells (the transit test).

        Args:
            a: the point (k,) [m], a float64 array (unchecked: a point that is not finite or lies
                outside the key range counts as not visited).
            d: the unit direction (k,), float64.
            step: the step [m] along d.

        Returns:
            True if the cells of a and a + step d are both visited.
        """
        return bool(known(self.arrays, a, d, step))

    # -- updates ---------------------------------------------------------------------------------------
    def visit(self, x: ArrayLike) -> bool:
        """Mark the cell of a position visited, and add its unvisited neighbours to the frontier.

        Args:
            x: the position (k,) [m], finite and within the cell key range.

        Returns:
            True if the cell was not visited before.
        """
        return self.visit_unchecked(as_vector(x, self.k, "x"))

    def visit_unchecked(self, x: FloatArray) -> bool:
        """:meth:`visit` without Python-side checks (the kernel still refuses a point out of range).

        Args:
            x: the position, a float64 array (k,) [m].

        Returns:
            True if the cell was not visited before.
        """
        code = visit(self.arrays, x)
        if code == _NEED_ROOM:
            self.grow()
            code = visit(self.arrays, x)
        if code == _OUT_OF_RANGE:
            raise InvalidInput(
                f"x {x} is not finite or lies outside the cell key range at cell {self.cell} m"
            )
        return code == 1

    def aim(self, x: FloatArray, draws: FloatArray, params: FloatArray, out: FloatArray) -> int:
        """A unit direction from x towards the goal, after counting the last attempt at it.

        The goal is dropped after ``max_tries`` attempts and a new one chosen among the ``choices`` live
        cells nearest to x; with probability ``p_random``, or when no live cell is left, the direction is
        uniform. Arrays are float64 and unchecked.

        Args:
            x: the position (k,) [m] the direction starts from.
            draws: k + 2 standard normals: the first two decide, through the normal CDF, whether the
                direction is uniform and which of the nearest cells is the goal; the other k are the
                random direction or the spread.
            params: [cell, p_random, spread, max_tries, choices] as floats.
            out: written with the unit direction (k,).

        Returns:
            The goal's frontier row, -1 for a uniform direction.
        """
        return int(aim(self.arrays, x, draws, params, out))

    def grow(self) -> None:
        """Make room for the next visit: the tables and the frontier rows grown for one cell's neighbours
        (a visit kernel that found them full changed nothing)."""
        a = self.arrays
        cells, rows, blocks = (int(a.meta[i]) for i in (_CELLS, _ROWS, _BLOCKS))
        m = len(a.deltas)
        table, block_index, centres, status = a.table, a.blocks, a.centres, a.status
        size = _table_size(cells, m)
        if size > table.shape[0] // 2:
            table = hg.rehash(table, cells, size)
        size = _table_size(blocks, m)
        if size > block_index.shape[0] // 2:
            block_index = hg.rehash(block_index, blocks, size)
        if rows + m > len(centres):
            capacity = 2 * (rows + m)
            centres = np.zeros((capacity, self.k))
            status = np.zeros((capacity, _STATUS_COLUMNS), dtype=np.int64)
            centres[:rows], status[:rows] = a.centres[:rows], a.status[:rows]
        self.arrays = a._replace(table=table, blocks=block_index, centres=centres, status=status)

    # -- state -----------------------------------------------------------------------------------------
    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            ``cells`` (the table's keys and values in insertion order), the frontier rows' ``centres``
            (M, k) [m] and ``status`` (M, 4), and the ``goal``'s row.
        """
        rows = int(self.arrays.meta[_ROWS])
        return {
            "cells": hg.dense(self.arrays.table, int(self.arrays.meta[_CELLS])),
            "centres": self.arrays.centres[:rows].copy(),
            "status": self.arrays.status[:rows].copy(),
            "goal": np.array(self.arrays.meta[_GOAL]),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state; one that does not fit together raises :class:`CorruptRun`.

        Args:
            state: what :meth:`state` returned.
        """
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
        table = hg.from_dense(cells, _table_size(len(cells), len(self.arrays.deltas)))
        if table.shape == (1, 1):
            raise CorruptRun("frontier state names a cell twice")
        capacity = max(64, 2 * rows)
        all_centres = np.zeros((capacity, self.k))
        all_status = np.zeros((capacity, _STATUS_COLUMNS), dtype=np.int64)
        all_centres[:rows], all_status[:rows] = centres, status
        meta = np.zeros(_META, dtype=np.int64)
        meta[[_CELLS, _ROWS, _GOAL, _N_LIVE]] = len(cells), rows, goal, n_live
        # the block index follows from the live rows (its layout never decides a search's result)
        blocks = hg.new_table(_table_size(n_live, len(self.arrays.deltas)), self.k)
        _index_heads(blocks, meta, all_status, all_centres, self.cell)
        self.arrays = self.arrays._replace(
            table=table, blocks=blocks, meta=meta, centres=all_centres, status=all_status
        )
