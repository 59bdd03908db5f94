"""The reachable workspace: motor-babbling ground truth and its volume (alpha shape, convex hull).

The alpha volume is MATLAB's ``alphavol`` (J. Lundgren), the estimator of the paper's Tables 1 and 3:
Delaunay tetrahedralisation of the points, drop the tetrahedra of volume <= 1e-12 x the mean
tetrahedron volume (flat ones, whose circumradius is meaningless), keep those of circumradius < R,
and sum their volumes. For millions of points it is computed tile by tile in worker processes, each
tile triangulated by a numba Bowyer-Watson insertion that falls back to Qhull (see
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

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, Delaunay, QhullError

from gbds._numba import entry, inlined
from gbds._typing import FloatArray
from gbds._validation import as_matrix
from gbds.exceptions import InvalidInput, ShapeError

__all__ = [
    "MARGIN",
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
TILE_POINTS = 200_000
"""Default number of points a tile owns (before growing it by the margin)."""
MARGIN = 1.1
"""Tiles are grown by MARGIN x R: any margin > R makes the tiled result exact."""

# Outward triangles of a positively oriented tetrahedron; row j is the face opposite vertex j, the
# convention of scipy's Delaunay.neighbors.
_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
_BITS = np.array([1, 2, 4, 8], dtype=np.uint8)

IntArray = NDArray[np.int32]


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


@entry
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


# -- Delaunay tetrahedralisation of one tile by Bowyer-Watson insertion (numba) ------------------------
# Qhull spends ~40 us per point; this costs ~7-9. Points are inserted in a biased randomised order
# (BRIO: rounds of doubling size, each sorted along a Morton curve) inside a large enclosing
# tetrahedron. The enclosing vertices change only tetrahedra near the hull, whose circumspheres are
# huge: a tetrahedron of circumradius < R (R < 10 x the extent of the points) is Delaunay among the
# points plus the 4 far vertices iff among the points alone. Predicates are plain floating point;
# whenever round-off could make an insertion invalid (the cavity of a point not star-shaped from it,
# a walk that does not end) the kernel gives up and the tile goes to Qhull, so the output is always
# a valid triangulation.


_BW_OK = 0
_BW_GAVE_UP = 1
_BW_MAX_WALK = 1_000_000  # steps; a stochastic walk in BRIO order takes ~8


@inlined
def _orient(P: FloatArray, a: int, b: int, c: int, d: int) -> float:
    """6 x the signed volume of (a, b, c, d): > 0 when positively oriented."""
    ax, ay, az = P[a, 0], P[a, 1], P[a, 2]
    ux, uy, uz = P[b, 0] - ax, P[b, 1] - ay, P[b, 2] - az
    vx, vy, vz = P[c, 0] - ax, P[c, 1] - ay, P[c, 2] - az
    wx, wy, wz = P[d, 0] - ax, P[d, 1] - ay, P[d, 2] - az
    return ux * (vy * wz - vz * wy) + uy * (vz * wx - vx * wz) + uz * (vx * wy - vy * wx)


@inlined
def _insphere(P: FloatArray, a: int, b: int, c: int, d: int, e: int) -> float:
    """> 0 when point e is strictly inside the circumsphere of the positively oriented (a, b, c, d)
    (Shewchuk's insphere, sign flipped for this orientation convention)."""
    ex, ey, ez = P[e, 0], P[e, 1], P[e, 2]
    aex, aey, aez = P[a, 0] - ex, P[a, 1] - ey, P[a, 2] - ez
    bex, bey, bez = P[b, 0] - ex, P[b, 1] - ey, P[b, 2] - ez
    cex, cey, cez = P[c, 0] - ex, P[c, 1] - ey, P[c, 2] - ez
    dex, dey, dez = P[d, 0] - ex, P[d, 1] - ey, P[d, 2] - ez
    ab = aex * bey - bex * aey
    bc = bex * cey - cex * bey
    cd = cex * dey - dex * cey
    da = dex * aey - aex * dey
    ac = aex * cey - cex * aey
    bd = bex * dey - dex * bey
    abc = aez * bc - bez * ac + cez * ab
    bcd = bez * cd - cez * bd + dez * bc
    cda = cez * da + dez * ac + aez * cd
    dab = dez * ab + aez * bd + bez * da
    alift = aex * aex + aey * aey + aez * aez
    blift = bex * bex + bey * bey + bez * bez
    clift = cex * cex + cey * cey + cez * cez
    dlift = dex * dex + dey * dey + dez * dez
    return (alift * bcd - blift * cda) + (clift * dab - dlift * abc)


@inlined
def _orient_with(P: FloatArray, V: IntArray, t: int, k: int, p: int) -> float:
    """_orient of tetrahedron t with its vertex k replaced by point p."""
    a, b, c, d = V[t, 0], V[t, 1], V[t, 2], V[t, 3]
    if k == 0:
        a = p
    elif k == 1:
        b = p
    elif k == 2:
        c = p
    else:
        d = p
    return _orient(P, a, b, c, d)


@entry
def _bowyer_watson(P: FloatArray) -> tuple[IntArray, IntArray, int]:
    """Delaunay tetrahedralisation of P[:n], inserted in row order into the enclosing positively
    oriented tetrahedron P[n:]. Returns the (M, 4) positively oriented tetrahedra of P[:n] alone, their
    (M, 4) neighbours (row j: across the face opposite vertex j, -1 on the hull) and a status."""
    n = P.shape[0] - 4
    cap = 7 * n + 1024  # a tetrahedralisation of n random points has ~6.7 n tetrahedra
    V = np.empty((cap, 4), np.int32)  # vertices; V[t, 0] = -1 marks a free slot
    N = np.empty((cap, 4), np.int32)  # neighbours
    mark = np.zeros(cap, np.int32)  # p + 1: in the cavity of point p; -(p + 1): tested, outside
    free = np.empty(cap, np.int32)
    n_free = 0
    used = 1
    for j in range(4):
        V[0, j] = n + j
        N[0, j] = -1
    cavity = np.empty(256, np.int32)
    face_t = np.empty(256, np.int32)  # boundary faces of the cavity: tetrahedron and vertex opposite
    face_k = np.empty(256, np.int32)
    created = np.empty(256, np.int32)
    # edge -> (new tetrahedron, face) hash table linking the new tetrahedra to each other
    h_size = 1024
    h_stamp = np.zeros(h_size, np.int32)
    h_a = np.empty(h_size, np.int32)
    h_b = np.empty(h_size, np.int32)
    h_t = np.empty(h_size, np.int32)
    h_j = np.empty(h_size, np.int32)
    seed = np.uint32(2463534242)
    last = 0
    for p in range(n):
        stamp = p + 1
        # locate p: visibility walk, faces tried from a random one so that it cannot cycle
        t = last
        located = False
        duplicate = False
        for _ in range(_BW_MAX_WALK):
            # a copy of a vertex makes the orientations below pure round-off: look for one first
            for k in range(4):
                q = V[t, k]
                if P[q, 0] == P[p, 0] and P[q, 1] == P[p, 1] and P[q, 2] == P[p, 2]:
                    duplicate = True
            if duplicate:
                break
            seed ^= seed << np.uint32(13)
            seed ^= seed >> np.uint32(17)
            seed ^= seed << np.uint32(5)
            first = int(seed & np.uint32(3))
            moved = False
            for s in range(4):
                k = (first + s) & 3
                if _orient_with(P, V, t, k, p) < 0.0:
                    t = N[t, k]
                    moved = True
                    break
            if not moved:
                located = True
                break
            if t < 0:  # p outside the enclosing tetrahedron
                break
        if duplicate:  # like Qhull's coplanar points: not a vertex
            continue
        if not located:
            return V[:0], N[:0], _BW_GAVE_UP
        # the cavity: tetrahedra whose circumsphere holds p, grown from t
        mark[t] = stamp
        cavity[0] = t
        n_cavity = 1
        n_faces = 0
        i = 0
        while i < n_cavity:
            c = cavity[i]
            i += 1
            for k in range(4):
                nb = N[c, k]
                if nb >= 0 and mark[nb] == stamp:
                    continue
                if (
                    nb >= 0
                    and mark[nb] != -stamp
                    and _insphere(P, V[nb, 0], V[nb, 1], V[nb, 2], V[nb, 3], p) > 0.0
                ):
                    mark[nb] = stamp
                    if n_cavity == cavity.shape[0]:
                        cavity = np.concatenate((cavity, np.empty_like(cavity)))
                    cavity[n_cavity] = nb
                    n_cavity += 1
                else:
                    if nb >= 0:
                        mark[nb] = -stamp
                    if n_faces == face_t.shape[0]:
                        face_t = np.concatenate((face_t, np.empty_like(face_t)))
                        face_k = np.concatenate((face_k, np.empty_like(face_k)))
                    face_t[n_faces] = c
                    face_k[n_faces] = k
                    n_faces += 1
        # the cavity must be star-shaped from p: every boundary face seen from inside
        for f in range(n_faces):
            if _orient_with(P, V, face_t[f], face_k[f], p) <= 0.0:
                return V[:0], N[:0], _BW_GAVE_UP
        if used + n_faces > cap:
            cap *= 2
            V = np.concatenate((V, np.empty_like(V)))
            N = np.concatenate((N, np.empty_like(N)))
            mark = np.concatenate((mark, np.zeros_like(mark)))
            free = np.concatenate((free, np.empty_like(free)))
        if created.shape[0] < n_faces:
            created = np.empty(2 * n_faces, np.int32)
        if h_size < 8 * n_faces:
            h_size = 2 * h_size
            while h_size < 8 * n_faces:
                h_size *= 2
            h_stamp = np.zeros(h_size, np.int32)
            h_a = np.empty(h_size, np.int32)
            h_b = np.empty(h_size, np.int32)
            h_t = np.empty(h_size, np.int32)
            h_j = np.empty(h_size, np.int32)
        # one new tetrahedron per boundary face: the cavity tetrahedron with p instead of vertex k
        for f in range(n_faces):
            if n_free > 0:
                n_free -= 1
                s = free[n_free]
            else:
                s = used
                used += 1
            created[f] = s
            c, k = face_t[f], face_k[f]
            for j in range(4):
                V[s, j] = V[c, j]
            V[s, k] = p
            nb = N[c, k]
            N[s, k] = nb
            if nb >= 0:
                for j in range(4):
                    if N[nb, j] == c:
                        N[nb, j] = s
            # the face opposite vertex j != k holds p and an edge of the cavity boundary, shared by
            # exactly one other new tetrahedron
            for j in range(4):
                if j == k:
                    continue
                x = -1
                y = -1
                for m in range(4):
                    if m != j and m != k:
                        if x < 0:
                            x = V[s, m]
                        else:
                            y = V[s, m]
                if x > y:
                    x, y = y, x
                h = ((x * 73856093) ^ (y * 19349663)) & (h_size - 1)
                while True:
                    if h_stamp[h] != stamp:
                        h_stamp[h] = stamp
                        h_a[h] = x
                        h_b[h] = y
                        h_t[h] = s
                        h_j[h] = j
                        break
                    if h_a[h] == x and h_b[h] == y:
                        N[s, j] = h_t[h]
                        N[h_t[h], h_j[h]] = s
                        break
                    h = (h + 1) & (h_size - 1)
        for i in range(n_cavity):
            V[cavity[i], 0] = -1
            free[n_free] = cavity[i]
            n_free += 1
        last = created[0]
    index = np.full(used, -1, np.int32)
    m = 0
    for t in range(used):
        if V[t, 0] >= 0 and V[t, 0] < n and V[t, 1] < n and V[t, 2] < n and V[t, 3] < n:
            index[t] = m
            m += 1
    simplices = np.empty((m, 4), np.int32)
    neighbours = np.empty((m, 4), np.int32)
    for t in range(used):
        if index[t] >= 0:
            for j in range(4):
                simplices[index[t], j] = V[t, j]
                neighbours[index[t], j] = index[N[t, j]] if N[t, j] >= 0 else -1
    return simplices, neighbours, _BW_OK


def _brio_order(points: FloatArray) -> NDArray[np.intp]:
    """Insertion order: random rounds of doubling size, each along a Morton curve (10 bits per axis)."""
    span = float(np.ptp(points, axis=0).max())
    cells = ((points - points.min(axis=0)) * (1023.0 / span)).astype(np.int64)
    key = np.zeros(len(points), dtype=np.int64)
    for bit in range(10):
        for axis in range(3):
            key |= ((cells[:, axis] >> bit) & 1) << (3 * bit + axis)
    shuffled = np.random.default_rng(0).permutation(len(points))  # fixed: results are reproducible
    rounds = []
    end = len(points)
    while end > 0:
        start = end // 2 if end > 1000 else 0
        part = shuffled[start:end]
        rounds.append(part[np.argsort(key[part], kind="stable")])
        end = start
    return np.concatenate(rounds[::-1])


def _delaunay_bw(points: FloatArray) -> tuple[IntArray, IntArray] | None:
    """(simplices, neighbours) of the (n, 3) points as scipy's Delaunay gives them (up to the
    hull-region tetrahedra), or None when the floating-point insertion gave up."""
    order = _brio_order(points)
    lo, hi = points.min(axis=0), points.max(axis=0)
    enclosing = (lo + hi) / 2.0 + 50.0 * float((hi - lo).max()) * np.array(
        [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]]
    )
    enclosing[[2, 3]] = enclosing[[3, 2]]  # positively oriented
    simplices, neighbours, status = _bowyer_watson(np.concatenate([points[order], enclosing]))
    if status != _BW_OK:
        return None
    return order.astype(np.int32)[simplices], neighbours


