"""A conservative sphere cover of a triangle mesh: few spheres, every triangle inside one of them.

Where a robot's collision geometry is a mesh, the geometric collision backend checks spheres instead:
a distance between covers is a lower bound on the distance between the meshes' surfaces, since every
triangle lies inside a sphere of its cover (:func:`fit_cover`). The triangles are split into clusters
(k-means on their centroids, weighted by area, seeded), and each cluster gets the sphere that holds its
triangles' vertices (so the triangles, spheres being convex) and reaches least beyond the mesh's convex
hull: its centre minimises the radius plus the largest height of the centre above a hull face's plane
(a convex function, minimised by Nelder-Mead). The count grows until that excess is at most ``error``
or ``max_spheres`` is reached. :func:`sphere_cover` caches each cover on disk (``$GBDS_CACHE_DIR``) under
the SHA-256 of the mesh's vertices and triangles and the parameters, and checks on reading that the cover
still holds every triangle. :func:`cover_excess` measures how far each sphere reaches beyond the hull.
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.optimize import minimize

from gbds._io import atomic_write_bytes, cache_folder, npz_bytes
from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput

__all__ = [
    "DEFAULT_COVER_ERROR",
    "DEFAULT_COVER_SPHERES",
    "cover_excess",
    "enclosed",
    "fit_cover",
    "sphere_cover",
]

#: The largest reach of a cover's sphere beyond the mesh's convex hull that :func:`fit_cover` aims at [m].
DEFAULT_COVER_ERROR = 0.01
#: The most spheres of one mesh's cover.
DEFAULT_COVER_SPHERES = 16
#: The version of the fitting, part of the cache key: a changed fit is not read from an old cache.
_VERSION = 1
#: Added to each radius beyond the farthest vertex [m]: the enclosure holds in floating point.
_MARGIN = 1e-9
_LLOYD_STEPS = 25


def _hull_planes(vertices: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The convex hull's face planes: unit normals (F, 3) and offsets (F,), n . x <= d inside [m]."""
    hull = trimesh.convex.convex_hull(vertices)
    normals = np.asarray(hull.face_normals, dtype=np.float64)
    offsets = np.einsum("ij,ij->i", normals, np.asarray(hull.triangles_center, dtype=np.float64))
    return normals, offsets


def _kmeans(points: FloatArray, weights: FloatArray, k: int) -> NDArray[np.int64]:
    """Lloyd's k-means, seeded by farthest points from the weighted mean: each point's cluster (N,)."""
    mean = np.average(points, axis=0, weights=weights)
    centres = [points[np.argmax(np.linalg.norm(points - mean, axis=1))]]
    for _ in range(1, k):
        gap = np.min(np.linalg.norm(points[:, None] - np.array(centres)[None], axis=2), axis=1)
        centres.append(points[np.argmax(gap)])
    c = np.array(centres)
    labels = np.zeros(len(points), dtype=np.int64)
    for _ in range(_LLOYD_STEPS):
        labels = np.argmin(np.linalg.norm(points[:, None] - c[None], axis=2), axis=1)
        for j in range(k):
            members = labels == j
            if members.any():
                c[j] = np.average(points[members], axis=0, weights=weights[members])
    return labels


def _fit_sphere(
    points: FloatArray, normals: FloatArray, offsets: FloatArray
) -> tuple[FloatArray, float, float]:
    """The sphere holding ``points`` that reaches least beyond the hull planes: (centre, radius, excess)."""

    def excess(c: FloatArray) -> float:
        return float(np.max(normals @ c - offsets) + np.max(np.linalg.norm(points - c, axis=1)))

    start = points.mean(axis=0)
    inward = -normals[np.argmax(normals @ start - offsets)]
    best = None
    for depth in (0.0, 0.5, 1.0):  # a few starts: the minimum is inside, at a depth not known before
        radius = float(np.max(np.linalg.norm(points - start, axis=1)))
        x0 = start + depth * radius * inward
        found = minimize(excess, x0, method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-7})
        if best is None or found.fun < best.fun:
            best = found
    assert best is not None
    centre = np.asarray(best.x, dtype=np.float64)
    radius = float(np.max(np.linalg.norm(points - centre, axis=1))) + _MARGIN
    return centre, radius, float(np.max(normals @ centre - offsets)) + radius


