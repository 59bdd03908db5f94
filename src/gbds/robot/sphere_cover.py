"""A conservative sphere cover of a triangle mesh: few spheres whose union holds every triangle.

Where a robot's collision geometry is a mesh, the geometric collision backend checks spheres instead: a
distance between covers is a lower bound on the distance between the meshes' surfaces, since every
triangle lies in the union of its mesh's spheres (:func:`fit_cover`). The triangles are split at their
edges' midpoints into pieces no longer than 1.5 ``error``; candidate spheres are centred on a grid inside
the mesh's convex hull, each of radius its centre's depth plus ``error`` (so it reaches at most ``error``
beyond the hull), with, for a piece no such sphere holds, a sphere of radius ``error`` about its centroid;
a greedy set cover by area picks among them until every piece lies inside a chosen sphere, and each
sphere is then shrunk to the farthest corner of the pieces it holds. :func:`covered` certifies a cover
(each triangle, or each part of its midpoint splits, inside one sphere). :func:`sphere_cover` caches each
cover on disk (``$GBDS_CACHE_DIR/sphere_cover``) under the SHA-256 of the mesh's vertices and triangles
and the parameters, and checks on reading that the cover still holds every triangle (a changed mesh or
error is a new key: fitted again). :func:`cover_excess` measures how far each sphere reaches beyond the
hull.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._io import atomic_write_bytes, cache_folder, npz_bytes
from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput, UnsupportedRobot

__all__ = [
    "DEFAULT_COVER_ERROR",
    "cover_excess",
    "covered",
    "fit_cover",
    "sphere_cover",
]

#: The largest reach of a cover's sphere beyond the mesh's convex hull that :func:`fit_cover` aims at [m].
DEFAULT_COVER_ERROR = 0.03
#: The version of the fitting, part of the cache key: a changed fit is not read from an old cache.
_VERSION = 1
#: Added to each radius beyond the farthest vertex [m]: the enclosure holds in floating point.
_MARGIN = 1e-9
#: Pieces are split until no edge is longer than this many times ``error``: a piece then fits in a
#: sphere of radius ``error`` about its centroid, so every piece can be covered.
_PIECE = 1.5
#: The most triangle parts :func:`covered` splits at once (4^depth of one triangle would exhaust memory).
_MOST_PARTS = 250_000
#: The interior grid of candidate centres has about this many points along each axis of the mesh's box.
_GRID_STEPS = 16
#: The most entries of the fit's matrix of which candidate sphere holds which piece (a boolean each; the
#: greedy cover's first step scores a float copy of it: about 9 bytes an entry at the peak), counted before
#: it is allocated: the grid's spheres against the pieces first, then with the spheres of the pieces no grid
#: sphere holds. ur10's upper arm at the default error weighs 8.7e7 (1.7 GB at the peak), panda's and ur5's
#: largest meshes less; a mesh beyond it is refused (a 4 m x 1 m x 0.5 m wall at 3 cm: 5e8, where the fit
#: took more than 24 GB).
_MOST_WEIGHED = 200_000_000
#: The pieces whose holds :func:`_holds` computes at once: its float temporaries stay a few tens of MB.
_HOLDS_CHUNK = 4096


def _convex_hull(vertices: FloatArray) -> Any:
    """The vertices' convex hull (a ``trimesh.Trimesh``)."""
    # imported here: trimesh takes about half of gbds's import time, and only a cover's fit needs it
    import trimesh.convex

    return trimesh.convex.convex_hull(vertices)


def _hull_planes(vertices: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The convex hull's face planes: unit normals (F, 3) and offsets (F,), n . x <= d inside [m]."""
    hull = _convex_hull(vertices)
    normals = np.asarray(hull.face_normals, dtype=np.float64)
    offsets = np.einsum("ij,ij->i", normals, np.asarray(hull.triangles_center, dtype=np.float64))
    return normals, offsets


def _longest_edges(tri: FloatArray) -> FloatArray:
    """Each triangle's longest edge (T,) [m], of triangles (T, 3, 3)."""
    return np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)


