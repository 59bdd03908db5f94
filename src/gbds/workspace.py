"""The reachable workspace: motor-babbling ground truth and its volume (alpha shape, convex hull).

The alpha volume is MATLAB's ``alphavol`` (J. Lundgren), the estimator of the paper's Tables 1 and 3:
Delaunay tetrahedralisation of the points, drop the tetrahedra of volume <= 1e-12 x the mean
tetrahedron volume (flat ones, whose circumradius is meaningless), keep those of circumradius < R,
and sum their volumes. For millions of points it is computed tile by tile in parallel (see
:func:`alpha_volume`); occupancy-based measures live in :mod:`gbds.voxels`.
"""

from __future__ import annotations

import math
import os
from collections import deque
from collections.abc import Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Literal, NamedTuple, Protocol

import numba
import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, Delaunay, QhullError

from gbds._checks import as_matrix
from gbds.exceptions import InvalidInput, ShapeError

__all__ = [
    "MONOLITHIC_MAX_POINTS",
    "SLIVER_FRACTION",
    "TILE_POINTS",
    "AlphaShape",
    "SamplingRobot",
    "alpha_volume",
    "hull_volume",
    "motor_babbling",
]

SLIVER_FRACTION = 1e-12
"""Tetrahedra of volume <= SLIVER_FRACTION x the mean tetrahedron volume are dropped (as alphavol)."""
MONOLITHIC_MAX_POINTS = 200_000
"""``method="auto"`` triangulates up to this many points at once, and tiles above."""
TILE_POINTS = 150_000
"""Default number of points a tile owns (before growing it by the margin)."""
MARGIN = 1.1
"""Tiles are grown by MARGIN x R: any margin > R makes the tiled result exact."""

# Outward triangles of a positively oriented tetrahedron; row j is the face opposite vertex j, the
# convention of scipy's Delaunay.neighbors.
_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
_BITS = np.array([1, 2, 4, 8], dtype=np.uint8)

IntArray = NDArray[np.int32]
FloatArray = NDArray[np.float64]


class SamplingRobot(Protocol):
    """What motor babbling needs of a robot (:class:`gbds.robot.Robot` provides it)."""

    @property
    def n_task(self) -> int:
        """Task-space dimension k."""
        ...

    def sample(self, n: int, rng: np.random.Generator) -> FloatArray:
        """(n, n_joints) joint configurations drawn uniformly within the limits."""
        ...

    def fk_batch(self, Q: FloatArray) -> FloatArray:
        """(N, k) task positions [m] of (N, n_joints) configurations."""
        ...