def fit_cover(
    vertices: FloatArray, triangles: NDArray[np.int64], error: float, max_spheres: int
) -> tuple[FloatArray, FloatArray]:
    """Fit a sphere cover to a mesh (the module's method).

    Args:
        vertices: the mesh's vertices (V, 3) [m].
        triangles: its triangles (T, 3), indices into ``vertices``.
        error: the largest reach of a sphere beyond the mesh's convex hull aimed at [m], > 0.
        max_spheres: the most spheres, >= 1 (the cover stops there even if ``error`` is not reached).

    Returns:
        (centres (K, 3) [m], radii (K,) [m]): every triangle lies inside at least one sphere.
    """
    corners = vertices[triangles]  # (T, 3, 3)
    centroids = corners.mean(axis=1)
    areas = 0.5 * np.linalg.norm(
        np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
    )
    weights = areas + 1e-12 * max(float(areas.max()), 1.0)  # degenerate triangles still count
    normals, offsets = _hull_planes(vertices)
    best: tuple[FloatArray, FloatArray] | None = None
    for k in range(1, min(max_spheres, len(triangles)) + 1):
        labels = _kmeans(centroids, weights, k)
        fits = [
            _fit_sphere(np.unique(corners[labels == j].reshape(-1, 3), axis=0), normals, offsets)
            for j in range(k)
            if np.any(labels == j)
        ]
        best = (np.array([f[0] for f in fits]), np.array([f[1] for f in fits]))
        if max(f[2] for f in fits) <= error:
            break
    assert best is not None
    return best


def enclosed(
    vertices: FloatArray, triangles: NDArray[np.int64], centres: FloatArray, radii: FloatArray
) -> NDArray[np.bool_]:
    """Which triangles lie inside at least one sphere (all three corners inside one).

    Args:
        vertices: the mesh's vertices (V, 3) [m].
        triangles: its triangles (T, 3).
        centres: the spheres' centres (K, 3) [m].
        radii: their radii (K,) [m].

    Returns:
        (T,) bool.
    """
    corners = vertices[triangles]  # (T, 3, 3)
    reach = np.linalg.norm(corners[:, :, None, :] - centres[None, None], axis=3)  # (T, 3, K)
    return np.any(np.all(reach <= radii[None, None], axis=1), axis=1)


def _key(vertices: FloatArray, triangles: NDArray[np.int64], error: float, max_spheres: int) -> str:
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
    digest.update(np.ascontiguousarray(triangles, dtype="<i8").tobytes())
    params = {"version": _VERSION, "error": error, "max_spheres": max_spheres}
    digest.update(json.dumps(params, sort_keys=True).encode())
    return digest.hexdigest()


def _read_cached(
    path: str, vertices: FloatArray, triangles: NDArray[np.int64]
) -> tuple[FloatArray, FloatArray] | None:
    """A cached cover, if the file is one and still holds every triangle."""
    try:
        with np.load(path, allow_pickle=False) as data:
            centres = np.asarray(data["centres"], dtype=np.float64)
            radii = np.asarray(data["radii"], dtype=np.float64)
    except (OSError, ValueError, KeyError):
        return None
    if centres.ndim != 2 or centres.shape[1:] != (3,) or radii.shape != (len(centres),) or len(radii) == 0:
        return None
    if not (np.all(np.isfinite(centres)) and np.all(np.isfinite(radii))):
        return None
    return (centres, radii) if enclosed(vertices, triangles, centres, radii).all() else None


def sphere_cover(
    vertices: FloatArray,
    triangles: NDArray[np.int64],
    error: float = DEFAULT_COVER_ERROR,
    max_spheres: int = DEFAULT_COVER_SPHERES,
) -> tuple[FloatArray, FloatArray]:
    """:func:`fit_cover`, cached on disk under the mesh's bytes and the parameters.

    Args:
        vertices: the mesh's vertices (V, 3) [m].
        triangles: its triangles (T, 3), indices into ``vertices``.
        error: as :func:`fit_cover`'s [m], > 0.
        max_spheres: as :func:`fit_cover`'s, >= 1.

    Returns:
        (centres (K, 3) [m], radii (K,) [m]).

    Raises:
        InvalidInput: a parameter out of range, or a mesh without triangles.
    """
    if not (isinstance(error, int | float) and math.isfinite(error) and error > 0):
        raise InvalidInput(f"cover error must be a finite number > 0 [m], got {error!r}")
    if isinstance(max_spheres, bool) or not isinstance(max_spheres, int) or max_spheres < 1:
        raise InvalidInput(f"cover max_spheres must be an integer >= 1, got {max_spheres!r}")
    vertices = np.asarray(vertices, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    if triangles.ndim != 2 or triangles.shape[1] != 3 or len(triangles) == 0:
        raise InvalidInput(f"a mesh to cover needs triangles (T, 3), got {triangles.shape}")
    path = cache_folder("sphere_cover") / f"{_key(vertices, triangles, float(error), max_spheres)}.npz"
    cached = _read_cached(str(path), vertices, triangles)
    if cached is not None:
        return cached
    centres, radii = fit_cover(vertices, triangles, float(error), max_spheres)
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
    hull = trimesh.convex.convex_hull(vertices)
    corners = np.asarray(hull.triangles, dtype=np.float64)
    normals, offsets = _hull_planes(vertices)
    out = np.empty(len(radii))
    for k, (centre, radius) in enumerate(zip(centres, radii, strict=True)):
        points = centre + radius * _fibonacci(directions)
        outside = np.max(points @ normals.T - offsets, axis=1) > 0.0
        out[k] = float(_distance_to_triangles(points[outside], corners).max()) if outside.any() else 0.0
    return out
