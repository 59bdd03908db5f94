"""The learned inverse's index of the map's prototypes, built once per solver: the nearest prototypes of a
target in a few contiguous reads, for the compiled solve's starts (:mod:`gbds.ik._solve_kernel`).

The map's own query blends every prototype within its cutoff, a few hundred rows scattered over a map of
tens of megabytes: most of a single solve's time went to those reads (docs/ik.md). A start for the damped
least squares needs less: the linear model of the prototype nearest to the target, W_p (x* - c_p) / d +
o_p, and of the next nearest ones for the retries. The index holds a copy of the centres sorted by a
dense grid over their position coordinates (cells of the map's radius d), so that the cells around a
target are a few runs of consecutive rows; the search walks the target's cell and the shell of cells
around it, and stops early where no unseen prototype can be nearer than the K-th found (a prototype r + 1
shells out lies at least r cells away in position, a lower bound of its distance in all A coordinates).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gbds._numba import helper, inlined
from gbds._typing import FloatArray, IntArray

__all__ = ["NO_PROTOTYPE", "StartIndex", "certain_nearest", "nearest_prototypes", "start_index"]

#: The most grid cells the index allocates (its offsets array: 32 MB); a wider map gets wider cells.
_MAX_CELLS = 1 << 22
#: The shells the search walks at most: the cells next to the target's. Beyond them it takes the nearest
#: it found (a start need not be the nearest prototype: a pose map's nearest in all six coordinates can lie
#: several cells away in position, past thousands of prototypes of other orientations).
_MAX_SHELLS = 1
#: The prototypes an occupied cell holds at most on average: cells of the radius d hold about one of a
#: position map's, and 27 of a pose map's (panda, 10^6 samples), which then get cells that much smaller.
_OCCUPANCY = 2.0
#: No prototype (an empty slot of the search's results).
NO_PROTOTYPE = -1


class StartIndex(NamedTuple):
    """The prototypes' centres in grid order (numba takes the record as it is).

    Attributes:
        centres: the centres c_p (P, A), rows sorted by their grid cell, then by prototype index.
        order: the prototype index of each row (P,).
        offsets: the first row of each cell, cells in C order over (dims), and P at the end.
        origin: the grid's corner (3,) [m]: the smallest centre coordinates.
        dims: the cells per axis (3,).
        cell: the cells' edge [m].
    """

    centres: FloatArray
    order: IntArray
    offsets: IntArray
    origin: FloatArray
    dims: IntArray
    cell: float


def start_index(C: FloatArray, P: int, radius: float) -> StartIndex:
    """The index of the first P centres of a map (its rows zero-padded to A axes).

    Args:
        C: the map's centres (>= P, A) [m] (a pose map's orientation coordinates scaled as its task vectors).
        P: the prototypes (>= 0).
        radius: the map's radius d [m]: the cells' edge, widened if the grid would hold too many cells.

    Returns:
        The index.
    """
    centres = np.ascontiguousarray(C[:P])
    if P == 0:  # the search finds nothing: the map's own answer (home) is the start
        return StartIndex(
            centres, np.empty(0, np.int64), np.zeros(2, np.int64), np.zeros(3), np.ones(3, np.int64), 1.0
        )
    position = centres[:, :3]
    origin = position.min(axis=0)
    extent = position.max(axis=0) - origin
    cell = float(radius)
    flat, dims, cell = _cells(position - origin, extent, cell)
    # a pose map holds prototypes of many orientations at one position: smaller cells for it
    occupancy = P / len(np.unique(flat))
    if occupancy > _OCCUPANCY:
        cell *= (_OCCUPANCY / occupancy) ** (1.0 / 3.0)
        flat, dims, cell = _cells(position - origin, extent, cell)
    order = np.argsort(flat, kind="stable").astype(np.int64)
    offsets = np.zeros(int(np.prod(dims)) + 1, dtype=np.int64)
    np.cumsum(np.bincount(flat, minlength=len(offsets) - 1), out=offsets[1:])
    return StartIndex(np.ascontiguousarray(centres[order]), order, offsets, origin, dims, cell)


def _cells(offset: FloatArray, extent: FloatArray, cell: float) -> tuple[IntArray, IntArray, float]:
    """Each centre's cell (C order) of a grid of cells ``cell`` wide over ``extent``, at most
    :data:`_MAX_CELLS` of them (wider cells otherwise), the cells per axis and their edge [m]."""
    while np.prod(np.floor(extent / cell) + 1.0) > _MAX_CELLS:
        cell *= 2.0
    dims = (np.floor(extent / cell) + 1.0).astype(np.int64)
    ijk = np.minimum(np.floor(offset / cell).astype(np.int64), dims - 1)
    return (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2], dims, cell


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


@inlined
def _run(
    x: FloatArray, index: StartIndex, lo: int, hi: int, found: IntArray, dist2: FloatArray, count: int
) -> int:
    """Every row of the index from ``lo`` to ``hi`` against x (k,); returns the count kept."""
    centres, order = index.centres, index.order
    k = x.shape[0]
    for r in range(lo, hi):
        d2 = 0.0
        for j in range(k):  # the padded axes beyond k are zero in x and in every centre
            d = x[j] - centres[r, j]
            d2 += d * d
        count = _keep(order[r], d2, found, dist2, count)
    return count


@helper
def nearest_prototypes(x: FloatArray, index: StartIndex, found: IntArray, dist2: FloatArray) -> int:
    """The K = len(found) prototypes nearest to x, nearest first, by the shells of cells around x's.

    Args:
        x: the target (k,) (a task vector).
        index: the index.
        found: written with the prototypes' indices (K,).
        dist2: written with their squared distances to x (K,).

    Returns:
        How many were found: K, fewer where the shells searched hold fewer, 0 where x lies off the grid.
    """
    origin, dims, cell, offsets = index.origin, index.dims, index.cell, index.offsets
    c = np.empty(3, np.int64)
    for a in range(3):
        u = (x[a] - origin[a]) / cell if a < x.shape[0] else 0.0
        if not (0.0 <= u < dims[a]):
            return 0
        c[a] = math.floor(u)
    count = 0
    for r in range(_MAX_SHELLS + 1):
        for i in range(max(c[0] - r, 0), min(c[0] + r, dims[0] - 1) + 1):
            for j in range(max(c[1] - r, 0), min(c[1] + r, dims[1] - 1) + 1):
                row = (i * dims[1] + j) * dims[2]
                lo_z, hi_z = max(c[2] - r, 0), min(c[2] + r, dims[2] - 1)
                if abs(i - c[0]) == r or abs(j - c[1]) == r:  # on the shell: the whole run along z
                    count = _run(x, index, offsets[row + lo_z], offsets[row + hi_z + 1], found, dist2, count)
                    continue
                for z in (c[2] - r, c[2] + r):  # inside: the shell's two cells at either end of the run
                    if 0 <= z < dims[2]:
                        count = _run(x, index, offsets[row + z], offsets[row + z + 1], found, dist2, count)
        # every prototype not seen yet lies at least r cells away in position
        if count == found.shape[0] and dist2[count - 1] <= (r * cell) ** 2:
            break
    return count


@helper
def certain_nearest(x: FloatArray, index: StartIndex, found: IntArray, dist2: FloatArray) -> bool:
    """The prototype nearest to x into found[0] (its squared distance into dist2[0]), and whether it is
    the nearest of all: no prototype beyond the shells searched can be closer (a target far from every
    prototype is not certain, and its caller searches otherwise).

    Args:
        x: the target (k,) (a task vector).
        index: the index.
        found: written with the prototype's index (>= 1,).
        dist2: written with its squared distance to x (>= 1,).

    Returns:
        Whether found[0] is the nearest prototype to x (ties to the lower index).
    """
    count = nearest_prototypes(x, index, found[:1], dist2[:1])
    return count > 0 and dist2[0] <= (_MAX_SHELLS * index.cell) ** 2