def _pieces(corners: FloatArray, longest: float) -> FloatArray:
    """The triangles (T, 3, 3) split at their edges' midpoints until no edge is longer than ``longest``."""
    out, todo = [], [corners]
    while todo:
        tri = todo.pop()
        edges = _longest_edges(tri)
        out.append(tri[edges <= longest])
        big = tri[edges > longest]
        if len(big):
            a, b, c = big[:, 0], big[:, 1], big[:, 2]
            ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
            todo.append(
                np.concatenate(
                    [np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
                )
            )
    return np.concatenate(out)


def _piece_count(corners: FloatArray, longest: float) -> int:
    """How many pieces :func:`_pieces` makes of the triangles (T, 3, 3), without making them: each split
    halves a triangle's edges and makes four of it."""
    splits = np.ceil(np.log2(np.maximum(_longest_edges(corners) / longest, 1.0)))
    return int(np.sum(4.0**splits))


def _grid(vertices: FloatArray, error: float) -> tuple[FloatArray, FloatArray]:
    """Candidate spheres that reach at most ``error`` beyond the hull: centres (C, 3) on a grid inside it
    (about :data:`_GRID_STEPS` points along each axis of the mesh's box, at least ``error`` / 2 apart),
    radii (C,) their depth plus ``error`` (a point of such a sphere is at most that far from the centre's
    inscribed ball, which the hull holds)."""
    normals, offsets = _hull_planes(vertices)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    spacing = max(error / 2, float(np.prod(high - low + error)) ** (1 / 3) / _GRID_STEPS)
    axes = [np.arange(lo + spacing / 2, hi, spacing) for lo, hi in zip(low, high, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    depth = np.min(offsets[None] - grid @ normals.T, axis=1) if len(grid) else np.zeros(0)
    inside = depth > 0
    return grid[inside], depth[inside] + error


def _holds(centres: FloatArray, radii: FloatArray, pieces: FloatArray) -> NDArray[np.bool_]:
    """Whether each sphere holds each piece (C, P), from |p - c|^2 = |p|^2 - 2 p . c + |c|^2 (the radii
    of the cover are then measured exactly), :data:`_HOLDS_CHUNK` pieces at a time."""
    cc = np.einsum("cx,cx->c", centres, centres)[:, None] - (radii * radii)[:, None]
    out = np.ones((len(centres), len(pieces)), dtype=bool)
    for start in range(0, len(pieces), _HOLDS_CHUNK):
        part, block = pieces[start : start + _HOLDS_CHUNK], out[:, start : start + _HOLDS_CHUNK]
        for k in range(3):
            corner = part[:, k]
            block &= cc - 2.0 * centres @ corner.T + np.einsum("px,px->p", corner, corner)[None] <= 0.0
    return out


def _refuse_heavy(vertices: FloatArray, triangles: int, error: float, count: int, spheres: int) -> None:
    """Raise if the fit's matrix of a mesh's ``count`` pieces by ``spheres`` candidates is above
    :data:`_MOST_WEIGHED` entries."""
    weighed = count * spheres
    if weighed > _MOST_WEIGHED:
        extent = np.round(vertices.max(axis=0) - vertices.min(axis=0), 3).tolist()
        raise UnsupportedRobot(
            f"a mesh of {triangles} triangles spanning {extent} m is too large for a sphere cover at {error} "
            f"m: {count} pieces x {spheres} candidate spheres = {weighed:.2g} > {_MOST_WEIGHED:.2g}; give "
            "the shape as primitives (a box obstacle), raise the cover's error, or use the coal backend"
        )


def fit_cover(
    vertices: FloatArray, triangles: NDArray[np.int64], error: float
) -> tuple[FloatArray, FloatArray]:
    """Fit a sphere cover to a mesh (the module's method).

    Args:
        vertices: the mesh's vertices (V, 3) [m].
        triangles: its triangles (T, 3), indices into ``vertices``.
        error: the largest reach of a sphere beyond the mesh's convex hull [m], > 0.

    Returns:
        (centres (K, 3) [m], radii (K,) [m]): every triangle lies in the union of the spheres (each piece
        of it, split at its edges' midpoints to edges of at most 1.5 ``error``, inside one sphere).

    Raises:
        UnsupportedRobot: a mesh too large for its error: more than :data:`_MOST_WEIGHED` pieces times
            candidate spheres, counted before the matrix is made (the message gives both, and what to do).
    """
    corners = vertices[triangles]
    count = _piece_count(corners, _PIECE * error)
    centres, radii = _grid(vertices, error)
    _refuse_heavy(vertices, len(triangles), error, count, len(centres))
    pieces = _pieces(corners, _PIECE * error)
    area = 0.5 * np.linalg.norm(np.cross(pieces[:, 1] - pieces[:, 0], pieces[:, 2] - pieces[:, 0]), axis=1)
    area += 1e-12 * max(float(area.max()), 1.0)  # degenerate pieces still need a sphere
    holds = _holds(centres, radii, pieces)
    alone = ~holds.any(axis=0)  # no inner sphere holds them: a sphere of radius error about their centroid
    if alone.any():
        _refuse_heavy(vertices, len(triangles), error, count, len(centres) + int(np.count_nonzero(alone)))
        own = pieces[alone].mean(axis=1)
        centres, radii = np.concatenate([centres, own]), np.concatenate([radii, np.full(len(own), error)])
        holds = np.concatenate([holds, _holds(own, radii[-len(own) :], pieces)])
    left = np.ones(len(pieces), dtype=bool)
    chosen: list[int] = []
    while left.any():  # greedy set cover by area
        k = int(np.argmax(holds[:, left] @ area[left]))
        chosen.append(k)
        left &= ~holds[k]
    # each piece to the first chosen sphere that holds it; each sphere shrunk to its pieces, measured exactly
    owner = np.argmax(holds[chosen], axis=0)
    out_c, out_r = [], []
    for j, k in enumerate(chosen):
        mine = pieces[owner == j].reshape(-1, 3)
        if len(mine):
            out_c.append(centres[k])
            out_r.append(float(np.linalg.norm(mine - centres[k], axis=1).max()) + _MARGIN)
    return np.array(out_c), np.array(out_r)


def _split(tri: FloatArray) -> FloatArray:
    """Each triangle (T, 3, 3) as its 4 midpoint triangles (4 T, 3, 3), those of triangle i from row 4 i."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
    four = [np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
    return np.stack(four, axis=1).reshape(-1, 3, 3)


def covered(
    vertices: FloatArray,
    triangles: NDArray[np.int64],
    centres: FloatArray,
    radii: FloatArray,
    depth: int = 12,
) -> NDArray[np.bool_]:
    """Which triangles the union of the spheres certainly holds: a triangle inside one sphere (its three
    corners inside) is held; one that is not is split at its edges' midpoints and each part checked so,
    down to ``depth`` splits; one with a point (a part's corner) in no sphere is not held, nor one whose
    parts are still unsettled after ``depth`` splits or past 250,000 parts at once.

    Args:
        vertices: the mesh's vertices (V, 3) [m].
        triangles: its triangles (T, 3).
        centres: the spheres' centres (K, 3) [m].
        radii: their radii (K,) [m].
        depth: the most splits.

    Returns:
        (T,) bool: True where every part was found inside a sphere.
    """
    tri = vertices[triangles]
    origin = np.arange(len(tri))
    ok = np.ones(len(tri), dtype=bool)
    for level in range(depth + 1):
        gap = tri[:, :, None, :] - centres[None, None]
        within = np.einsum("tkcx,tkcx->tkc", gap, gap) <= (radii * radii)[None, None]  # (parts, 3, K)
        inside = np.all(within, axis=1).any(axis=1)
        stray = ~np.any(within, axis=2).all(axis=1)  # a corner in no sphere: not covered, no need to split
        ok[origin[stray]] = False
        tri, origin = tri[~inside & ~stray], origin[~inside & ~stray]
        if level == depth or not 0 < len(tri) <= _MOST_PARTS:  # too many parts: not certified
            break
        tri, origin = _split(tri), np.repeat(origin, 4)
    ok[origin] = False
    return ok


def _key(vertices: FloatArray, triangles: NDArray[np.int64], error: float) -> str:
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
    digest.update(np.ascontiguousarray(triangles, dtype="<i8").tobytes())
    digest.update(json.dumps({"version": _VERSION, "error": error}, sort_keys=True).encode())
    return digest.hexdigest()


def _read_cached(
    path: Path, vertices: FloatArray, triangles: NDArray[np.int64]
) -> tuple[FloatArray, FloatArray] | None:
    """A cached cover, if the file is one and it still holds every triangle."""
    try:
        with np.load(path, allow_pickle=False) as data:
            centres = np.asarray(data["centres"], dtype=np.float64)
            radii = np.asarray(data["radii"], dtype=np.float64)
    except (OSError, ValueError, KeyError, EOFError):
        return None
    if centres.ndim != 2 or centres.shape[1:] != (3,) or radii.shape != (len(centres),) or len(radii) == 0:
        return None
    if not (np.all(np.isfinite(centres)) and np.all(np.isfinite(radii))):
        return None
    return (centres, radii) if covered(vertices, triangles, centres, radii).all() else None


def sphere_cover(
    vertices: FloatArray, triangles: NDArray[np.int64], error: float = DEFAULT_COVER_ERROR
) -> tuple[FloatArray, FloatArray]:
    """:func:`fit_cover`, cached on disk under the mesh's bytes and the parameters.

    Args:
        vertices: the mesh's vertices (V, 3) [m].
        triangles: its triangles (T, 3), indices into ``vertices``.
        error: as :func:`fit_cover`'s [m], > 0.

    Returns:
        (centres (K, 3) [m], radii (K,) [m]).

    Raises:
        InvalidInput: ``error`` out of range, or a mesh without triangles.
    """
    if (
        isinstance(error, bool)
        or not isinstance(error, int | float)
        or not (math.isfinite(error) and error > 0)
    ):
        raise InvalidInput(f"the sphere cover's error must be a finite number > 0 [m], got {error!r}")
    vertices = np.asarray(vertices, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    if triangles.ndim != 2 or triangles.shape[1] != 3 or len(triangles) == 0:
        raise InvalidInput(f"a mesh to cover needs triangles (T, 3), got {triangles.shape}")
    path = cache_folder("sphere_cover") / f"{_key(vertices, triangles, float(error))}.npz"
    cached = _read_cached(path, vertices, triangles)
    if cached is not None:
        return cached
    centres, radii = fit_cover(vertices, triangles, float(error))
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, npz_bytes({"centres": centres, "radii": radii}))
    return centres, radii


def _fibonacci(n: int) -> FloatArray:
    """n unit directions spread evenly over the sphere (3,)."""
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azimuth = math.pi * (1.0 + math.sqrt(5.0)) * i
    return np.stack([np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)], axis=1)


def _distance_to_triangles(points: FloatArray, corners: FloatArray) -> FloatArray:
    """The distance [m] of each point (N, 3) to the nearest of the triangles (T, 3, 3)."""
    best = np.full(len(points), np.inf)
    for a, b, c in corners:
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        height = (points - a) @ n
        foot = points - height[:, None] * n
        inside = np.ones(len(points), dtype=bool)
        for p, q in ((a, b), (b, c), (c, a)):
            inside &= np.cross(q - p, foot - p) @ n >= 0.0
        dist = np.where(inside, np.abs(height), np.inf)
        for p, q in ((a, b), (b, c), (c, a)):
            t = np.clip((points - p) @ (q - p) / ((q - p) @ (q - p)), 0.0, 1.0)
            dist = np.minimum(dist, np.linalg.norm(points - (p + t[:, None] * (q - p)), axis=1))
        best = np.minimum(best, dist)
    return best


def cover_excess(
    vertices: FloatArray, centres: FloatArray, radii: FloatArray, directions: int = 400
) -> FloatArray:
    """How far each sphere of a cover reaches beyond the mesh's convex hull (the mesh, if it is convex).

    Args:
        vertices: the mesh's vertices (V, 3) [m].
        centres: the spheres' centres (K, 3) [m].
        radii: their radii (K,) [m].
        directions: points sampled on each sphere's surface.

    Returns:
        (K,) [m]: the largest distance from a sampled point of the sphere to the hull's solid.
    """
    hull = _convex_hull(vertices)
    corners = np.asarray(hull.triangles, dtype=np.float64)
    normals, offsets = _hull_planes(vertices)
    out = np.empty(len(radii))
    for k, (centre, radius) in enumerate(zip(centres, radii, strict=True)):
        points = centre + radius * _fibonacci(directions)
        outside = np.max(points @ normals.T - offsets, axis=1) > 0.0
        out[k] = float(_distance_to_triangles(points[outside], corners).max()) if outside.any() else 0.0
    return out
