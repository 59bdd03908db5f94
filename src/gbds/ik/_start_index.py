"""The learned inverse's index of the map's prototypes, built once per solver: a target's K nearest
prototypes, exactly, in all the task space's coordinates (a pose map's scaled orientation too), for the
compiled solve's starts and its trust (:mod:`gbds.ik._solve_kernel`, :mod:`gbds.ik.trust`): one search
serves both.

The map's own query blends every prototype within its cutoff, a few hundred rows scattered over a map of
tens of megabytes: most of a single solve's time went to those reads (docs/ik.md). A start for the damped
least squares needs less: the linear model of the prototype nearest to the target, W_p (x* - c_p) / d +
o_p, and of the next nearest ones for the retries; the trust needs the nearest one's error and distance.

The index is one balanced k-d tree over the centres (:func:`~gbds.learning.compiled.build_tree`, the layout of
each tree of the map's forest; the map no longer grows here, so one tree replaces the forest's log2(P / 128)
trees, each a descent of its own): a range of rows [s, e) splits at its middle row m, rows [s, m) at or below
the split value on the split axis, rows [m, e) at or above. The split nodes are kept apart from the rows, in
heap order (a few hundred kilobytes for 10^6 prototypes, which stay in cache between calls where the rows'
tens of megabytes do not; docs/ik.md has the measurements). The search keeps the K best (squared distance,
then index) and visits the nearer half first; each node carries the squared distance from x to its box,
updated on the split axis alone (Arya and Mount), and a node is skipped only where that bound exceeds the K-th
best, so ties are kept and the answer is the exact K nearest (ties to the lower index) wherever the target
lies: far from every prototype too, where a grid over positions would visit thousands of prototypes of other
orientations.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray, IntArray
from gbds.learning.compiled import TREE_LEAF, build_tree

__all__ = ["NO_PROTOTYPE", "StartIndex", "nearest_prototypes", "start_index"]

#: No prototype (an empty slot of the search's results).
NO_PROTOTYPE = -1
#: The coordinates of the index's centres: a task vector's at most, the others zero.
_AXES = 6
#: A target zero-padded to :data:`_AXES` coordinates (held in registers by the search).
Padded = tuple[float, float, float, float, float, float]
#: Depth of the search's stack: a tree of 2^62 rows is 60 levels deep, each level pushing two nodes.
_STACK = 128
#: Factor on a box's incremental squared distance: the bound's few roundings stay far below 1e-12 of it.
_BOUND_SLACK = 1.0 - 1e-12


class StartIndex(NamedTuple):
    """The prototypes' k-d tree (numba takes the record as it is).

    Attributes:
        centres: the centres (P, 6) in the tree's row order, zero-padded to :data:`_AXES` coordinates.
        ids: the prototype of each row (P,).
        axes: each split node's axis, nodes numbered as a heap (the root 1, a node h's halves 2h and 2h + 1).
        splits: each split node's value (as ``axes``): rows [s, m) of its range [s, e), m = (s + e) // 2,
            lie at or below it, rows [m, e) at or above.
        P: the prototypes.
    """

    centres: FloatArray
    ids: IntArray
    axes: NDArray[np.int8]
    splits: FloatArray
    P: int


def start_index(C: FloatArray, P: int) -> StartIndex:
    """The index of the first P centres of a map.

    Args:
        C: the map's centres (>= P, A), A <= 6 [m] (a pose map's orientation coordinates scaled as its task
            vectors).
        P: the prototypes (>= 0).

    Returns:
        The index.
    """
    centres = np.zeros((P, _AXES))
    centres[:, : C.shape[1]] = C[:P]
    order = np.zeros((P, 2), dtype=np.int64)
    rows = np.zeros((P, _AXES + 1))
    build_tree(centres, order, rows, P)
    levels, size = 0, P  # the split levels: the largest range at depth d holds ceil(P / 2^d) rows
    while size > TREE_LEAF:
        size, levels = (size + 1) // 2, levels + 1
    axes, splits = np.zeros(1 << levels, np.int8), np.zeros(1 << levels)
    _heap(order, rows, P, axes, splits)
    return StartIndex(np.ascontiguousarray(rows[:, :_AXES]), order[:, 0].copy(), axes, splits, P)


@entry
def _heap(order: IntArray, rows: FloatArray, P: int, axes: NDArray[np.int8], splits: FloatArray) -> None:
    """The tree's split nodes (the layout of :func:`~gbds.learning.compiled.build_tree`: a range's split axis
    and value at its middle row) into heap order, a few hundred kilobytes that stay in cache between
    searches where the rows' tens of megabytes do not."""
    stack = np.empty((_STACK, 3), np.int64)
    stack[0, 0], stack[0, 1], stack[0, 2] = 0, P, 1
    top = 1
    while top > 0:
        top -= 1
        s, e, h = stack[top, 0], stack[top, 1], stack[top, 2]
        if e - s <= TREE_LEAF:
            continue
        m = (s + e) // 2
        axes[h] = order[m, 1]
        splits[h] = rows[m, _AXES]
        stack[top, 0], stack[top, 1], stack[top, 2] = s, m, 2 * h
        stack[top + 1, 0], stack[top + 1, 1], stack[top + 1, 2] = m, e, 2 * h + 1
        top += 2


