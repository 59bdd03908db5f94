"""The nearest-prototype search of a map with orientation (k > 3): a forest of k-d trees over the centres.

Why a second structure: when no prototype lies within the cutoff of a query, the map answers with the
linear model of the nearest one. The hash grid spans positions only (:mod:`gbds.learning._llm_grid`), so
its shells of cells can only stop once they reach as far in position as the nearest prototype lies in
6-D; for Direction Sampling in pose space that is 1.4 cutoffs at the median and 2.2 at the 90th
percentile, and every prototype of every cell on the way has some orientation: the shells then cost many
times the 3-D search, for a large share of the targets (docs/performance.md).

The forest (Bentley and Saxe's logarithmic method): prototypes are numbered in insertion order, and the
first ``(P // BUFFER) * BUFFER`` of them are split into consecutive ranges of ``BUFFER * 2^i``, one per set
bit i of ``P // BUFFER``, oldest and largest first; the newest ``P % BUFFER`` form the buffer, searched
one by one. Each range holds a balanced k-d tree, built once when the range forms (inserting prototype P
- 1 merges the ranges below it when P is a multiple of BUFFER), so each prototype is built into about
log2(P / BUFFER) trees in all. The trees are implicit: a range [a, b) of more than ``LEAF`` rows splits
at its middle row m = (a + b) // 2, on the axis of largest spread, rows [a, m) at or below the split value
and rows [m, b) at or above it. Row i of ``kd_order`` is (prototype index, split axis at i); row i of
``kd_rows`` is (that prototype's centre (A), split value at i), so a leaf's centres are contiguous.

The search returns the prototype of smallest (squared distance, index): pruning only subtrees whose
bound is strictly larger keeps ties, so it agrees with every other exact search of the map, bit for bit,
and the forest, rebuilt from the centres in index order, is not part of the map's state.
"""

from __future__ import annotations

import numpy as np

from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds.learning._llm_grid import _AXES, Padded, _dist2, axes_of

#: Prototypes searched one by one before they form a tree.
BUFFER = 128
#: Rows of a k-d tree node searched one by one: 32 searched Direction Sampling's fallback targets 1.4x
#: faster than 8 (COMAN, pose, 10^5 samples; 16 and 64 were slower than 32, docs/performance.md).
LEAF = 32
#: Factor on a box's incremental squared distance: the bound's few roundings stay far below 1e-12 of it.
_BOUND_SLACK = 1.0 - 1e-12
#: Depth of the search and build stacks: a tree of 2^62 rows is 60 levels deep.
_STACK = 128


def uses_forest(k: int) -> bool:
    """Whether a map with task dimension k searches its nearest prototypes in a forest (k > 3).

    Args:
        k: the task dimension.

    Returns:
        True for k > 3.
    """
    return k > _AXES


def new_forest(capacity: int, k: int) -> tuple[IntArray, FloatArray]:
    """Empty forest rows (kd_order, kd_rows) for ``capacity`` prototypes of a map with task dimension k
    (no rows when it uses none, k <= 3).

    Args:
        capacity: the prototypes the map has room for.
        k: the task dimension.

    Returns:
        kd_order (rows, 2) and kd_rows (rows, A + 1).
    """
    rows = capacity if uses_forest(k) else 0
    return np.zeros((rows, 2), dtype=np.int64), np.zeros((rows, axes_of(k) + 1))


@helper
def _swap(kd_order: IntArray, kd_rows: FloatArray, i: int, j: int, a: int) -> None:
    """Swap rows i and j (their prototype and its A centre coordinates)."""
    p = kd_order[i, 0]
    kd_order[i, 0] = kd_order[j, 0]
    kd_order[j, 0] = p
    for c in range(a):
        v = kd_rows[i, c]
        kd_rows[i, c] = kd_rows[j, c]
        kd_rows[j, c] = v


@helper
def _select(kd_order: IntArray, kd_rows: FloatArray, lo: int, hi: int, m: int, axis: int, a: int) -> None:
    """Reorder rows [lo, hi] so that row m holds the value of rank m - lo on ``axis``, rows before it no
    larger and rows after it no smaller (Wirth's selection, linear on average)."""
    while lo < hi:
        pivot = kd_rows[m, axis]
        i = lo
        j = hi
        while i <= j:
            while kd_rows[i, axis] < pivot:
                i += 1
            while pivot < kd_rows[j, axis]:
                j -= 1
            if i <= j:
                _swap(kd_order, kd_rows, i, j, a)
                i += 1
                j -= 1
        if j < m:
            lo = i
        if m < i:
            hi = j


@helper
def _build(C: FloatArray, kd_order: IntArray, kd_rows: FloatArray, lo: int, hi: int) -> None:
    """Build the tree of prototypes [lo, hi) (centres: rows of C) into rows [lo, hi)."""
    a = C.shape[1]
    for i in range(lo, hi):
        kd_order[i, 0] = i
        kd_order[i, 1] = 0
        for c in range(a):
            kd_rows[i, c] = C[i, c]
        kd_rows[i, a] = 0.0
    stack = np.empty((_STACK, 2), dtype=np.int64)
    stack[0, 0] = lo
    stack[0, 1] = hi
    top = 1
    while top > 0:
        top -= 1
        s, e = stack[top, 0], stack[top, 1]
        if e - s <= LEAF:
            continue
        axis = 0
        spread = -1.0
        for c in range(a):
            low = np.inf
            high = -np.inf
            for i in range(s, e):
                low = min(low, kd_rows[i, c])
                high = max(high, kd_rows[i, c])
            if high - low > spread:
                spread = high - low
                axis = c
        m = (s + e) // 2
        _select(kd_order, kd_rows, s, e - 1, m, axis, a)
        kd_order[m, 1] = axis
        kd_rows[m, a] = kd_rows[m, axis]
        stack[top, 0], stack[top, 1] = s, m
        stack[top + 1, 0], stack[top + 1, 1] = m, e
        top += 2


