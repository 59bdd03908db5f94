"""The alpha volume: known shapes, tiled == monolithic, the boundary mesh, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import Delaunay

from gbds.analysis import alpha_shape as workspace
from gbds.analysis import delaunay
from gbds.analysis.alpha_shape import AlphaShape, alpha_volume, hull_volume
from gbds.exceptions import GbdsError, InvalidInput, NonFiniteError, ShapeError
from tests.test_delaunay import clustered_cloud, sorted_rows


def tet_volumes(shape: AlphaShape) -> np.ndarray:
    """Signed volumes [m^3] of the kept tetrahedra, computed independently with determinants."""
    p = shape.points[shape.tetrahedra]
    return np.linalg.det(p[:, 1:] - p[:, :1]) / 6.0


def uniform_ball(n: int, rng: np.random.Generator) -> np.ndarray:
    d = rng.normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True) * rng.random((n, 1)) ** (1 / 3)


# -- alpha volume of known shapes --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cube() -> AlphaShape:
    return alpha_volume(np.random.default_rng(0).random((20_000, 3)), 0.3)


def test_unit_cube(cube: AlphaShape) -> None:
    shape = cube
    hull = hull_volume(shape.points)
    assert shape.method == "monolithic"
    assert shape.n_points == 20_000
    assert shape.volume < hull < 1.0
    # The shortfall is a boundary layer: flat tetrahedra against the faces have circumradius > R.
    # Measured over 6 seeds: 0.9669 +- 0.0009 (std); a layer 0.15 h thick on the 6 m^2 of faces,
    # h = n^(-1/3) = 0.037 m the point spacing. Tolerance 5 std.
    assert shape.volume == pytest.approx(0.9669, abs=0.0045)
    assert np.allclose(tet_volumes(shape).sum(), shape.volume, rtol=1e-12)


def test_ball() -> None:
    points = uniform_ball(20_000, np.random.default_rng(1))
    shape = alpha_volume(points, 0.3)
    # Measured over 6 seeds: 0.9602 +- 0.0010 of 4/3 pi (the boundary layer again, 0.2 h thick).
    assert shape.volume / (4 / 3 * np.pi) == pytest.approx(0.9602, abs=0.005)


def test_huge_radius_is_the_convex_hull() -> None:
    points = uniform_ball(5000, np.random.default_rng(2)) * [1.0, 2.0, 0.5]
    hull = hull_volume(points)
    for radius in (1e6, np.inf):
        assert alpha_volume(points, radius).volume == pytest.approx(hull, rel=1e-9)
    assert alpha_volume(points, np.inf, method="tiled", tile=500).volume == pytest.approx(hull, rel=1e-9)
    # while R = 0.3 carves the sparse outskirts away
    assert alpha_volume(points, 0.3).volume < 0.97 * hull


def test_radius_below_the_spacing_keeps_little() -> None:
    points = np.random.default_rng(3).random((5000, 3))  # spacing 0.06 m
    assert alpha_volume(points, 0.02).volume < 0.05 * alpha_volume(points, 0.2).volume


# -- tiled == monolithic -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def clustered() -> np.ndarray:
    return clustered_cloud()


@pytest.fixture(scope="module")
def monolithic(clustered: np.ndarray) -> AlphaShape:
    return alpha_volume(clustered, 0.08, method="monolithic")


@pytest.fixture(
    scope="module", params=[(1, "numba"), (2, "numba"), (2, "qhull")], ids=["numba-1", "numba-2", "qhull-2"]
)
def tiled(request: pytest.FixtureRequest, clustered: np.ndarray) -> AlphaShape:
    workers, delaunay = request.param
    return alpha_volume(clustered, 0.08, method="tiled", tile=12_000, workers=workers, delaunay=delaunay)


def test_tiled_equals_monolithic(monolithic: AlphaShape, tiled: AlphaShape) -> None:
    assert tiled.method == "tiled"
    assert tiled.n_tiles >= 6
    assert 0.2 * len(monolithic.points) < monolithic.n_tetrahedra  # a non-trivial shape
    assert tiled.volume == pytest.approx(monolithic.volume, rel=1e-3)  # the floor
    assert tiled.volume == pytest.approx(monolithic.volume, rel=1e-12)  # what exactness gives
    assert np.array_equal(sorted_rows(tiled.tetrahedra), sorted_rows(monolithic.tetrahedra))


def test_tiled_sliver_threshold_does_not_matter(monolithic: AlphaShape, tiled: AlphaShape) -> None:
    # The tiles estimate the mean tetrahedron volume from the tetrahedra they own, not from the global
    # Delaunay: a different threshold, but every kept tetrahedron is many orders of magnitude above both,
    # so the kept sets (compared above) are the same.
    assert tiled.sliver_threshold != monolithic.sliver_threshold
    assert tiled.sliver_threshold == pytest.approx(monolithic.sliver_threshold, rel=0.5)
    volumes = tet_volumes(tiled)
    assert volumes.min() > 0.0  # positively oriented
    assert volumes.min() > 1e3 * max(tiled.sliver_threshold, monolithic.sliver_threshold)


def test_tiled_boundary_equals_monolithic(monolithic: AlphaShape, tiled: AlphaShape) -> None:
    mono_faces = monolithic.boundary_faces()
    assert np.array_equal(sorted_rows(tiled.boundary_faces()), sorted_rows(mono_faces))
    mesh = tiled.mesh()
    assert mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(tiled.volume, rel=1e-9)


def test_lattice_slivers_are_dropped_by_both() -> None:
    # A cubic lattice is co-spherical everywhere: Qhull splits each cube into tetrahedra of
    # circumradius sqrt(3)/2 h, some of them flat. The sliver rule must drop the flat ones.
    h = 0.1
    axis = np.arange(12) * h
    points = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    simplices = Delaunay(points).simplices
    p = points[simplices]
    flat = np.abs(np.linalg.det(p[:, 1:] - p[:, :1])) < 1e-12 * h**3
    assert flat.sum() > 100
    # round-off makes the numba insertion give up here: the tiles go to Qhull
    assert delaunay._delaunay_bw(points) is None
    radius = 0.9 * h  # above sqrt(3)/2 h: every cube is kept
    mono = alpha_volume(points, radius, method="monolithic")
    tiles = alpha_volume(points, radius, method="tiled", tile=300, workers=1)
    assert tiles.n_tiles > 1
    for shape in (mono, tiles):
        assert shape.volume == pytest.approx((11 * h) ** 3, rel=1e-12)
        assert shape.n_tetrahedra == len(simplices) - flat.sum()
        assert shape.mesh().volume == pytest.approx((11 * h) ** 3, rel=1e-12)


def test_duplicate_points() -> None:
    points = np.random.default_rng(10).random((6000, 3))
    doubled = np.concatenate([points, points[:2000]])
    assert delaunay._delaunay_bw(doubled) is not None  # copies are skipped, not given up on
    reference = alpha_volume(points, 0.2, method="monolithic")
    for method in ("monolithic", "tiled"):
        shape = alpha_volume(doubled, 0.2, method=method, tile=2000, workers=1)
        assert shape.volume == pytest.approx(reference.volume, rel=1e-12)
        assert shape.n_tetrahedra == reference.n_tetrahedra


def test_far_from_the_origin() -> None:
    # the alpha shape is translation invariant; Qhull alone loses it 1e4 m away (its lifted |x|^2)
    points = np.random.default_rng(11).random((20_000, 3))
    reference = alpha_volume(points, 0.1, method="monolithic")
    for method in ("monolithic", "tiled"):
        shape = alpha_volume(points + [1e4, -2e4, 5e5], 0.1, method=method, tile=7000, workers=1)
        assert shape.volume == pytest.approx(reference.volume, rel=1e-9)


def test_tile_without_volume_is_skipped() -> None:
    # A flat patch 2 m above a cube: the tile holding only the patch cannot be triangulated, and
    # nothing of the patch is within R of the cube, so the shape is the cube's alone.
    rng = np.random.default_rng(4)
    cube = rng.random((2000, 3))
    patch = np.column_stack([rng.random((2000, 2)), np.full(2000, 3.0)])
    tiles = alpha_volume(np.concatenate([cube, patch]), 0.3, method="tiled", tile=2000, workers=1)
    assert tiles.n_tiles == 2
    assert tiles.volume == pytest.approx(alpha_volume(cube, 0.3).volume, rel=1e-12)


def test_auto_tiles_large_clouds(monkeypatch: pytest.MonkeyPatch) -> None:
    points = np.random.default_rng(5).random((3000, 3))
    assert alpha_volume(points, 0.1).method == "monolithic"
    monkeypatch.setattr(workspace, "MONOLITHIC_MAX_POINTS", 1000)
    monkeypatch.setattr(workspace, "TILE_POINTS", 1000)
    shape = alpha_volume(points, 0.1, workers=1)
    assert shape.method == "tiled"
    assert shape.n_tiles == 3


# -- the boundary mesh --------------------------------------------------------------------------------


def test_mesh_volume_and_export(cube: AlphaShape, tmp_path: Path) -> None:
    shape = cube
    mesh = shape.mesh()
    assert isinstance(mesh, trimesh.Trimesh)
    assert mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(shape.volume, rel=1e-9)  # > 0: the faces point outwards
    # the boundary is the set of faces that belong to exactly one kept tetrahedron
    all_faces = np.sort(
        shape.tetrahedra[:, [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]].reshape(-1, 3), axis=1
    )
    unique, count = np.unique(all_faces, axis=0, return_counts=True)
    assert count.max() == 2
    assert np.array_equal(sorted_rows(shape.boundary_faces()), unique[count == 1])
    assert len(mesh.faces) == np.count_nonzero(count == 1)
    for suffix, rel in ((".ply", 1e-9), (".stl", 1e-5), (".glb", 1e-5)):  # STL and GLB store float32
        path = tmp_path / f"alpha{suffix}"
        mesh.export(path)
        loaded = trimesh.load(path, force="mesh")
        assert isinstance(loaded, trimesh.Trimesh)
        assert len(loaded.faces) == len(mesh.faces)
        assert loaded.volume == pytest.approx(shape.volume, rel=rel)


def test_empty_shape() -> None:
    points = np.random.default_rng(8).random((500, 3))
    shape = alpha_volume(points, 1e-4)
    assert shape.volume == 0.0
    assert shape.n_tetrahedra == 0
    assert len(shape.mesh().faces) == 0


# -- bad input -----------------------------------------------------------------------------------------


def test_bad_input() -> None:
    good = np.random.default_rng(9).random((50, 3))
    nan = good.copy()
    nan[3, 1] = np.nan
    plane = good.copy()
    plane[:, 2] = 0.5
    cases = [
        (ShapeError, lambda: alpha_volume(good[:, :2], 0.1)),
        (ShapeError, lambda: alpha_volume(good.ravel(), 0.1)),
        (NonFiniteError, lambda: alpha_volume(nan, 0.1)),
        (InvalidInput, lambda: alpha_volume(good[:3], 0.1)),
        (InvalidInput, lambda: alpha_volume(plane, 0.1)),
        (InvalidInput, lambda: alpha_volume(np.ones((10, 3)), 0.1)),
        (InvalidInput, lambda: alpha_volume(good, 0.0)),
        (InvalidInput, lambda: alpha_volume(good, -1.0)),
        (InvalidInput, lambda: alpha_volume(good, np.nan)),
        (InvalidInput, lambda: alpha_volume(good, "wide")),  # type: ignore[arg-type]
        (InvalidInput, lambda: alpha_volume(good, 0.1, method="fast")),  # type: ignore[arg-type]
        (InvalidInput, lambda: alpha_volume(good, 0.1, tile=3)),
        (InvalidInput, lambda: alpha_volume(good, 0.1, workers=0)),
        (InvalidInput, lambda: alpha_volume(good, 0.1, delaunay="cgal")),  # type: ignore[arg-type]
        (ShapeError, lambda: hull_volume(good[:, :2])),
        (InvalidInput, lambda: hull_volume(plane)),
    ]
    for error, call in cases:
        with pytest.raises(error) as info:
            call()
        assert isinstance(info.value, GbdsError)