def _positive_int(value: int, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise InvalidInput(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def motor_babbling(
    robot: SamplingRobot,
    n: int = 3_000_000,
    rng: np.random.Generator | int | None = None,
    chunk: int = 200_000,
) -> FloatArray:
    """Ground truth of the reachable workspace: FK of ``n`` uniform random configurations, (n, k) [m].

    Configurations are drawn and mapped ``chunk`` at a time, so memory beyond the result stays bounded.
    """
    count = _positive_int(n, "n")
    step = _positive_int(chunk, "chunk")
    gen = np.random.default_rng(rng)
    k = int(robot.n_task)
    out = np.empty((count, k))
    for start in range(0, count, step):
        m = min(step, count - start)
        x = as_matrix(robot.fk_batch(robot.sample(m, gen)), k, "robot.fk_batch output")
        if len(x) != m:
            raise ShapeError(f"robot.fk_batch returned {len(x)} rows for {m} configurations")
        out[start : start + m] = x
    return out


def _spans_volume(points: FloatArray) -> bool:
    """Whether the (N, 3) points are not all on one plane (nor line, nor point)."""
    if len(points) < 4:
        return False
    spread = np.linalg.eigvalsh(np.cov(points.T))
    return bool(spread[0] > 1e-24 * spread[-1])


def _as_cloud(points: ArrayLike) -> FloatArray:
    """``points`` as finite float64 (N, 3), N >= 4, not all on one plane."""
    pts = as_matrix(points, 3, "points")
    if len(pts) < 4:
        raise InvalidInput(f"points must hold at least 4 points to span a volume, got {len(pts)}")
    if not _spans_volume(pts):
        raise InvalidInput("points lie on a plane, a line or one point: they span no volume")
    return pts


def hull_volume(points: ArrayLike) -> float:
    """Volume [m^3] of the convex hull of the (N, 3) points [m]."""
    return float(ConvexHull(_as_cloud(points)).volume)


class _Candidates(NamedTuple):
    """Tetrahedra of one triangulation with circumradius < R and circumcentre in the tile."""

    tets: IntArray  # (M, 4) indices into the triangulated points, positively oriented
    volumes: FloatArray  # (M,) [m^3]
    open: NDArray[np.uint8]  # (M,) bit j: the neighbour opposite vertex j is not a candidate
    owned_volume: float  # [m^3] summed over all tetrahedra this tile owns, for the sliver threshold
    owned_count: int


@numba.njit(cache=True, nogil=True)
def _classify(
    points: FloatArray,
    simplices: IntArray,
    neighbours: IntArray,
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


def _triangulate(points: FloatArray, lo: FloatArray, hi: FloatArray, radius: float) -> _Candidates | None:
    """Delaunay of ``points``; the tetrahedra with circumradius < ``radius`` whose circumcentre lies in
    the half-open box [lo, hi) [m]. None when the points span no volume (they own only flat
    tetrahedra then).

    A tetrahedron of circumradius >= ``radius`` is owned (counted for the mean volume) by the box
    holding its centroid: its circumcentre may be far away or undefined.
    """
    if not _spans_volume(points):
        return None
    tri = Delaunay(points)
    simplices, neighbours = tri.simplices, tri.neighbors
    del tri  # its equations array is larger than the simplices
    candidate, volume, owned_volume, owned_count = _classify(points, simplices, neighbours, lo, hi, radius)
    index = np.flatnonzero(candidate)
    nb = neighbours[index]
    open_faces = (nb < 0) | ~candidate[nb]
    return _Candidates(
        tets=simplices[index],
        volumes=volume[index],
        open=(open_faces * _BITS).sum(axis=1).astype(np.uint8),
        owned_volume=owned_volume,
        owned_count=owned_count,
    )


class _Tile(NamedTuple):
    lo: FloatArray  # (3,) [m], -inf on the outer faces
    hi: FloatArray  # (3,) [m], +inf on the outer faces
    grown: NDArray[np.intp]  # ascending indices of the points within MARGIN x R of [lo, hi)


def _split(
    points: FloatArray,
    owned: NDArray[np.intp],
    grown: NDArray[np.intp],
    box: tuple[FloatArray, FloatArray],
    n_tiles: int,
    margin: float,
    out: list[_Tile],
) -> None:
    """Cut ``box`` into ``n_tiles`` tiles holding about equal numbers of the ``owned`` points (a k-d
    split of the longest extent at a quantile), appending them to ``out``."""
    lo, hi = box
    coords = points[owned]
    extent = np.ptp(coords, axis=0) if len(owned) else np.zeros(3)
    axis = int(np.argmax(extent))
    # Below 4 margins a cut would add more margin points than it removes from either half.
    if n_tiles == 1 or extent[axis] < 4.0 * margin:
        out.append(_Tile(lo, hi, grown))
        return
    n_low = n_tiles // 2
    values = coords[:, axis]
    cut = float(np.partition(values, len(owned) * n_low // n_tiles)[len(owned) * n_low // n_tiles])
    grown_values = points[grown, axis]
    low_hi = hi.copy()
    low_hi[axis] = cut
    high_lo = lo.copy()
    high_lo[axis] = cut
    _split(points, owned[values < cut], grown[grown_values <= cut + margin], (lo, low_hi), n_low, margin, out)
    _split(
        points,
        owned[values >= cut],
        grown[grown_values >= cut - margin],
        (high_lo, hi),
        n_tiles - n_low,
        margin,
        out,
    )


def _run_tiles(
    points: FloatArray, tiles: list[_Tile], radius: float, workers: int
) -> Iterator[tuple[_Tile, _Candidates | None]]:
    """Triangulate the tiles, in worker processes when ``workers`` > 1, yielding results in order."""
    if workers == 1 or len(tiles) == 1:
        for tile in tiles:
            yield tile, _triangulate(points[tile.grown], tile.lo, tile.hi, radius)
        return
    # At most two tiles per worker in flight: the parent holds only those tiles' points.
    with ProcessPoolExecutor(max_workers=min(workers, len(tiles))) as pool:
        pending: deque[tuple[_Tile, Future[_Candidates | None]]] = deque()
        for tile in tiles:
            pending.append((tile, pool.submit(_triangulate, points[tile.grown], tile.lo, tile.hi, radius)))
            if len(pending) >= 2 * workers:
                done, future = pending.popleft()
                yield done, future.result()
        while pending:
            done, future = pending.popleft()
            yield done, future.result()


@dataclass(frozen=True, eq=False)
class AlphaShape:
    """The alpha shape of a point cloud at radius R: the kept Delaunay tetrahedra and their volume.

    ``tetrahedra`` (M, 4) indexes ``points`` and is positively oriented (ascending indices, the last
    two swapped where needed). ``sliver_threshold`` [m^3] is 1e-12 x the mean tetrahedron volume used
    to drop flat tetrahedra.
    """

    volume: float  # [m^3]
    radius: float  # [m]
    n_points: int
    method: Literal["monolithic", "tiled"]
    n_tiles: int
    sliver_threshold: float  # [m^3]
    tetrahedra: IntArray = field(repr=False)
    points: FloatArray = field(repr=False)  # (N, 3) [m], read-only copy of the input
    _open: NDArray[np.uint8] = field(repr=False)
    _extra: IntArray = field(repr=False)  # (F, 3) faces of kept tetrahedra next to dropped slivers

    @property
    def n_tetrahedra(self) -> int:
        """Number of kept tetrahedra."""
        return len(self.tetrahedra)

    def boundary_faces(self) -> IntArray:
        """(F, 3) outward-oriented triangles (indices into ``points``): the faces of kept tetrahedra
        not shared with another kept tetrahedron."""
        faces = np.concatenate(
            [
                self.tetrahedra[(self._open & bit) != 0][:, face]
                for face, bit in zip(_FACES, _BITS, strict=True)
            ]
            + [self._extra]
        )
        # A face that is open in one tile but shared with a tetrahedron kept by the neighbouring tile
        # appears twice (with opposite windings): both copies are interior.
        key = np.sort(faces, axis=1)
        order = np.lexsort((key[:, 2], key[:, 1], key[:, 0]))
        key = key[order]
        same = (key[1:] == key[:-1]).all(axis=1)
        interior = np.zeros(len(faces), dtype=bool)
        interior[1:] |= same
        interior[:-1] |= same
        return faces[order[~interior]]

    def mesh(self) -> trimesh.Trimesh:
        """The boundary as a winding-consistent triangle mesh [m] whose signed volume is ``volume``
        (not watertight where the shape pinches at an edge or a vertex)."""
        faces = self.boundary_faces()
        used, inverse = np.unique(faces, return_inverse=True)
        return trimesh.Trimesh(vertices=self.points[used], faces=inverse.reshape(faces.shape), process=False)


def alpha_volume(
    points: ArrayLike,
    radius: float,
    *,
    method: Literal["auto", "tiled", "monolithic"] = "auto",
    tile: int | None = None,
    workers: int | None = None,
) -> AlphaShape:
    """Alpha shape and alpha volume [m^3] of the (N, 3) points [m] at circumradius bound ``radius`` [m].

    ``method="monolithic"`` triangulates all points at once (scipy's Qhull). ``"tiled"`` cuts space
    into boxes owning about ``tile`` points each (default :data:`TILE_POINTS`) and triangulates each
    box grown by 1.1 R, keeping the tetrahedra whose circumcentre lies in the box: such a
    tetrahedron's circumsphere lies inside the grown box, so it is empty in the whole cloud iff it is
    in the box's points, and the kept set equals the monolithic one (up to ties in co-spherical
    point sets). The mean volume behind the 1e-12 sliver rule is then taken over the tetrahedra the
    boxes own (by circumcentre if it is within R, else by centroid) instead of the global Delaunay's;
    the rule only removes numerically flat tetrahedra, orders of magnitude below either threshold.
    Tiles run in ``workers`` processes (default ``os.cpu_count()``). ``"auto"`` is monolithic up
    to :data:`MONOLITHIC_MAX_POINTS` points and tiled above.
    """
    pts = _as_cloud(points)
    try:
        bound = float(radius)
    except (TypeError, ValueError):
        raise InvalidInput(f"radius must be a number [m], got {radius!r}") from None
    if not bound > 0.0:  # also refuses NaN; inf keeps every tetrahedron (the convex hull)
        raise InvalidInput(f"radius must be > 0 [m], got {radius!r}")
    if method not in ("auto", "tiled", "monolithic"):
        raise InvalidInput(f"method must be 'auto', 'tiled' or 'monolithic', got {method!r}")
    per_tile = TILE_POINTS if tile is None else _positive_int(tile, "tile", 4)
    n_workers = (os.cpu_count() or 1) if workers is None else _positive_int(workers, "workers")
    tiled = method == "tiled" or (method == "auto" and len(pts) > MONOLITHIC_MAX_POINTS)

    everywhere = (np.full(3, -np.inf), np.full(3, np.inf))
    if tiled:
        tiles: list[_Tile] = []
        all_points = np.arange(len(pts))
        _split(pts, all_points, all_points, everywhere, math.ceil(len(pts) / per_tile), MARGIN * bound, tiles)
        tiles.sort(key=lambda t: -len(t.grown))  # largest first balances the workers
    else:
        tiles = [_Tile(*everywhere, np.arange(len(pts)))]

    parts: list[_Candidates] = []
    try:
        for done, found in _run_tiles(pts, tiles, bound, n_workers):
            if found is not None:
                parts.append(found._replace(tets=done.grown.astype(np.int32)[found.tets]))
    except QhullError as exc:
        raise InvalidInput(f"Qhull cannot triangulate the points: {str(exc).splitlines()[0]}") from exc

    tets = np.concatenate([p.tets for p in parts]) if parts else np.empty((0, 4), np.int32)
    volumes = np.concatenate([p.volumes for p in parts]) if parts else np.empty(0)
    open_bits = np.concatenate([p.open for p in parts]) if parts else np.empty(0, np.uint8)
    owned_count = sum(p.owned_count for p in parts)
    threshold = SLIVER_FRACTION * sum(p.owned_volume for p in parts) / max(owned_count, 1)
    keep = volumes > threshold
    # The neighbours of a dropped sliver lose a shared face: it becomes boundary, wound their way.
    dropped = tets[~keep]
    extra = np.concatenate(
        [np.empty((0, 3), np.int32)]
        + [
            dropped[(open_bits[~keep] & bit) == 0][:, face[::-1]]
            for face, bit in zip(_FACES, _BITS, strict=True)
        ]
    )
    frozen_points = pts.copy()
    frozen_points.flags.writeable = False
    return AlphaShape(
        volume=float(volumes[keep].sum()),
        radius=bound,
        n_points=len(pts),
        method="tiled" if tiled else "monolithic",
        n_tiles=len(tiles),
        sliver_threshold=threshold,
        tetrahedra=tets[keep],
        points=frozen_points,
        _open=open_bits[keep],
        _extra=extra,
    )