def _triangulate(
    points: FloatArray, lo: FloatArray, hi: FloatArray, radius: float, engine: str
) -> _Candidates | None:
    """Delaunay of ``points`` (by ``engine``, "numba" or "qhull"); the tetrahedra with circumradius
    < ``radius`` whose circumcentre lies in the half-open box [lo, hi) [m]. None when the points span
    no volume (they own only flat tetrahedra then).

    A tetrahedron of circumradius >= ``radius`` is owned (counted for the mean volume) by the box
    holding its centroid: its circumcentre may be far away or undefined.
    """
    if not _spans_volume(points):
        return None
    # The enclosing vertices lie 87 x the extent L away from the points, beyond every circumsphere of
    # radius < R through points when 2 R + L < 87 L: kept tetrahedra are then the same as Qhull's.
    near = radius < 10.0 * float(np.ptp(points, axis=0).max())
    found = _delaunay_bw(points) if engine == "numba" and near else None
    if found is None:
        # Qhull's lifted coordinate |x|^2 loses the shape's detail far from the origin (a unit cube
        # 1e4 m away already changes its result): triangulate the points centred at 0.
        tri = Delaunay(points - (points.min(axis=0) + points.max(axis=0)) / 2.0)
        found = tri.simplices, tri.neighbors
        del tri  # its equations array is larger than the simplices
    simplices, neighbours = found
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
    columns: FloatArray,
    owned: NDArray[np.intp],
    grown: NDArray[np.intp],
    box: tuple[FloatArray, FloatArray],
    span: FloatArray,
    n_tiles: int,
    margin: float,
    out: list[_Tile],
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
        out.append(_Tile(lo, hi, grown))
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


