"""The robot's collision geometry as shapes (gbds.robot.collision_shapes): the pairs of the collision
matrix, and the bounds never above coal's distances on the URDF geometry (panda's meshes through their
sphere covers, COMAN's primitives, obstacles and the floor)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import trimesh

from gbds.exceptions import InvalidInput
from gbds.robot._shape_kernels import BOX, CYLINDER, HALFSPACE, SPHERE, distances
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_shapes import ShapeSet, named_shape_set, shape_set
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from gbds.robot.obstacles import load_obstacles

SAMPLES = 300


@pytest.fixture(scope="module")
def panda() -> Robot:
    return load_robot("panda")


def coal_distances(checker: CoalBackend, q: np.ndarray) -> tuple[list[tuple[str, str]], np.ndarray]:
    """coal's distance for every geometry pair the checker checks, named by its two sides."""
    model, geometry = checker.geometry_model
    data, gdata = model.createData(), pin.GeometryData(geometry)
    pin.computeDistances(model, data, geometry, gdata, checker.robot.to_pinocchio(q))
    obstacle = {o.name for o in checker.obstacles.items} | {"floor"}
    names = [
        g.name if g.name in obstacle else model.frames[g.parentFrame].name for g in geometry.geometryObjects
    ]
    sides = [(names[p.first], names[p.second]) for p in geometry.collisionPairs]
    return sides, np.array([r.min_distance for r in gdata.distanceResults])


def test_comans_shapes_are_its_primitives_and_its_pairs_the_checked_ones() -> None:
    coman = load_robot("coman")
    checker = CoalBackend(coman, samples=SAMPLES)
    shapes = shape_set(coman, "self", matrix=checker.matrix)
    _, geometry = checker.geometry_model
    assert len(shapes.kind) == geometry.ngeoms
    assert set(shapes.kind.tolist()) == {SPHERE, BOX, CYLINDER}
    theirs = {tuple(sorted((p.first, p.second))) for p in geometry.collisionPairs}
    assert {tuple(sorted(p)) for p in shapes.pairs.tolist()} == theirs
    assert np.array_equal(shapes.pair_links, shapes.body[shapes.pairs])
    for s in range(len(shapes.kind)):  # each bound holds its shape: a box's corners, a cylinder's rims
        size = shapes.size[s]
        extent = {SPHERE: size[0], BOX: math.hypot(*size), CYLINDER: math.hypot(size[0], size[1])}
        assert shapes.bound[s] >= extent[int(shapes.kind[s])] - 1e-15


def test_comans_bounds_agree_with_coal_on_random_postures() -> None:
    coman = load_robot("coman")
    checker = CoalBackend(coman, samples=SAMPLES)
    shapes = shape_set(coman, "self", matrix=checker.matrix)
    _, geometry = checker.geometry_model
    index = {tuple(sorted((p.first, p.second))): k for k, p in enumerate(geometry.collisionPairs)}
    order = [index[tuple(sorted(p))] for p in shapes.pairs.tolist()]
    for q in coman.sample(200, rng=5):
        ours = distances(q, shapes)
        _, theirs = coal_distances(checker, q)
        theirs = theirs[order]
        clear = np.abs(theirs) > 1e-6
        assert np.all(ours[clear & (theirs > 0)] <= theirs[clear & (theirs > 0)] + 1e-9)
        assert np.array_equal((ours <= 0)[clear], (theirs <= 0)[clear])
        assert (ours.min() <= 0) == checker.in_collision(q) or np.abs(theirs).min() <= 1e-6


def per_side(shapes: ShapeSet, names: list[str], ours: np.ndarray) -> dict[tuple[str, str], float]:
    """The smallest bound per pair of sides (links, obstacles, the floor), by sorted names."""
    out: dict[tuple[str, str], float] = {}
    for (i, j), d in zip(shapes.pairs.tolist(), ours, strict=True):
        key = (min(names[i], names[j]), max(names[i], names[j]))
        out[key] = min(out.get(key, math.inf), d)
    return out


def test_pandas_covers_never_pass_what_coal_finds_in_collision(panda: Robot) -> None:
    checker = CoalBackend(panda, samples=SAMPLES)
    shapes, names = named_shape_set(panda, "self", matrix=checker.matrix)
    assert len(names) == len(shapes.kind) and np.sum(shapes.kind == SPHERE) > 9  # meshes by their covers
    refused = free = 0
    for q in panda.sample(400, rng=6):
        ours = distances(q, shapes)
        bounds = per_side(shapes, names, ours)
        sides, theirs = coal_distances(checker, q)
        for (a, b), d in zip(sides, theirs, strict=True):
            key = (min(a, b), max(a, b))
            assert bounds[key] <= max(d, 0.0) + 1e-9, (key, bounds[key], d)
        colliding = checker.in_collision(q)
        assert ours.min() <= 0 or not colliding
        if not colliding:
            free += 1
            refused += ours.min() <= 0
    assert free > 300
    assert refused / free <= 0.1  # the floor: the cover refuses at most 10 % of the free postures


@pytest.fixture
def scene(tmp_path: Path) -> Path:
    mesh = trimesh.creation.box((0.5, 0.1, 0.1))  # a long mesh: several spheres
    mesh.export(tmp_path / "ball.stl")
    items = [
        {"name": "table", "shape": "box", "size": [0.6, 1.0, 0.04], "position": [0.5, 0.0, 0.3]},
        {"name": "ball", "shape": "sphere", "radius": 0.1, "position": [0.3, -0.4, 0.6]},
        {"name": "post", "shape": "cylinder", "radius": 0.05, "length": 1.2, "position": [0.0, 0.5, 0.6],
         "rpy": [0.3, 0.0, 0.0]},
        {"name": "blob", "shape": "mesh", "path": "ball.stl", "position": [-0.4, 0.0, 0.7]},
    ]  # fmt: skip
    path = tmp_path / "scene.json"
    path.write_text(json.dumps({"floor": 0.05, "obstacles": items}))
    return path


def test_obstacles_and_the_floor_are_bounded_below_coals_distances(panda: Robot, scene: Path) -> None:
    obstacles = load_obstacles(scene)
    checker = CoalBackend(panda, "all", obstacles, samples=SAMPLES)
    shapes, names = named_shape_set(panda, "all", obstacles, checker.matrix)
    assert names.count("floor") == 1 and shapes.kind[names.index("floor")] == HALFSPACE
    assert names.count("blob") > 1  # the mesh obstacle by its cover
    world = {"ball", "blob", "floor", "post", "table"}
    collided = 0
    for q in panda.sample(300, rng=7):
        bounds = per_side(shapes, names, distances(q, shapes))
        sides, theirs = coal_distances(checker, q)
        for (a, b), d in zip(sides, theirs, strict=True):
            if a in world or b in world:
                key = (min(a, b), max(a, b))
                assert bounds[key] <= max(d, 0.0) + 1e-9, (key, bounds[key], d)
        if checker.in_collision(q):
            collided += 1
            assert min(bounds.values()) <= 0
    assert collided > 10


def test_obstacles_need_mode_all_and_names_of_their_own(panda: Robot, scene: Path, tmp_path: Path) -> None:
    obstacles = load_obstacles(scene)
    with pytest.raises(InvalidInput):
        shape_set(panda, "self", obstacles)
    clash = tmp_path / "clash.json"
    clash.write_text(json.dumps({"obstacles": [{"name": "panda_link3", "shape": "sphere", "radius": 0.1,
                                                "position": [1.0, 1.0, 1.0]}]}))  # fmt: skip
    with pytest.raises(InvalidInput, match="name of a link"):
        shape_set(panda, "all", load_obstacles(clash))
