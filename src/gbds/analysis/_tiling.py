"""The alpha shape tile by tile: one tile's Delaunay tetrahedra of circumradius < R, the k-d tiling of
space, and the pool of worker processes that triangulates the tiles.

A tile owns the tetrahedra whose circumcentre (or, for circumradius >= R, centroid) lies in its half-open
box; it is triangulated with the points within the margin of the box, so that every tetrahedron it
keeps is Delaunay in the whole cloud.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry
from gbds._typing import FloatArray
from gbds.analysis.delaunay import Engine, Int32Array, spans_volume, tetrahedralise

__all__ = ["BITS", "Candidates", "Tile", "make_tiles", "run_tiles", "triangulate"]

BITS = np.array([1, 2, 4, 8], dtype=np.uint8)
"""Bit j of a candidate's open-face mask: the face opposite vertex j."""


class Candidates(NamedTuple):
    """Tetrahedra of one triangulation with circumradius < R and circumcentre in the tile."""

    tets: Int32Array  # (M, 4) indices into the triangulated points, positively oriented
    volumes: FloatArray  # (M,) [m^3]
    open: NDArray[np.uint8]  # (M,) bit j: the neighbour opposite vertex j is not a candidate
    owned_volume: float  # [m^3] summed over all tetrahedra this tile owns, for the sliver threshold
    owned_count: int


@entry
def _classify(
    points: FloatArray,
    simplices: Int32Array,
    neighbours: Int32Array,
    lo: FloatArray,
    hi: FloatArray,
    radius: float,
) -> tuple[NDArray[np.bool_], FloatArray, float, int]:
    """One pass over a triangulation, in place: sort each row of ``simplices`` ascending (permuting
    ``neighbours`` alike), then swap its last two vertices if that makes it positively oriented.

    Returns the candidate mask (circumradius < ``radius`` and circumcentre in [lo, hi)), the volume
    [m^3] of each tetrahedron, and the volume and count of the tetrahedra the box owns.
    """
    m = simplices.shape[0]
    candidate = np.zeros(m, dtype=np.bool_)
    volume = np.empty(m)
    owned_volume = 0.0
    owned_count = 0
    for t in range(m):
        # Ascending vertex order: a tetrahedron found by several tiles then gets bit-identical
        # geometry, so it passes the circumradius and ownership tests in all of them or in none.
        for i in range(1, 4):
            j = i
            while j > 0 and simplices[t, j - 1] > simplices[t, j]:
                simplices[t, j - 1], simplices[t, j] = simplices[t, j], simplices[t, j - 1]
                neighbours[t, j - 1], neighbours[t, j] = neighbours[t, j], neighbours[t, j - 1]
                j -= 1
        a = simplices[t, 0]
        ax, ay, az = points[a, 0], points[a, 1], points[a, 2]
        b, c, d = simplices[t, 1], simplices[t, 2], simplices[t, 3]
        ux, uy, uz = points[b, 0] - ax, points[b, 1] - ay, points[b, 2] - az
        vx, vy, vz = points[c, 0] - ax, points[c, 1] - ay, points[c, 2] - az
        wx, wy, wz = points[d, 0] - ax, points[d, 1] - ay, points[d, 2] - az
        vwx, vwy, vwz = vy * wz - vz * wy, vz * wx - vx * wz, vx * wy - vy * wx
        wux, wuy, wuz = wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux
        uvx, uvy, uvz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        vol6 = ux * vwx + uy * vwy + uz * vwz
        volume[t] = abs(vol6) / 6.0
        small = False
        if vol6 != 0.0:  # flat: no circumsphere
            uu, vv, ww = ux * ux + uy * uy + uz * uz, vx * vx + vy * vy + vz * vz, wx * wx + wy * wy + wz * wz
            scale = 0.5 / vol6
            ox = (uu * vwx + vv * wux + ww * uvx) * scale
            oy = (uu * vwy + vv * wuy + ww * uvy) * scale
            oz = (uu * vwz + vv * wuz + ww * uvz) * scale
            small = np.sqrt(ox * ox + oy * oy + oz * oz) < radius
        if not small:  # the circumcentre may be far away: own it by the centroid
            ox, oy, oz = (ux + vx + wx) / 4.0, (uy + vy + wy) / 4.0, (uz + vz + wz) / 4.0
        px, py, pz = ax + ox, ay + oy, az + oz
        if lo[0] <= px < hi[0] and lo[1] <= py < hi[1] and lo[2] <= pz < hi[2]:
            owned_volume += volume[t]
            owned_count += 1
            candidate[t] = small
        if vol6 < 0.0:
            simplices[t, 2], simplices[t, 3] = simplices[t, 3], simplices[t, 2]
            neighbours[t, 2], neighbours[t, 3] = neighbours[t, 3], neighbours[t, 2]
    return candidate, volume, owned_volume, owned_count


