"""An open-addressing hash table of integer grid cells, shared by the numba kernels of the local linear
map (cells of prototypes) and of the active explorer's frontier (cells of visited task space).

A table for ``size`` (a power of two) slots is an int64 array of shape (2 size, k + 1): rows 0..size-1
are the hash slots (columns :k a cell's integer coordinates, column k its value or EMPTY), rows size + i
list the occupied cells densely in insertion order (columns :k the coordinates, column k the slot). The
dense list keeps iteration order independent of the table size, so a rehash changes no result.
"""

from __future__ import annotations

import math

import numpy as np

from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray

__all__ = [
    "EMPTY",
    "cell_of",
    "claim",
    "dense",
    "from_dense",
    "new_table",
    "rehash",
    "slot",
]


#: Marks an empty hash slot (and, in the learner, the end of a cell's prototype list).
EMPTY = -1


@helper
def slot(table: IntArray, key: IntArray, mask: int) -> np.int64:
    """The slot holding cell ``key``, or the empty slot where it belongs (linear probing).

    Args:
        table: the hash table (2 size, k + 1).
        key: the cell's integer coordinates (k,).
        mask: size - 1.

    Returns:
        The slot's row.
    """
    k = key.shape[0]
    h = np.uint64(0x9E3779B97F4A7C15)
    for j in range(k):
        h = (h ^ np.uint64(key[j])) * np.uint64(0xBF58476D1CE4E5B9)
        h ^= h >> np.uint64(31)
    s = np.int64(h & np.uint64(mask))
    while table[s, k] != EMPTY:
        same = True
        for j in range(k):
            if table[s, j] != key[j]:
                same = False
                break
        if same:
            return s
        s = (s + 1) & mask
    return s


@helper
def cell_of(x: FloatArray, cell: float, limit: float, key: IntArray) -> bool:
    """Write the integer cell coordinates of x into ``key``.

    Args:
        x: a position (k,) [m].
        cell: the cell edge [m].
        limit: the largest |x_j| / cell allowed.
        key: out: the cell coordinates (k,).

    Returns:
        False if x is NaN or beyond ``limit`` cells (``key`` is then partly written).
    """
    for j in range(key.shape[0]):
        v = x[j] / cell
        if not abs(v) < limit:
            return False
        key[j] = math.floor(v)
    return True


@helper
def claim(table: IntArray, cells: int, s: int, key: IntArray) -> None:
    """Occupy the empty slot s with cell ``key`` as dense row ``cells`` (the caller sets the value).

    Args:
        table: the hash table.
        cells: the number of cells so far (the new dense row).
        s: the empty slot that :func:`slot` found for ``key``.
        key: the cell's integer coordinates (k,).
    """
    k = key.shape[0]
    size = table.shape[0] // 2
    for j in range(k):
        table[s, j] = key[j]
        table[size + cells, j] = key[j]
    table[size + cells, k] = s


@entry
def new_table(size: int, k: int) -> IntArray:
    """An empty grid of ``size`` hash slots, with room for ``size`` cells in the dense list.

    Args:
        size: the number of slots, a power of two.
        k: the cells' dimension.

    Returns:
        The table (2 size, k + 1).
    """
    table = np.zeros((2 * size, k + 1), dtype=np.int64)
    for s in range(size):
        table[s, k] = EMPTY
    return table


@entry
def rehash(table: IntArray, cells: int, size: int) -> IntArray:
    """The same cells, in the same dense order, in a table of another size; values untouched.

    Args:
        table: the full table.
        cells: its number of cells.
        size: the new number of slots, a power of two >= 2 cells.

    Returns:
        The new table.
    """
    k = table.shape[1] - 1
    old_size = table.shape[0] // 2
    new = new_table(size, k)
    key = np.empty(k, dtype=np.int64)
    for i in range(cells):
        for j in range(k):
            key[j] = table[old_size + i, j]
        t = slot(new, key, size - 1)
        claim(new, i, t, key)
        new[t, k] = table[table[old_size + i, k], k]
    return new


@entry
def dense(table: IntArray, cells: int) -> IntArray:
    """The cells in insertion order, with their values.

    Args:
        table: the table.
        cells: its number of cells.

    Returns:
        (cells, k + 1): columns :k the coordinates, column k the value.
    """
    k = table.shape[1] - 1
    size = table.shape[0] // 2
    out = np.empty((cells, k + 1), dtype=np.int64)
    for i in range(cells):
        for j in range(k):
            out[i, j] = table[size + i, j]
        out[i, k] = table[table[size + i, k], k]
    return out


@entry
def from_dense(rows: IntArray, size: int) -> IntArray:
    """A table holding the cells of :func:`dense`'s rows in their order.

    Args:
        rows: what :func:`dense` returned (cells, k + 1).
        size: the number of slots, a power of two >= 2 cells.

    Returns:
        The table, or a (1, 1) array when the rows name a cell twice (a corrupt state).
    """
    k = rows.shape[1] - 1
    table = new_table(size, k)
    key = np.empty(k, dtype=np.int64)
    for i in range(rows.shape[0]):
        for j in range(k):
            key[j] = rows[i, j]
        s = slot(table, key, size - 1)
        if table[s, k] != EMPTY:
            return np.zeros((1, 1), dtype=np.int64)
        claim(table, i, s, key)
        table[s, k] = rows[i, k]
    return table
