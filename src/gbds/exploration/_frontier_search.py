"""The frontier's goal search and aiming kernels: the nearest live frontier cells to the robot, found
through the block index searched outwards from the robot's block, and the direction towards the goal.
"""

from __future__ import annotations

import math

import numpy as np

from gbds import _hashgrid as hg
from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds.exploration._frontier_kernels import (
    _BLOCK,
    _GOAL,
    _HI,
    _LIMIT,
    _LO,
    _N_LIVE,
    _NEXT,
    _TRIES,
    FrontierArrays,
    _kill,
)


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
def aim(f: FrontierArrays, x: FloatArray, draws: FloatArray, params: FloatArray, out: FloatArray) -> int:
    """A unit direction from x towards the goal cell, after counting the last attempt at it.

    Args:
        f: the frontier's arrays, updated.
        x: the position (k,) [m] the direction starts from.
        draws: k + 2 standard normals: the first two, through the normal CDF, are the uniforms that
            decide a uniform direction and which of the nearest goals; the other k the random direction
            (or spread).
        params: [cell, p_random, spread, max_tries, choices].
        out: written with the unit direction (k,).

    Returns:
        The goal's row, or -1 for a uniform direction.
    """
    table, blocks, meta, centres, status = f.table, f.blocks, f.meta, f.centres, f.status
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
