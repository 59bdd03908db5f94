"""The volume of a point cloud: its alpha shape and its convex hull.

The alpha volume is MATLAB's ``alphavol`` (J. Lundgren), the estimator of the paper's Tables 1 and 3:
Delaunay tetrahedralisation of the points, drop the tetrahedra of volume <= 1e-12 x the mean
tetrahedron volume (flat ones, whose circumradius is meaningless), keep those of circumradius < R,
and sum their volumes. For millions of points it is computed tile by tile in worker processes
(:mod:`gbds.analysis._tiling`), each tile triangulated by :mod:`gbds.analysis.delaunay` (see
:func:`alpha_volume`); occupancy-based measures live in :mod:`gbds.voxels`, the motor-babbling ground
truth in :mod:`gbds.analysis.ground_truth`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray
from gbds._validation import as_float, as_int, as_matrix
from gbds.analysis._tiling import BITS, Candidates, Tile, make_tiles, run_tiles
from gbds.analysis.delaunay import Engine, Int32Array, spans_volume
from gbds.exceptions import InvalidInput

if TYPE_CHECKING:
    import trimesh

# trimesh and scipy.spatial are imported where they are used: together they take 1.5 s to import, half of
# every gbds command's start (and of every test that runs one), for the few commands that measure volumes.

__all__ = [
    "MARGIN",
    "MONOLITHIC_MAX_POINTS",
    "SLIVER_FRACTION",
    "TILE_POINTS",
    "AlphaShape",
    "alpha_volume",
    "hull_volume",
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


def _as_cloud(points: ArrayLike) -> FloatArray:
    """``points`` as finite float64 (N, 3), N >= 4, not all on one plane."""
    pts = as_matrix(points, 3, "points")
    if len(pts) < 4:
        raise InvalidInput(f"points must hold at least 4 points to span a volume, got {len(pts)}")
    if not spans_volume(pts):
        raise InvalidInput("points lie on a plane, a line or one point: they span no volume")
    return pts


def hull_volume(points: ArrayLike) -> float:
    """The volume of the convex hull of a point cloud.

    Args:
        points: the cloud (N, 3) [m], N >= 4, not all on one plane.

    Returns:
        The hull's volume [m^3].
    """
    from scipy.spatial import ConvexHull

    return float(ConvexHull(_as_cloud(points)).volume)


@dataclass(frozen=True, eq=False)
class AlphaShape:
    """The alpha shape of a point cloud at radius R: the kept Delaunay tetrahedra and their volume.

    ``tetrahedra`` (M, 4) indexes ``points`` and is positively oriented (ascending indices, the last
    two swapped where needed). ``sliver_threshold`` [m^3] is 1e-12 x the mean tetrahedron volume used
    to drop flat tetrahedra.
    """

    volume: float  # [m^3]
    radius: float  # [m], the alpha radius R
    n_points: int
    method: Literal["monolithic", "tiled"]
    n_tiles: int
    sliver_threshold: float  # [m^3]
    tetrahedra: Int32Array = field(repr=False)
    points: FloatArray = field(repr=False)  # (N, 3) [m], read-only copy of the input
    _open: NDArray[np.uint8] = field(repr=False)
    _extra: Int32Array = field(repr=False)  # (F, 3) faces of kept tetrahedra next to dropped slivers

    @property
    def n_tetrahedra(self) -> int:
        """Number of kept tetrahedra."""
        return len(self.tetrahedra)

    def boundary_faces(self) -> Int32Array:
        """The boundary of the shape: the faces of kept tetrahedra not shared with another kept one.

        Returns:
            The outward-oriented triangles (F, 3), indices into ``points``.
        """
        faces = np.concatenate(
            [
                self.tetrahedra[(self._open & bit) != 0][:, face]
                for face, bit in zip(_FACES, BITS, strict=True)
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
        """The boundary as a triangle mesh.

        Returns:
            A winding-consistent mesh [m] whose signed volume is ``volume`` [m^3] (not watertight where
            the shape pinches at an edge or a vertex).
        """
        import trimesh

        faces = self.boundary_faces()
        used, inverse = np.unique(faces, return_inverse=True)
        return trimesh.Trimesh(vertices=self.points[used], faces=inverse.reshape(faces.shape), process=False)


def _collect(
    pts: FloatArray, tiles: list[Tile], bound: float, engine: Engine, workers: int
) -> list[Candidates]:
    """Every tile's candidates, renumbered into ``pts``."""
    from scipy.spatial import QhullError

    parts: list[Candidates] = []
    try:
        for done, found in run_tiles(pts, tiles, bound, engine, workers):
            if found is not None:
                parts.append(found._replace(tets=done.grown.astype(np.int32)[found.tets]))
    except QhullError as exc:
        raise InvalidInput(f"Qhull cannot triangulate the points: {str(exc).splitlines()[0]}") from exc
    return parts


