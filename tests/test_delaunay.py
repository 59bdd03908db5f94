"""The Delaunay kernel of one tile: Bowyer-Watson gives a Delaunay triangulation, Qhull takes over where
round-off would make it invalid."""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from gbds.analysis import delaunay


def sorted_rows(a: np.ndarray) -> np.ndarray:
    rows = np.sort(a, axis=1)
    return rows[np.lexsort(rows.T[::-1])]


def clustered_cloud() -> np.ndarray:
    """1e5 points in 8 Gaussian blobs of 4-40 cm over a 2 m box: density varies 1000-fold."""
    rng = np.random.default_rng(7)
    centres = rng.uniform(-1.0, 1.0, (8, 3))
    sigmas = np.geomspace(0.04, 0.4, 8)
    counts = rng.multinomial(100_000, np.full(8, 1 / 8))
    return np.concatenate([rng.normal(c, s, (k, 3)) for c, s, k in zip(centres, sigmas, counts, strict=True)])


def circumradii(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Circumradius [m] of each tetrahedron, from the 3x3 linear system of its circumcentre."""
    p = points[tets]
    edges = p[:, 1:] - p[:, :1]
    centre = np.linalg.solve(2.0 * edges, (edges**2).sum(axis=2)[..., None])[..., 0]
    return np.linalg.norm(centre, axis=1)


def test_bowyer_watson_is_a_delaunay_triangulation() -> None:
    points = clustered_cloud()[::5]
    found = delaunay._delaunay_bw(points)
    assert found is not None  # no round-off trouble on generic points
    tets, neighbours = found
    p = points[tets]
    assert (np.linalg.det(p[:, 1:] - p[:, :1]) > 0).all()
    # neighbours are mutual and share the face opposite the vertex
    rows, cols = np.nonzero(neighbours >= 0)
    other = neighbours[rows, cols]
    back = np.argmax(neighbours[other] == rows[:, None], axis=1)
    assert (neighbours[other, back] == rows).all()
    mask = np.ones((len(rows), 4), bool)
    mask[np.arange(len(rows)), cols] = False
    mine = np.sort(tets[rows][mask].reshape(-1, 3), axis=1)
    mask[:] = True
    mask[np.arange(len(rows)), back] = False
    theirs = np.sort(tets[other][mask].reshape(-1, 3), axis=1)
    assert np.array_equal(mine, theirs)
    # the same small tetrahedra as Qhull (the enclosing tetrahedron changes only huge ones)
    qhull = Delaunay(points).simplices
    small = circumradii(points, tets) < 0.2
    assert small.mean() > 0.5
    assert np.array_equal(sorted_rows(tets[small]), sorted_rows(qhull[circumradii(points, qhull) < 0.2]))


def test_lattice_goes_to_qhull() -> None:
    # round-off makes the insertion give up on a cubic lattice: tetrahedralise hands it to Qhull
    axis = np.arange(6) * 0.1
    points = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    assert delaunay._delaunay_bw(points) is None
    simplices, neighbours = delaunay.tetrahedralise(points, 0.09, "numba")
    centred = Delaunay(points - (points.min(axis=0) + points.max(axis=0)) / 2.0)
    assert np.array_equal(simplices, centred.simplices)
    assert np.array_equal(neighbours, centred.neighbors)
    assert not delaunay.spans_volume(points * [1.0, 1.0, 0.0])  # one plane