def _run_tiles(
    points: FloatArray, tiles: list[_Tile], radius: float, engine: str, workers: int
) -> Iterator[tuple[_Tile, _Candidates | None]]:
    """Triangulate the tiles, in worker processes when ``workers`` > 1, yielding results in order."""
    if workers == 1 or len(tiles) == 1:
        for tile in tiles:
            yield tile, _triangulate(points[tile.grown], tile.lo, tile.hi, radius, engine)
        return
    # At most two tiles per worker in flight: the parent holds only those tiles' points.
    with ProcessPoolExecutor(max_workers=min(workers, len(tiles))) as pool:
        pending: deque[tuple[_Tile, Future[_Candidates | None]]] = deque()
        for tile in tiles:
            job = pool.submit(_triangulate, points[tile.grown], tile.lo, tile.hi, radius, engine)
            pending.append((tile, job))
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
    delaunay: Literal["numba", "qhull"] = "numba",
) -> AlphaShape:
    """Alpha shape and alpha volume [m^3] of the (N, 3) points [m] at circumradius bound ``radius`` [m].

    ``method="monolithic"`` triangulates all points at once (scipy's Qhull). ``"tiled"`` cuts space
    into boxes owning about ``tile`` points each (default :data:`TILE_POINTS`) and triangulates each
    box grown by :data:`MARGIN` x R, keeping the tetrahedra whose circumcentre lies in the box: such a
    tetrahedron's circumsphere lies inside the grown box, so it is empty in the whole cloud iff it is
    in the box's points, and the kept set equals the monolithic one (up to ties in co-spherical
    point sets). The mean volume behind the 1e-12 sliver rule is then taken over the tetrahedra the
    boxes own (by circumcentre if it is within R, else by centroid) instead of the global Delaunay's;
    the rule only removes numerically flat tetrahedra, orders of magnitude below either threshold.
    Tiles run in ``workers`` processes (default ``os.cpu_count()``) and are triangulated by
    ``delaunay``: "numba", a Bowyer-Watson insertion about 5x faster than Qhull that hands a tile to
    Qhull whenever floating-point round-off could make it invalid (e.g. on lattices), or "qhull".
    ``"auto"`` is monolithic up to :data:`MONOLITHIC_MAX_POINTS` points and tiled above.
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
    if delaunay not in ("numba", "qhull"):
        raise InvalidInput(f"delaunay must be 'numba' or 'qhull', got {delaunay!r}")
    per_tile = TILE_POINTS if tile is None else _positive_int(tile, "tile", 4)
    n_workers = (os.cpu_count() or 1) if workers is None else _positive_int(workers, "workers")
    tiled = method == "tiled" or (method == "auto" and len(pts) > MONOLITHIC_MAX_POINTS)

    everywhere = (np.full(3, -np.inf), np.full(3, np.inf))
    if tiled:
        tiles: list[_Tile] = []
        all_points = np.arange(len(pts))
        n_tiles = math.ceil(len(pts) / per_tile)
        span = np.ptp(pts, axis=0)
        _split(pts.T.copy(), all_points, all_points, everywhere, span, n_tiles, MARGIN * bound, tiles)
        tiles.sort(key=lambda t: -len(t.grown))  # largest first balances the workers
    else:
        tiles = [_Tile(*everywhere, np.arange(len(pts)))]
    engine = delaunay if tiled else "qhull"

    parts: list[_Candidates] = []
    try:
        for done, found in _run_tiles(pts, tiles, bound, engine, n_workers):
            if found is not None:
                parts.append(found._replace(tets=done.grown.astype(np.int32)[found.tets]))
    except QhullError as exc:
        raise InvalidInput(f"Qhull cannot triangulate the points: {str(exc).splitlines()[0]}") from exc

    tets = np.concatenate([p.tets for p in parts]) if parts else np.empty((0, 4), np.int32)
    volumes = np.concatenate([p.volumes for p in parts]) if parts else np.empty(0)
    open_bits = np.concatenate([p.open for p in parts]) if parts else np.empty(0, np.uint8)
    owned_count = sum(p.owned_count for p in parts)
    threshold = SLIVER_FRACTION * sum(p.owned_volume for p in parts) / max(owned_count, 1)
    sliver = volumes <= threshold
    # The neighbours of a dropped sliver lose a shared face: it becomes boundary, wound their way.
    extra = np.concatenate(
        [np.empty((0, 3), np.int32)]
        + [
            tets[sliver][(open_bits[sliver] & bit) == 0][:, face[::-1]]
            for face, bit in zip(_FACES, _BITS, strict=True)
        ]
    )
    if sliver.any():  # rare: copy only then
        tets, volumes, open_bits = tets[~sliver], volumes[~sliver], open_bits[~sliver]
    frozen_points = pts.copy()
    frozen_points.flags.writeable = False
    return AlphaShape(
        volume=float(volumes.sum()),
        radius=bound,
        n_points=len(pts),
        method="tiled" if tiled else "monolithic",
        n_tiles=len(tiles),
        sliver_threshold=threshold,
        tetrahedra=tets,
        points=frozen_points,
        _open=open_bits,
        _extra=extra,
    )
