"""The regions' state and kernels: a goal's competence into its box's window, and the split of a box that
holds too many goals (:class:`~gbds.exploration.regions.Regions` is their Python face)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray

__all__ = ["BOXES", "GOALS", "RegionArrays", "regions_add", "regions_full", "window_progress"]

#: Entries of ``RegionArrays.sizes``: the boxes and the goals in use (the arrays hold room for more).
BOXES, GOALS = 0, 1


class RegionArrays(NamedTuple):
    """The regions' state; the first ``sizes[BOXES]`` boxes and ``sizes[GOALS]`` goals are in use.

    Attributes:
        lo: the boxes' lower bounds (capacity, k) [m] (-inf: unbounded).
        hi: their upper bounds (capacity, k) [m] (inf: unbounded).
        recent: each box's last competences (capacity, window) [m], the newest last.
        counts: the goals in each box (capacity,).
        interest: each box's competence progress (capacity,) [m].
        goals: every goal (goal capacity, k) [m], in the order they came.
        competence: their competences (goal capacity,) [m].
        box: the box each goal lies in (goal capacity,).
        sizes: [boxes, goals] in use.
        max_goals: a box holding more goals than this is split.
    """

    lo: FloatArray
    hi: FloatArray
    recent: FloatArray
    counts: IntArray
    interest: FloatArray
    goals: FloatArray
    competence: FloatArray
    box: IntArray
    sizes: IntArray
    max_goals: int


@entry
def regions_full(r: RegionArrays) -> bool:
    """Whether one more goal, and the split it may cause, needs the arrays to grow first.

    Args:
        r: the regions' arrays.

    Returns:
        True when they must grow.
    """
    return bool(r.sizes[GOALS] >= r.goals.shape[0] or r.sizes[BOXES] >= r.lo.shape[0])


@entry
def window_progress(window: FloatArray, count: int) -> float:
    """A box's interest: |mean of the newer half - mean of the older half| of its last values.

    Args:
        window: the last competences (w,) [m], the newest last.
        count: the competences recorded in all (only the last min(count, w) count).

    Returns:
        The progress [m]; 0 with fewer than 2 values.
    """
    w = window.shape[0]
    n = min(count, w)
    if n < 2:
        return 0.0
    h = n // 2
    older = 0.0
    newer = 0.0
    for j in range(h):
        older += window[w - n + j]
        newer += window[w - h + j]
    return abs(newer - older) / h


@helper
def _split(r: RegionArrays, box: int) -> None:
    """Cut a box along its goals' widest spread at their median: the lower half keeps the index, the upper
    half becomes a new box (room for it must exist)."""
    g, k = r.sizes[GOALS], r.goals.shape[1]
    count = 0
    for i in range(g):
        if r.box[i] == box:
            count += 1
    rows = np.empty(count, np.int64)
    count = 0
    for i in range(g):
        if r.box[i] == box:
            rows[count] = i
            count += 1
    axis, widest = 0, -math.inf
    for j in range(k):
        lo, hi = math.inf, -math.inf
        for n in range(count):
            v = r.goals[rows[n], j]
            lo = min(lo, v)
            hi = max(hi, v)
        if hi - lo > widest:  # the first widest axis, as np.argmax
            axis, widest = j, hi - lo
    values = np.empty(count)
    for n in range(count):
        values[n] = r.goals[rows[n], axis]
    cut = np.median(values)
    upper = values >= cut
    n_upper = int(upper.sum())
    if n_upper == 0 or n_upper == count:  # every goal on one side: no cut separates them
        return
    new = r.sizes[BOXES]
    r.sizes[BOXES] = new + 1
    r.lo[new, :] = r.lo[box]
    r.hi[new, :] = r.hi[box]
    r.hi[box, axis] = cut
    r.lo[new, axis] = cut
    for n in range(count):
        if upper[n]:
            r.box[rows[n]] = new
    w = r.recent.shape[1]
    for b, side in ((box, False), (new, True)):
        mine = rows[upper == side]  # in the order the goals came
        last = mine[max(0, mine.shape[0] - w) :]
        r.recent[b, :] = 0.0
        for n in range(last.shape[0]):
            r.recent[b, w - last.shape[0] + n] = r.competence[last[n]]
        r.counts[b] = mine.shape[0]
        r.interest[b] = window_progress(r.recent[b], r.counts[b])


@entry
def regions_add(r: RegionArrays, box: int, goal: FloatArray, competence: float) -> None:
    """Record a goal's competence in its box (room for it and a split must exist, see
    :func:`regions_full`): the box's window shifts, its interest is the window's progress, and a box
    that then holds more than ``max_goals`` goals is split.

    Args:
        r: the arrays, updated.
        box: the index of the box the goal was drawn in.
        goal: the goal (k,) [m].
        competence: minus the distance [m] between the goal and the nearest position reached for it.
    """
    g = r.sizes[GOALS]
    r.goals[g, :] = goal
    r.competence[g] = competence
    r.box[g] = box
    r.sizes[GOALS] = g + 1
    w = r.recent.shape[1]
    for j in range(w - 1):
        r.recent[box, j] = r.recent[box, j + 1]
    r.recent[box, w - 1] = competence
    r.counts[box] += 1
    r.interest[box] = window_progress(r.recent[box], r.counts[box])
    if r.counts[box] > r.max_goals:
        _split(r, box)