@entry
def build_forest(C: FloatArray, kd_order: IntArray, kd_rows: FloatArray, P: int) -> None:
    """Build every tree of a map with P prototypes (centres: rows of C), as :func:`forest_insert` would.

    Args:
        C: the centres (>= P, A).
        kd_order: out: rows (>= P, 2).
        kd_rows: out: rows (>= P, A + 1).
        P: the number of prototypes.
    """
    trees = P // BUFFER
    lo = 0
    for bit in range(62, -1, -1):
        if (trees >> bit) & 1:
            _build(C, kd_order, kd_rows, lo, lo + (BUFFER << bit))
            lo += BUFFER << bit


@entry
def build_tree(C: FloatArray, kd_order: IntArray, kd_rows: FloatArray, P: int) -> None:
    """One k-d tree over the first P centres (rows [0, P)), laid out as each tree of the forest: for a set
    of centres that no longer grows and is searched often (a learned inverse's prototypes,
    :mod:`gbds.ik._start_index`), where the forest's log2(P / BUFFER) trees cost that many descents.

    Args:
        C: the centres (>= P, A).
        kd_order: out: rows (>= P, 2).
        kd_rows: out: rows (>= P, A + 1).
        P: the number of centres.
    """
    _build(C, kd_order, kd_rows, 0, P)


@helper
def forest_insert(C: FloatArray, kd_order: IntArray, kd_rows: FloatArray, P: int) -> None:
    """Prototype P - 1 was just inserted (P now): merge the ranges it completes into one tree.

    Args:
        C: the centres (>= P, A).
        kd_order: the forest's rows (>= P, 2).
        kd_rows: the forest's rows (>= P, A + 1).
        P: the number of prototypes now.
    """
    if P % BUFFER == 0:
        trees = P // BUFFER
        t = 0
        while (trees >> t) & 1 == 0:
            t += 1
        _build(C, kd_order, kd_rows, P - (BUFFER << t), P)


@helper
def _search_tree(
    xs: Padded,
    kd_order: IntArray,
    kd_rows: FloatArray,
    lo: int,
    hi: int,
    best_p: int,
    best_d2: float,
    stack: IntArray,
    bounds: FloatArray,
    gaps: FloatArray,
) -> tuple[int, float]:
    """(best_p, best_d2) after the tree of rows [lo, hi), nearer half first.

    Each node on the stack carries the squared distance from x to its box (``bounds``) and that distance
    per axis (a row of ``gaps``): a far half's box differs from its parent's on the split axis only, so its
    bound replaces that axis's term (Arya and Mount's incremental distance), shrunk by
    :data:`_BOUND_SLACK` so that rounding can never prune a prototype at the best distance.
    """
    a = len(xs)
    stack[0, 0] = lo
    stack[0, 1] = hi
    bounds[0] = 0.0
    for j in range(a):
        gaps[0, j] = 0.0
    top = 1
    while top > 0:
        top -= 1
        s, e, bound = stack[top, 0], stack[top, 1], bounds[top]
        if bound > best_d2:
            continue
        if e - s <= LEAF:
            for i in range(s, e):
                d2 = _dist2(kd_rows, i, xs)
                p = kd_order[i, 0]
                if d2 < best_d2 or (d2 == best_d2 and p < best_p):
                    best_p = p
                    best_d2 = d2
            continue
        m = (s + e) // 2
        axis = kd_order[m, 1]
        gap = xs[axis] - kd_rows[m, a]
        old = gaps[top, axis]
        far = max(bound, (bound - old * old + gap * gap) * _BOUND_SLACK)
        for j in range(a):  # the near half (popped first) keeps the parent's gaps, the far one moves one
            gaps[top + 1, j] = gaps[top, j]
        gaps[top, axis] = gap
        if gap < 0.0:
            stack[top, 0], stack[top, 1], bounds[top] = m, e, far
            stack[top + 1, 0], stack[top + 1, 1], bounds[top + 1] = s, m, bound
        else:
            stack[top, 0], stack[top, 1], bounds[top] = s, m, far
            stack[top + 1, 0], stack[top + 1, 1], bounds[top + 1] = m, e, bound
        top += 2
    return best_p, best_d2


@helper
def forest_nearest(
    xs: Padded,
    C: FloatArray,
    kd_order: IntArray,
    kd_rows: FloatArray,
    P: int,
    best_p: int,
    best_d2: float,
) -> int:
    """The prototype nearest to x (padded: xs), of smallest index among equals.

    Args:
        xs: the query, padded to the A axes.
        C: the centres (>= P, A).
        kd_order: the forest's rows.
        kd_rows: the forest's rows.
        P: the number of prototypes (>= 1).
        best_p: a prototype already seen (or EMPTY), whose squared distance is ``best_d2``.
        best_d2: its squared distance (inf with none).

    Returns:
        The nearest prototype's index.
    """
    stack = np.empty((_STACK, 2), dtype=np.int64)
    bounds = np.empty(_STACK)
    gaps = np.empty((_STACK, len(xs)))
    trees = P // BUFFER
    lo = 0
    for bit in range(62, -1, -1):
        if (trees >> bit) & 1:
            best_p, best_d2 = _search_tree(
                xs, kd_order, kd_rows, lo, lo + (BUFFER << bit), best_p, best_d2, stack, bounds, gaps
            )
            lo += BUFFER << bit
    for p in range(lo, P):
        d2 = _dist2(C, p, xs)
        if d2 < best_d2 or (d2 == best_d2 and p < best_p):
            best_p = p
            best_d2 = d2
    return best_p
