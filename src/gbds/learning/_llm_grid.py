"""The local linear map's storage: the row layout of its prototypes and the hash grid over their centres.

Prototype p is row p of F = [c_p (3) | o_p (n) | W_p row-major (n, 3)], one row so that a kernel takes one
array less (numba's call overhead grows with every array argument); axes beyond k are zero in c_p and W_p,
so the inner loops run unrolled over three axes without branching on k (a zero axis adds exact zeros, and
branching on k made the neighbour search 1.6x slower). nxt[p] links the prototypes of one grid cell,
newest first. The grid over the prototypes is a :mod:`gbds._hashgrid` table whose value column holds each
cell's newest prototype (or EMPTY); its dense list of cells serves the nearest-prototype search. Lists
only ever grow by prepending prototype P = n_prototypes, so rebuilding the grid by inserting 0..P-1
reproduces every list exactly, whatever the table size: iteration order is part of the state.
"""

from __future__ import annotations

import math

import numpy as np

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import claim as _claim
from gbds._hashgrid import rehash as _rehash
from gbds._hashgrid import slot as _slot
from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray

#: Columns reserved per prototype for the centre, and per joint for the slopes (k <= 3, zero-padded).
_AXES = 3
#: Grid cells are this much larger than the cutoff, so that rounding in floor(x / cell) can never put a
#: prototype within the cutoff two cells away from the query (float64 error < 1e-7 cells below the limit).
_CELL_MARGIN = 1.0 + 1e-6
#: |x_j| / cell must stay below this for the grid; farther queries go straight to the pass over all cells.
_GRID_LIMIT = 2.0**30
#: Prototypes stay two cells inside the grid limit, so a query outside it has no prototype within the cutoff.
_INSERT_LIMIT = _GRID_LIMIT - 2.0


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