def triangulate(
    points: FloatArray, lo: FloatArray, hi: FloatArray, radius: float, engine: Engine
) -> Candidates | None:
    """One tile's candidates: the Delaunay tetrahedra of circumradius < R whose circumcentre is in the box.

    A tetrahedron of circumradius >= ``radius`` is owned (counted for the mean volume) by the box
    holding its centroid: its circumcentre may be far away or undefined.

    Args:
        points: the tile's points (n, 3) [m], the box grown by the margin.
        lo: the box's lower corner (3,) [m] (-inf on the outer faces).
        hi: the box's upper corner (3,) [m] (+inf on the outer faces); the box is half-open [lo, hi).
        radius: the alpha radius R [m].
        engine: how to triangulate: "numba" or "qhull" (see :func:`~gbds.analysis.delaunay.tetrahedralise`).

    Returns:
        The candidates, or None when the points span no volume (they own only flat tetrahedra then).
    """
    if not spans_volume(points):
        return None
    simplices, neighbours = tetrahedralise(points, radius, engine)
    candidate, volume, owned_volume, owned_count = _classify(points, simplices, neighbours, lo, hi, radius)
    index = np.flatnonzero(candidate)
    nb = neighbours[index]
    open_faces = (nb < 0) | ~candidate[nb]
    return Candidates(
        tets=simplices[index],
        volumes=volume[index],
        open=(open_faces * BITS).sum(axis=1).astype(np.uint8),
        owned_volume=owned_volume,
        owned_count=owned_count,
    )


# -- tiles and the worker pool -----------------------------------------------------------------------------


class Tile(NamedTuple):
    """A box of space and the points within the margin of it."""

    lo: FloatArray  # (3,) [m], -inf on the outer faces
    hi: FloatArray  # (3,) [m], +inf on the outer faces
    grown: NDArray[np.intp]  # ascending indices of the points within the margin (MARGIN x R) of [lo, hi)


def _split(
    columns: FloatArray,
    owned: NDArray[np.intp],
    grown: NDArray[np.intp],
    box: tuple[FloatArray, FloatArray],
    span: FloatArray,
    n_tiles: int,
    margin: float,
    out: list[Tile],
) -> None:
    """Cut ``box`` into ``n_tiles`` tiles holding about equal numbers of the ``owned`` points (a k-d
    split of the longest extent at a quantile), appending them to ``out``.

    ``columns`` is (3, N), the points [m] transposed; ``span`` (3,) [m] the extent of the owned points
    (below the root, an upper bound: only the cut axis is narrowed).
    """
    lo, hi = box
    axis = int(np.argmax(span))
    # Below 4 margins a cut would add more margin points than it removes from either half.
    if n_tiles == 1 or span[axis] < 4.0 * margin:
        out.append(Tile(lo, hi, grown))
        return
    n_low = n_tiles // 2
    values = columns[axis][owned]
    rank = len(owned) * n_low // n_tiles
    cut = float(np.partition(values, rank)[rank])
    grown_values = columns[axis][grown]
    low_box = (lo, hi.copy())
    low_box[1][axis] = cut
    high_box = (lo.copy(), hi)
    high_box[0][axis] = cut
    low_span = span.copy()
    low_span[axis] = cut - values.min()
    high_span = span.copy()
    high_span[axis] = values.max() - cut
    below = values < cut
    _split(columns, owned[below], grown[grown_values <= cut + margin], low_box, low_span, n_low, margin, out)
    _split(
        columns,
        owned[~below],
        grown[grown_values >= cut - margin],
        high_box,
        high_span,
        n_tiles - n_low,
        margin,
        out,
    )


def make_tiles(pts: FloatArray, tiled: bool, per_tile: int, margin: float) -> list[Tile]:
    """Cut space into boxes owning about ``per_tile`` points each (a k-d split at quantiles).

    Args:
        pts: the cloud (N, 3) [m].
        tiled: False: one tile of everything.
        per_tile: points a tile owns.
        margin: how far [m] each box is grown (MARGIN x R).

    Returns:
        The tiles, largest first.
    """
    everywhere = (np.full(3, -np.inf), np.full(3, np.inf))
    if not tiled:
        return [Tile(*everywhere, np.arange(len(pts)))]
    tiles: list[Tile] = []
    all_points = np.arange(len(pts))
    n_tiles = math.ceil(len(pts) / per_tile)
    span = np.ptp(pts, axis=0)
    _split(pts.T.copy(), all_points, all_points, everywhere, span, n_tiles, margin, tiles)
    tiles.sort(key=lambda t: -len(t.grown))  # largest first balances the workers
    return tiles


def run_tiles(
    points: FloatArray, tiles: list[Tile], radius: float, engine: Engine, workers: int
) -> Iterator[tuple[Tile, Candidates | None]]:
    """Triangulate the tiles, in worker processes when ``workers`` > 1.

    Args:
        points: the cloud (N, 3) [m].
        tiles: the tiles (from :func:`make_tiles`).
        radius: the alpha radius R [m].
        engine: how to triangulate: "numba" or "qhull".
        workers: processes, >= 1 (at most two tiles per worker in flight).

    Yields:
        Each tile with its candidates (:func:`triangulate`), in the tiles' order.
    """
    if workers == 1 or len(tiles) == 1:
        for tile in tiles:
            yield tile, triangulate(points[tile.grown], tile.lo, tile.hi, radius, engine)
        return
    # At most two tiles per worker in flight: the parent holds only those tiles' points.
    with ProcessPoolExecutor(max_workers=min(workers, len(tiles))) as pool:
        pending: deque[tuple[Tile, Future[Candidates | None]]] = deque()
        for tile in tiles:
            job = pool.submit(triangulate, points[tile.grown], tile.lo, tile.hi, radius, engine)
            pending.append((tile, job))
            if len(pending) >= 2 * workers:
                done, future = pending.popleft()
                yield done, future.result()
        while pending:
            done, future = pending.popleft()
            yield done, future.result()
