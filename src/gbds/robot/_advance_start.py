"""The start's memo of a conservative advancement segment (:func:`~gbds.robot._advance_kernels.advance`):
a segment where a group rests (closer than the stop clearance at its start) mostly stops at its first
check, at its start; the groups that check evaluates are kept before it, and restored where the segment
ends at its start, so that the memo holds the start's evaluation (the loop's float32 re-check of a q+ equal
to q_from then needs no evaluation) without copying every group's; and the element-by-element copies
the memo is set with."""

from __future__ import annotations

from gbds._numba import inlined
from gbds._typing import FloatArray, IntArray
from gbds.robot._advance_arrays import Advance


@inlined
def _copy(dst: FloatArray, src: FloatArray) -> None:
    """dst = src (1-D), element by element: a slice assignment may copy its source through a temporary
    array, which a kernel without numba's runtime cannot allocate."""
    for i in range(dst.shape[0]):
        dst[i] = src[i]


@inlined
def _copy3(dst: FloatArray, src: FloatArray) -> None:
    """:func:`_copy` of 3-D arrays."""
    for i in range(dst.shape[0]):
        for j in range(dst.shape[1]):
            for k in range(dst.shape[2]):
                dst[i, j, k] = src[i, j, k]


@inlined
def _keep_start(g: Advance, todo: IntArray, m: int) -> None:
    """Before the first check overwrites them (groups todo[:m]): their start clearances and nearness,
    and the pair bounds of those near at the start (no other group's are read), into ``start_memo``:
    its count, then group by group its index, clearance, nearness and, when near, its pairs'
    ``pair_bound``, ``pair_own`` and ``pair_normal``."""
    start, memo, near, at = g.group_start, g.start_memo, g.near, 1
    for t in range(m):
        k = todo[t]
        memo[at], memo[at + 1], memo[at + 2] = k, g.memo_d[k], near[k]
        at += 3
        if near[k] == 0:
            continue
        for i in range(start[k], start[k + 1]):
            memo[at], memo[at + 1] = g.pair_bound[i], g.pair_own[i]
            for e in range(3):
                memo[at + 2 + e] = g.pair_normal[i, e]
            at += 5
    memo[0] = m


@inlined
def _restore_start(g: Advance, q_from: FloatArray) -> None:
    """The memo set back to the start's evaluation (:func:`_keep_start`; no other group was evaluated,
    and any check at s = 0 evaluates q_from itself): the same numbers a fresh evaluation of q_from
    gives, a pure function of the posture."""
    start, memo, at = g.group_start, g.start_memo, 1
    for _ in range(int(memo[0])):
        k = int(memo[at])
        g.memo_d[k], g.near[k] = memo[at + 1], int(memo[at + 2])
        at += 3
        if g.near[k] == 0:
            continue
        for i in range(start[k], start[k + 1]):
            g.pair_bound[i], g.pair_own[i] = memo[at], int(memo[at + 1])
            for e in range(3):
                g.pair_normal[i, e] = memo[at + 2 + e]
            at += 5
    _copy(g.memo_q, q_from)
    g.memo_valid[0] = 1
