"""The local linear map's storage: the row layout of its prototypes and the hash grid over their centres.

Prototype p is row p of two arrays: C = [c_p (A)], its centre, and F = [o_p (n) | W_p row-major (n, A)],
its linear model. The centres stay compact for what reads them apart from the models (the forest of
:mod:`gbds.learning._llm_forest`, the cell lists below): a pose map's model rows are 504 bytes on COMAN
(88 500 prototypes after 10^5 samples: 45 MB, beyond the last-level cache), its centres 48. A = 3 axes
for a task space of k <= 3 dimensions, A = 6 for k = 4 to 6; axes beyond k are zero in c_p and W_p, so
the inner loops run unrolled over A axes without branching on k (a zero axis adds exact zeros, and a branch on
k slows the neighbour search, docs/orientation.md). The kernels take the query x as the tuple of its A padded
coordinates (:func:`_padded` or :func:`_padded_wide`): numba compiles them once per tuple length, so the k <=
3 code does exactly the arithmetic of a 3-axis kernel. Which of the two a kernel pads to is chosen by a type,
the map's pad (:func:`pad_of`: A zeros), not by k at run time: a kernel of 3-axis rows then compiles none
of the 6-axis code (which numba would type and lower too, for a branch it never takes).

Each grid cell lists its prototypes, newest first, in buckets of :data:`BUCKET`: row b of ``links`` is
(next bucket or EMPTY, entries used, the entries' prototype indices), row b of ``slots`` their centres,
copied axis by axis (axis j of entry t in column j BUCKET + t; unused entries are +inf). A scan thus
reads each cell's centres in a few contiguous runs instead of one row of C per prototype, scattered over
the array, and takes a bucket's BUCKET distances at once, in SIMD lanes (:mod:`gbds.learning._llm_lanes`;
docs/performance.md). Row 0 of ``links`` is the header: the buckets used, and the count at which
:func:`compacted_lists` lays the lists out again, each in consecutive rows. New prototypes fill the
cell's first bucket, which is read from its last entry back; a full one gets a new bucket in front of it.
The grid over the prototypes is a :mod:`gbds._hashgrid` table whose value column holds each cell's first
bucket (or EMPTY); its dense list of cells serves the nearest-prototype search. Its cells span the first
min(k, 3) coordinates only: the position for a pose task space. A query still finds every prototype
within the cutoff (a k-D distance within the cutoff implies the 3-D one is), among as many candidates per
cell as a 3-D map with as many prototypes, where the 3^6 = 729 cells around a query in 6-D cost more than
they save (measured, docs/performance.md).
Lists only ever grow by adding prototype P = n_prototypes as their newest, so rebuilding the grid by
inserting 0..P-1 reproduces every list exactly, whatever the table size: iteration order is part of the
state. Where the buckets lie is not: laid out by :func:`compacted_lists`, the rebuilt lists and the grown
ones are the same arrays.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._hashgrid import EMPTY as _EMPTY
from gbds._hashgrid import claim as _claim
from gbds._hashgrid import rehash as _rehash
from gbds._hashgrid import slot as _slot
from gbds._numba import entry, helper, higher_order
from gbds._typing import FloatArray, IntArray

#: Columns reserved per prototype for the centre, and per joint for the slopes (k <= 3, zero-padded).
_AXES = 3
#: The same for k = 4 to 6 (zero-padded): a pose is 6-D.
_WIDE_AXES = 6
#: The largest task dimension k the map takes.
MAX_TASK_DIM = _WIDE_AXES
#: Grid cells are this much larger than the cutoff, so that rounding in floor(x / cell) can never put a
#: prototype within the cutoff two cells away from the query (float64 error < 1e-7 cells below the limit).
_CELL_MARGIN = 1.0 + 1e-6
#: |x_j| / cell must stay below this for the grid; farther queries go straight to the pass over all cells.
_GRID_LIMIT = 2.0**30
#: Prototypes stay two cells inside the grid limit, so a query outside it has no prototype within the cutoff.
_INSERT_LIMIT = _GRID_LIMIT - 2.0
#: Prototypes per bucket of a cell's list: after 10^5 samples on COMAN a cell of Direction Sampling holds
#: 3.5 of them in 3-D and 6.8 in pose space, one of Goal Babbling 8 and 31.
BUCKET = 8


@entry
def new_lists(buckets: int, a: int) -> tuple[IntArray, FloatArray]:
    """Empty cell lists with room for ``buckets`` - 1 buckets of prototypes with A = ``a`` centre axes.

    Args:
        buckets: rows of the bucket arrays (row 0 is the header).
        a: A, the centre columns.

    Returns:
        links (buckets, 2 + BUCKET) and slots (buckets, BUCKET * a), the unused entries' centres +inf.
    """
    links = np.zeros((buckets, 2 + BUCKET), dtype=np.int64)
    links[0, 0] = 1
    links[0, 1] = _next_compaction(links[0, 0])  # an int64, not the literal 1 (see _build_grid)
    return links, np.full((buckets, BUCKET * a), np.inf)


@helper
def _copy_row(dst: NDArray[Any], i: int, src: NDArray[Any], j: int) -> None:
    """Row j of src into row i of dst, element by element: numba compiles a slice copy (``dst[i] =
    src[j]``) with its shape-mismatch message, whose string formatting takes most of a first run's
    compilation of such a kernel (docs/performance.md, "Cold start")."""
    for c in range(src.shape[1]):
        dst[i, c] = src[j, c]


@entry
def grown_lists(links: IntArray, slots: FloatArray) -> tuple[IntArray, FloatArray]:
    """The same cell lists in bucket arrays of twice the rows.

    Args:
        links: the buckets' links.
        slots: the buckets' centres.

    Returns:
        The new (links, slots).
    """
    used = links[0, 0]
    new_links = np.zeros((2 * links.shape[0], links.shape[1]), dtype=np.int64)
    new_slots = np.full((2 * slots.shape[0], slots.shape[1]), np.inf)
    for r in range(used):
        _copy_row(new_links, r, links, r)
        _copy_row(new_slots, r, slots, r)
    return new_links, new_slots


@helper
def _next_compaction(used: int) -> int:
    """The bucket count at which lists laid out with ``used`` buckets are laid out again: after 1/8 more
    (each bucket is then copied about 8 times in all) and at least 64 more (small maps are not worth it)."""
    return used + used // 8 + 64


@entry
def compacted_lists(
    links: IntArray, slots: FloatArray, table: IntArray, cells: int
) -> tuple[IntArray, FloatArray]:
    """The same cell lists with each cell's buckets in consecutive rows, cell after cell in the dense
    list's order; the table's values (first buckets) are renumbered in place.

    A list grows a bucket at a time, in rows far apart, and a scan walks it bucket after bucket: laid out in
    order, the walk reads memory forward and the next bucket is already on its way (docs/performance.md).
    Every list keeps its entries and their order, so no result changes; the layout depends on the lists
    only.

    Args:
        links: the buckets' links.
        slots: the buckets' centres.
        table: the grid's hash table (its value column is rewritten).
        cells: the occupied cells.

    Returns:
        The new (links, slots), as large as the old.
    """
    k = table.shape[1] - 1
    size = table.shape[0] // 2
    new_links = np.zeros_like(links)
    new_slots = np.full_like(slots, np.inf)
    fresh = np.int64(1)  # an int64, not the literal 1 (see _build_grid)
    for i in range(cells):
        s = table[size + i, k]
        b = table[s, k]
        table[s, k] = fresh
        while b != _EMPTY:
            _copy_row(new_links, fresh, links, b)
            _copy_row(new_slots, fresh, slots, b)
            b = links[b, 0]
            new_links[fresh, 0] = fresh + 1 if b != _EMPTY else _EMPTY
            fresh += 1
    new_links[0, 0] = fresh
    new_links[0, 1] = _next_compaction(fresh)
    return new_links, new_slots


@helper
def _link(
    table: IntArray, cells: int, links: IntArray, slots: FloatArray, key: IntArray, C: FloatArray, p: int
) -> bool:
    """Add prototype p (centre: row p of C) to the list of cell ``key`` (``cells`` cells so far), as its
    newest; True if that cell was new. The caller guarantees a free bucket."""
    k = key.shape[0]
    size = table.shape[0] // 2
    s = _slot(table, key, size - 1)
    new_cell = table[s, k] == _EMPTY
    if new_cell:
        _claim(table, cells, s, key)
    b = table[s, k]
    if b == _EMPTY or links[b, 1] == BUCKET:  # a new bucket heads the list
        fresh = links[0, 0]
        links[0, 0] = fresh + 1
        links[fresh, 0] = b
        links[fresh, 1] = 0
        table[s, k] = fresh
        b = fresh
    t = links[b, 1]
    links[b, 2 + t] = p
    a = C.shape[1]
    for j in range(a):
        slots[b, j * BUCKET + t] = C[p, j]
    links[b, 1] = t + 1
    return new_cell


@entry
def _build_grid(
    C: FloatArray, P: int, cell: float, table: IntArray
) -> tuple[IntArray, FloatArray, IntArray, int]:
    """Grid over the first P centres (rows of C), inserted in index order into the empty ``table``.

    Returns (links, slots, table, number of cells), with a free bucket to spare; the table is rehashed
    and the buckets grown as needed.
    """
    k = table.shape[1] - 1
    links, slots = new_lists(16, C.shape[1])
    key = np.empty(k, dtype=np.int64)
    # an int64, not the literal 0: numba would compile _rehash and _link (and what they call) once more for
    # the type Literal[int](0) that cells has before the loop's first pass is typed
    cells: int = np.int64(0)  # type: ignore[assignment]
    for p in range(P):
        if 2 * (cells + 1) > table.shape[0] // 2:
            table = _rehash(table, cells, table.shape[0])
        if links[0, 0] + 2 > links.shape[0]:
            links, slots = grown_lists(links, slots)
        for j in range(k):
            key[j] = math.floor(C[p, j] / cell)
        cells += _link(table, cells, links, slots, key, C, p)
    return links, slots, table, cells


@entry
def axes_of(k: int) -> int:
    """A, the columns of a prototype's centre (and of each joint's slopes) for task dimension k (1 to 6).

    Args:
        k: the task dimension.

    Returns:
        3 for k <= 3, else 6.
    """
    return _AXES if k <= _AXES else _WIDE_AXES


@entry
def grid_dim(k: int) -> int:
    """The dimension of the grid's cells for task dimension k: the first min(k, 3) coordinates.

    Args:
        k: the task dimension.

    Returns:
        min(k, 3).
    """
    return min(k, _AXES)


#: A query x padded to A axes: three or six floats (:func:`_padded`, :func:`_padded_wide`).
Padded = tuple[float, ...]
#: A map's pad, A zeros (:func:`pad_of`): its length is the rows' axes A in numba's types, so that a kernel
#: given it compiles the padding of its A only.
Pad = tuple[float, ...]
#: A map's arrays as its kernels take them: (C, F, links, slots, kd_order, kd_rows, table), the prototype
#: rows, the cell lists, the forest of :mod:`gbds.learning._llm_forest` and the hash table.
MapArrays = tuple[FloatArray, FloatArray, IntArray, FloatArray, IntArray, FloatArray, IntArray]


@helper
def _padded(x: FloatArray) -> tuple[float, float, float]:
    """x (k <= 3,) as three scalars, zero-padded: the distance loops then run unrolled on registers."""
    k = x.shape[0]
    return x[0], x[1] if k > 1 else 0.0, x[2] if k > 2 else 0.0


@helper
def _padded_wide(x: FloatArray) -> tuple[float, float, float, float, float, float]:
    """x (4 <= k <= 6,) as six scalars, zero-padded."""
    k = x.shape[0]
    return x[0], x[1], x[2], x[3], x[4] if k > 4 else 0.0, x[5] if k > 5 else 0.0


def pad_of(k: int) -> Pad:
    """The pad of a map with task dimension k: A zeros (:func:`axes_of`).

    Args:
        k: the task dimension (1 to 6).

    Returns:
        (0.0,) * A.
    """
    return (0.0,) * axes_of(k)


@helper
def _padded_as(x: FloatArray, pad: Pad) -> Padded:
    """x padded to len(pad) axes: numba reads len(pad) from pad's type and prunes the other branch."""
    if len(pad) <= _AXES:
        return _padded(x)
    return _padded_wide(x)


@higher_order
def with_padded(f: Any, pad: Pad, x: FloatArray, args: tuple[Any, ...]) -> Any:
    """f(x, xs, *args), xs the query x padded to the A axes of the map's rows.

    The padded tuples of 3 and 6 floats are different types to numba: the pad's type chooses which, so f
    is compiled for that one only.

    Args:
        f: a kernel taking (x, xs, *args).
        pad: the map's pad (:func:`pad_of`); x is (k,), k <= len(pad).
        x: the query (k,) [m].
        args: f's further arguments.

    Returns:
        What f returns.
    """
    return f(x, _padded_as(x, pad), *args)


@helper
def _dist2(rows: FloatArray, r: int, xs: Padded) -> float:
    """|x - c|^2 for the centre c in row r of ``rows`` (of C or of the forest), over the A axes of the padded
    x, summed in order (0 + a^2 is a^2 exactly, so three axes give the bits of a * a + b * b + c * c)."""
    s = 0.0
    for j in range(len(xs)):
        d = xs[j] - rows[r, j]
        s += d * d
    return s
