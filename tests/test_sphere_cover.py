"""The conservative sphere cover of meshes (gbds.robot.sphere_cover) on panda's collision meshes: every
triangle held, the reach beyond the mesh bounded, the cache keyed by the mesh and the parameters."""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import trimesh

from gbds.exceptions import InvalidInput, UnsupportedRobot
from gbds.robot.collision_shapes import mesh_triangles
from gbds.robot.geometry import reduced_geometry
from gbds.robot.loading import load_robot
from gbds.robot.sphere_cover import DEFAULT_COVER_ERROR, cover_excess, covered, fit_cover, sphere_cover


@pytest.fixture(scope="module")
def panda_meshes() -> list[tuple[np.ndarray, np.ndarray]]:
    _, geometry = reduced_geometry(load_robot("panda"), pin.GeometryType.COLLISION)
    return [
        mesh_triangles(g.geometry)
        for g in geometry.geometryObjects
        if isinstance(g.geometry, coal.BVHModelBase)
    ]


def held_by_samples(
    vertices: np.ndarray, triangles: np.ndarray, centres: np.ndarray, radii: np.ndarray
) -> bool:
    """Whether points spread over every triangle (a barycentric grid) each lie in a sphere: a check that
    does not split triangles as :func:`covered` does."""
    steps = 12
    grid = np.array([(i, j, steps - i - j) for i in range(steps + 1) for j in range(steps + 1 - i)]) / steps
    points = np.einsum("gk,tkx->tgx", grid, vertices[triangles]).reshape(-1, 3)
    gap = np.linalg.norm(points[:, None] - centres[None], axis=2)
    return bool(np.all(np.any(gap <= radii[None], axis=1)))


def test_every_triangle_of_every_panda_mesh_is_held_by_its_cover(
    panda_meshes: list[tuple[np.ndarray, np.ndarray]],
) -> None:
    total = 0
    for vertices, triangles in panda_meshes:
        centres, radii = sphere_cover(vertices, triangles)
        assert covered(vertices, triangles, centres, radii).all()
        assert held_by_samples(vertices, triangles, centres, radii)
        total += len(radii)
    assert 9 <= total <= 150  # few spheres for 9 meshes of 200-300 triangles


def test_no_sphere_reaches_further_beyond_the_mesh_than_the_error(
    panda_meshes: list[tuple[np.ndarray, np.ndarray]],
) -> None:
    for vertices, triangles in panda_meshes[:3]:
        centres, radii = sphere_cover(vertices, triangles, 0.03)
        excess = cover_excess(vertices, centres, radii)
        assert excess.max() <= 0.03 + 1e-6
        assert excess.max() > 0.005  # a sphere cover is fatter than its mesh: the measure sees it


def test_a_smaller_error_takes_more_spheres_that_reach_less_far() -> None:
    box = trimesh.creation.box((0.3, 0.1, 0.1))
    vertices, triangles = np.asarray(box.vertices), np.asarray(box.faces, dtype=np.int64)
    coarse = fit_cover(vertices, triangles, 0.04)
    fine = fit_cover(vertices, triangles, 0.01)
    assert len(fine[1]) > len(coarse[1])
    assert cover_excess(vertices, *fine).max() < cover_excess(vertices, *coarse).max()
    for centres, radii in (coarse, fine):
        assert covered(vertices, triangles, centres, radii).all()


def test_a_triangle_outside_every_sphere_is_not_covered() -> None:
    vertices = np.array([[0.0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [1.0, 0, 0], [1.1, 0, 0], [1.0, 0.1, 0]])
    triangles = np.array([[0, 1, 2], [3, 4, 5]])
    centres, radii = np.array([[0.03, 0.03, 0.0]]), np.array([0.1])
    assert covered(vertices, triangles, centres, radii).tolist() == [True, False]
    # two spheres that together hold a triangle neither holds alone
    halves = np.array([[0.025, 0.025, 0.0], [0.075, 0.0, 0.0], [0.0, 0.075, 0.0]])
    assert covered(vertices, triangles[:1], halves, np.full(3, 0.055)).all()


def files_since(folder: Path, before: set[Path]) -> set[Path]:
    """The cache files written since ``before`` was listed."""
    return set(folder.glob("*.npz")) - before


def listed(folder: Path) -> set[Path]:
    return set(folder.glob("*.npz")) if folder.exists() else set()


def test_the_cover_is_cached_under_the_mesh_and_the_error(
    cache_dir: Path, panda_meshes: list[tuple[np.ndarray, np.ndarray]]
) -> None:
    vertices, triangles = panda_meshes[7]
    folder = cache_dir / "sphere_cover"
    before = listed(folder)
    first = sphere_cover(vertices, triangles, 0.035)
    (new,) = files_since(folder, before)
    stamp = new.stat().st_mtime_ns
    again = sphere_cover(vertices, triangles, 0.035)
    assert new.stat().st_mtime_ns == stamp  # read, not fitted and written again
    assert np.array_equal(first[0], again[0]) and np.array_equal(first[1], again[1])
    other = sphere_cover(vertices, triangles, 0.036)  # another error: another file
    assert len(files_since(folder, before)) == 2
    assert not np.array_equal(first[1], other[1]) or len(first[1]) != len(other[1])
    moved = vertices.copy()
    moved[0] += 0.001  # another mesh: another file
    sphere_cover(moved, triangles, 0.035)
    assert len(files_since(folder, before)) == 3


def test_a_cached_cover_that_no_longer_holds_the_mesh_is_fitted_again(
    cache_dir: Path, panda_meshes: list[tuple[np.ndarray, np.ndarray]]
) -> None:
    vertices, triangles = panda_meshes[6]
    folder = cache_dir / "sphere_cover"
    before = listed(folder)
    centres, radii = sphere_cover(vertices, triangles, 0.045)
    (path,) = files_since(folder, before)
    np.savez(path.with_suffix(""), centres=centres, radii=radii * 0.5)  # savez adds .npz
    again = sphere_cover(vertices, triangles, 0.045)
    assert np.array_equal(again[1], radii)
    path.write_bytes(b"not a zip file")
    assert np.array_equal(sphere_cover(vertices, triangles, 0.045)[1], radii)


@pytest.mark.parametrize("error", [0.0, -0.01, float("nan"), float("inf"), True, "0.01"])
def test_a_bad_error_is_refused(error: object) -> None:
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    with pytest.raises(InvalidInput, match="error must be a finite number > 0"):
        sphere_cover(np.asarray(box.vertices), np.asarray(box.faces), error)  # type: ignore[arg-type]


def test_a_mesh_without_triangles_is_refused() -> None:
    with pytest.raises(InvalidInput, match="needs triangles"):
        sphere_cover(np.zeros((3, 3)), np.zeros((0, 3), dtype=np.int64), DEFAULT_COVER_ERROR)


def test_a_mesh_too_large_for_its_error_is_refused_before_any_allocation() -> None:
    # a 4 m wall at 3 cm: 135,168 pieces; the fit would weigh 1.9e10 pairs of piece and sphere (it took
    # more than 24 GB); at 0.5 m the same wall is covered
    wall = trimesh.creation.box(extents=(4.0, 1.0, 0.5))
    vertices, triangles = np.asarray(wall.vertices), np.asarray(wall.faces)
    with pytest.raises(UnsupportedRobot, match=r"12 triangles spanning \[4.0, 1.0, 0.5\] m .* 135168 pieces"):
        sphere_cover(vertices, triangles, DEFAULT_COVER_ERROR)
    centres, radii = fit_cover(vertices, triangles, 0.5)
    assert covered(vertices, triangles, centres, radii).all()