@inlined
def _padded(x: FloatArray) -> Padded:
    """x (k,), k <= 6, zero-padded to :data:`_AXES` coordinates."""
    k = x.shape[0]
    return (
        x[0],
        x[1] if k > 1 else 0.0,
        x[2] if k > 2 else 0.0,
        x[3] if k > 3 else 0.0,
        x[4] if k > 4 else 0.0,
        x[5] if k > 5 else 0.0,
    )


@inlined
def _keep(p: int, d2: float, found: IntArray, dist2: FloatArray, count: int) -> int:
    """Insert prototype p at squared distance d2 into the sorted lists (nearest first, ties to the lower
    index, at most len(found)); returns the new count."""
    K = found.shape[0]
    if count == K and (d2 > dist2[K - 1] or (d2 == dist2[K - 1] and p > found[K - 1])):
        return count
    i = count if count < K else K - 1
    while i > 0 and (dist2[i - 1] > d2 or (dist2[i - 1] == d2 and found[i - 1] > p)):
        if i < K:
            found[i] = found[i - 1]
            dist2[i] = dist2[i - 1]
        i -= 1
    found[i] = p
    dist2[i] = d2
    return min(count + 1, K)


@helper
def nearest_prototypes(x: FloatArray, index: StartIndex, found: IntArray, dist2: FloatArray) -> int:
    """The K = len(found) prototypes nearest to x, nearest first (ties to the lower index).

    Args:
        x: the target (k,) (a task vector, k <= 6).
        index: the index.
        found: written with the prototypes' indices (K,).
        dist2: written with their squared distances to x (K,).

    Returns:
        How many were found: min(K, P).
    """
    K, P, rows, ids = found.shape[0], index.P, index.centres, index.ids
    if P == 0 or K == 0:
        return 0
    xs = _padded(x)
    stack = np.empty((_STACK, 3), np.int64)
    bounds = np.empty(_STACK)
    gaps = np.empty((_STACK, _AXES))
    gaps[0, :] = 0.0
    stack[0, 0], stack[0, 1], stack[0, 2], bounds[0] = 0, P, 1, 0.0
    top, count, worst = 1, 0, np.inf
    while top > 0:
        top -= 1
        s, e, h, bound = stack[top, 0], stack[top, 1], stack[top, 2], bounds[top]
        if bound > worst:
            continue
        if e - s <= TREE_LEAF:
            for i in range(s, e):
                d2 = 0.0
                for j in range(_AXES):  # the padded axes add 0.0: the bits of the sum over k axes
                    d = xs[j] - rows[i, j]
                    d2 += d * d
                if d2 <= worst:
                    count = _keep(ids[i], d2, found, dist2, count)
                    worst = dist2[K - 1] if count == K else np.inf
            continue
        m = (s + e) // 2
        axis = index.axes[h]
        gap = xs[axis] - index.splits[h]
        old = gaps[top, axis]
        far = max(bound, (bound - old * old + gap * gap) * _BOUND_SLACK)
        for j in range(_AXES):  # the near half (popped first) keeps the parent's gaps, the far one moves one
            gaps[top + 1, j] = gaps[top, j]
        gaps[top, axis] = gap
        low, high = (s, m, 2 * h), (m, e, 2 * h + 1)
        near, other = (low, high) if gap < 0.0 else (high, low)
        stack[top, 0], stack[top, 1], stack[top, 2], bounds[top] = other[0], other[1], other[2], far
        stack[top + 1, 0], stack[top + 1, 1], stack[top + 1, 2], bounds[top + 1] = (
            near[0],
            near[1],
            near[2],
            bound,
        )
        top += 2
    return count