def _drop_slivers(
    parts: list[Candidates],
) -> tuple[Int32Array, FloatArray, NDArray[np.uint8], Int32Array, float]:
    """The candidates of all tiles without the slivers: (tetrahedra, volumes [m^3], open-face bits, the
    faces that dropping slivers opened, the sliver threshold [m^3])."""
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
            for face, bit in zip(_FACES, BITS, strict=True)
        ]
    )
    if sliver.any():  # rare: copy only then
        tets, volumes, open_bits = tets[~sliver], volumes[~sliver], open_bits[~sliver]
    return tets, volumes, open_bits, extra, threshold


def _alpha_radius(radius: float) -> float:
    """R as a float > 0 [m]; inf keeps every tetrahedron (the convex hull)."""
    bound = as_float(radius, "radius", "m")
    if not bound > 0.0:  # also refuses NaN
        raise InvalidInput(f"radius must be > 0 [m], got {radius!r}")
    return bound


def alpha_volume(
    points: ArrayLike,
    radius: float,
    *,
    method: Literal["auto", "tiled", "monolithic"] = "auto",
    tile: int | None = None,
    workers: int | None = None,
    delaunay: Engine = "numba",
) -> AlphaShape:
    """The alpha shape and alpha volume of a point cloud at the alpha radius R.

    ``method="monolithic"`` triangulates all points at once (scipy's Qhull). ``"tiled"`` cuts space
    into boxes owning about ``tile`` points each and triangulates each box grown by :data:`MARGIN` x R,
    keeping the tetrahedra whose circumcentre lies in the box: such a tetrahedron's circumsphere lies
    inside the grown box, so it is empty in the whole cloud iff it is in the box's points, and the kept
    set equals the monolithic one (up to ties in co-spherical point sets). The mean volume behind the
    1e-12 sliver rule is then taken over the tetrahedra the boxes own (by circumcentre if it is within
    R, else by centroid) instead of the global Delaunay's; the rule only removes numerically flat
    tetrahedra, orders of magnitude below either threshold. ``"auto"`` is monolithic up to
    :data:`MONOLITHIC_MAX_POINTS` points and tiled above.

    Args:
        points: the cloud (N, 3) [m], N >= 4, not all on one plane.
        radius: the alpha radius R [m], > 0: the circumradius bound of the kept tetrahedra (inf: the
            convex hull).
        method: "auto", "tiled" or "monolithic".
        tile: points a tile owns, >= 4 (default :data:`TILE_POINTS`).
        workers: processes triangulating the tiles, >= 1 (default ``os.cpu_count()``).
        delaunay: how tiles are triangulated: "numba", a Bowyer-Watson insertion (faster than Qhull,
            docs/performance.md) that hands a tile to Qhull whenever floating-point round-off could make
            it invalid (e.g. on lattices), or "qhull".

    Returns:
        The shape: its volume [m^3], kept tetrahedra and boundary.
    """
    pts = _as_cloud(points)
    bound = _alpha_radius(radius)
    if method not in ("auto", "tiled", "monolithic"):
        raise InvalidInput(f"method must be 'auto', 'tiled' or 'monolithic', got {method!r}")
    if delaunay not in ("numba", "qhull"):
        raise InvalidInput(f"delaunay must be 'numba' or 'qhull', got {delaunay!r}")
    per_tile = TILE_POINTS if tile is None else as_int(tile, "tile", minimum=4)
    n_workers = (os.cpu_count() or 1) if workers is None else as_int(workers, "workers", minimum=1)
    tiled = method == "tiled" or (method == "auto" and len(pts) > MONOLITHIC_MAX_POINTS)
    tiles = make_tiles(pts, tiled, per_tile, MARGIN * bound)
    parts = _collect(pts, tiles, bound, delaunay if tiled else "qhull", n_workers)
    tets, volumes, open_bits, extra, threshold = _drop_slivers(parts)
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
