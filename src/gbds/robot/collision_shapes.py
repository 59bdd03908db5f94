"""The robot's collision geometry as convex shapes for compiled distance bounds (issue 26's geometric
backend).

:func:`shape_set` reads the same geometry the coal backend checks (the URDF's ``<collision>`` elements on
the reduced model, :func:`~gbds.robot.geometry.reduced_geometry`) and turns it into a
:class:`~gbds.robot._shape_kernels.ShapeSet`: primitives (sphere, box, cylinder, capsule) as themselves,
each mesh as its conservative sphere cover (:mod:`gbds.robot.sphere_cover`); in mode ``"all"`` the
obstacles likewise (a mesh obstacle by its cover) and the floor as a half-space. The pairs are those of
the collision matrix's checked link pairs (every shape of one link against every shape of the other) and,
in mode ``"all"``, every shape a joint moves against every obstacle and the floor. The kernels that place
the shapes and bound their distances are in :mod:`gbds.robot._shape_kernels`.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput, UnsupportedRobot
from gbds.robot._shape_kernels import (
    BOX,
    CAPSULE,
    CYLINDER,
    HALFSPACE,
    JOINT_PRISMATIC,
    JOINT_REVOLUTE,
    SPHERE,
    WORK,
    ShapeSet,
    body_placements,
    distances,
    pair_distance,
    world_placements,
)
from gbds.robot.chain import CONTINUOUS, PRISMATIC, REVOLUTE, is_prismatic, unaligned_axis
from gbds.robot.collision import checked_scene
from gbds.robot.collision_matrix import DEFAULT_SAMPLES, CollisionMatrix, build_matrix, links_of
from gbds.robot.geometry import reduced_geometry
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacle, Obstacles
from gbds.robot.sphere_cover import DEFAULT_COVER_ERROR, sphere_cover

__all__ = [
    "BOX",
    "CAPSULE",
    "CYLINDER",
    "HALFSPACE",
    "SPHERE",
    "ShapeSet",
    "body_placements",
    "distances",
    "mesh_triangles",
    "named_shape_set",
    "pair_distance",
    "shape_set",
    "world_placements",
]


def _placement(M: pin.SE3) -> FloatArray:
    """A placement as (3, 4): rotation, then translation."""
    return np.hstack([M.rotation, M.translation[:, None]]).astype(np.float64)


def mesh_triangles(geometry: coal.CollisionGeometry) -> tuple[FloatArray, NDArray[np.int64]]:
    """The vertices and triangles of a coal mesh, as coal checks it (its scale applied).

    Args:
        geometry: a ``coal.BVHModelBase`` (a mesh) or ``coal.ConvexBase`` (a convex mesh).

    Returns:
        (vertices (V, 3) [m], triangles (T, 3) int64).
    """
    if isinstance(geometry, coal.ConvexBase):
        import trimesh  # the convex's faces are polygons: its hull's triangles are the same solid

        hull = trimesh.convex.convex_hull(np.asarray(geometry.points(), dtype=np.float64))
        return np.asarray(hull.vertices, dtype=np.float64), np.asarray(hull.faces, dtype=np.int64)
    vertices = np.asarray(geometry.vertices(), dtype=np.float64)
    triangles = np.empty((geometry.num_tris, 3), dtype=np.int64)
    for i in range(geometry.num_tris):
        t = geometry.tri_indices(i)
        triangles[i] = (t[0], t[1], t[2])
    return vertices, triangles


class _Shapes:
    """The shape arrays as they are collected, one row per shape."""

    def __init__(self, error: float) -> None:
        self.error = error
        self.body: list[int] = []
        self.kind: list[int] = []
        self.placement: list[FloatArray] = []
        self.size: list[tuple[float, float, float]] = []
        self.bound: list[float] = []

    def add(self, body: int, kind: int, placement: FloatArray, size: tuple[float, float, float]) -> int:
        """One shape; returns its index."""
        r, h = size[0], size[1]
        bounds = {SPHERE: r, CAPSULE: h + r, BOX: math.hypot(*size), CYLINDER: math.hypot(r, h)}
        self.body.append(body)
        self.kind.append(kind)
        self.placement.append(placement)
        self.size.append(size)
        self.bound.append(bounds.get(kind, math.inf))
        return len(self.kind) - 1

    def add_geometry(
        self, body: int, geometry: coal.CollisionGeometry, placement: FloatArray, name: str
    ) -> list[int]:
        """A coal geometry placed on a body (a mesh as its sphere cover); returns its shapes' indices."""
        if isinstance(geometry, coal.Sphere):
            return [self.add(body, SPHERE, placement, (geometry.radius, 0.0, 0.0))]
        if isinstance(geometry, coal.Capsule):
            return [self.add(body, CAPSULE, placement, (geometry.radius, geometry.halfLength, 0.0))]
        if isinstance(geometry, coal.Box):
            half = np.asarray(geometry.halfSide, dtype=float)
            return [self.add(body, BOX, placement, (half[0], half[1], half[2]))]
        if isinstance(geometry, coal.Cylinder):
            return [self.add(body, CYLINDER, placement, (geometry.radius, geometry.halfLength, 0.0))]
        if isinstance(geometry, coal.BVHModelBase | coal.ConvexBase):
            vertices, triangles = mesh_triangles(geometry)
            try:
                centres, radii = sphere_cover(vertices, triangles, self.error)
            except UnsupportedRobot as exc:
                raise UnsupportedRobot(f"{name}: {exc}") from None
            out = []
            for centre, radius in zip(centres, radii, strict=True):
                at = placement.copy()
                at[:, 3] = placement[:, :3] @ centre + placement[:, 3]
                out.append(self.add(body, SPHERE, at, (float(radius), 0.0, 0.0)))
            return out
        raise UnsupportedRobot(f"{name}: a {type(geometry).__name__} has no shape in the geometric backend")

    def arrays(
        self,
        kinematics: tuple[NDArray[np.int64], NDArray[np.int64], FloatArray, NDArray[np.int64], FloatArray],
        pairs: list[tuple[int, int]],
    ) -> ShapeSet:
        """The shape set of these shapes, the bodies' kinematics and the pairs."""
        body = np.array(self.body, dtype=np.int64)
        pair_array = np.array(pairs, dtype=np.int64).reshape(len(pairs), 2)
        return ShapeSet(
            *kinematics,
            body,
            np.array(self.kind, dtype=np.int64),
            np.array(self.placement, dtype=np.float64).reshape(len(body), 3, 4),
            np.array(self.size, dtype=np.float64).reshape(len(body), 3),
            np.array(self.bound, dtype=np.float64),
            pair_array,
            body[pair_array] if len(pairs) else np.zeros((0, 2), dtype=np.int64),
            np.empty(WORK),
        )


def _kinematics(
    model: pin.Model, joints: list[int]
) -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray, NDArray[np.int64], FloatArray]:
    """The tree kinematics of the bodies (the model's joints ``joints``, sorted, with their ancestors)."""
    index = {j: b for b, j in enumerate(joints)}
    parent = np.array([index.get(int(model.parents[j]), -1) for j in joints], dtype=np.int64)
    kind = np.empty(len(joints), dtype=np.int64)
    axis = np.empty((len(joints), 3))
    for b, j in enumerate(joints):
        short = model.joints[j].shortname()
        kind[b] = JOINT_PRISMATIC if is_prismatic(short) else JOINT_REVOLUTE
        a = np.array(
            REVOLUTE.get(short) or PRISMATIC.get(short) or CONTINUOUS.get(short) or unaligned_axis(model, j)
        )
        axis[b] = a / np.linalg.norm(a)
    q_index = np.array([j - 1 for j in joints], dtype=np.int64)  # gbds' q holds joint j at j - 1
    placement = np.array([_placement(model.jointPlacements[j]) for j in joints]).reshape(len(joints), 3, 4)
    return parent, kind, axis, q_index, placement


def _obstacle_shapes(shapes: _Shapes, obstacle: Obstacle) -> list[int]:
    """An obstacle in the world as shapes (a mesh as its sphere cover)."""
    placement = _placement(obstacle.placement())
    dims = obstacle.dimensions
    if obstacle.shape == "box":
        return [shapes.add(-1, BOX, placement, (dims[0] / 2, dims[1] / 2, dims[2] / 2))]
    if obstacle.shape == "sphere":
        return [shapes.add(-1, SPHERE, placement, (dims[0], 0.0, 0.0))]
    if obstacle.shape == "cylinder":
        return [shapes.add(-1, CYLINDER, placement, (dims[0], dims[1] / 2, 0.0))]
    return shapes.add_geometry(-1, obstacle.geometry(), placement, obstacle.name)


def _scene_shapes(shapes: _Shapes, scene: Obstacles, names: list[str]) -> list[int]:
    """The obstacles and the floor (a half-space) as world shapes; their names appended to ``names``."""
    world: list[int] = []
    for o in scene.items:
        added = _obstacle_shapes(shapes, o)
        world += added
        names += [o.name] * len(added)
    if scene.floor is not None:
        floor = np.hstack([np.eye(3), [[0.0], [0.0], [scene.floor]]])
        world.append(shapes.add(-1, HALFSPACE, floor, (0.0, 0.0, 0.0)))
        names.append("floor")
    return world


def _enabled_pairs(matrix: CollisionMatrix, links: dict[str, int]) -> list[tuple[str, str]]:
    """The matrix's checked link pairs, each of two links of the robot's collision geometry."""
    enabled = matrix.enabled()
    for a, b in enabled:
        if a not in links or b not in links:
            missing = a if a not in links else b
            raise InvalidInput(
                f"the collision matrix checks the link {missing!r}, which has no collision geometry"
            )
    return enabled


def shape_set(
    robot: Robot,
    mode: str = "self",
    obstacles: Obstacles | None = None,
    matrix: CollisionMatrix | None = None,
    cover_error: float = DEFAULT_COVER_ERROR,
) -> ShapeSet:
    """The robot's collision geometry (and the scene's, in mode ``"all"``) as a shape set
    (:func:`named_shape_set`'s, without the names).

    Args:
        robot: the robot.
        mode: ``"self"`` or ``"all"``.
        obstacles: the obstacles and the floor, for mode ``"all"``.
        matrix: the collision matrix (None: built as the coal backend builds it).
        cover_error: the sphere cover's target reach beyond a mesh [m].

    Returns:
        The shape set.
    """
    return named_shape_set(robot, mode, obstacles, matrix, cover_error)[0]


def named_shape_set(
    robot: Robot,
    mode: str = "self",
    obstacles: Obstacles | None = None,
    matrix: CollisionMatrix | None = None,
    cover_error: float = DEFAULT_COVER_ERROR,
    loaded: tuple[pin.Model, pin.GeometryModel] | None = None,
) -> tuple[ShapeSet, list[str]]:
    """The robot's collision geometry (and the scene's, in mode ``"all"``) as a shape set, and the name of
    each shape's side: its link, its obstacle, or ``"floor"`` (for messages naming colliding pairs).

    Args:
        robot: the robot; its URDF's ``<collision>`` elements are the geometry.
        mode: ``"self"`` or ``"all"`` (also the obstacles and the floor).
        obstacles: the obstacles and the floor, for mode ``"all"``.
        matrix: the collision matrix whose checked link pairs are paired (None: built as the coal backend
            builds it, :data:`~gbds.robot.collision_matrix.DEFAULT_SAMPLES` postures, seed 0).
        cover_error: the sphere cover's target reach beyond a mesh [m]
            (:func:`~gbds.robot.sphere_cover.fit_cover`).
        loaded: the robot's collision geometry as :func:`~gbds.robot.geometry.reduced_geometry` builds
            it, for a caller that has built it already (None: built here).

    Returns:
        (shapes, names): the shape set and each shape's name (S,).

    Raises:
        InvalidInput: an unknown mode, obstacles in mode ``"self"``, an obstacle named like a link, or a
            matrix that checks a link without collision geometry.
        UnsupportedRobot: a geometry of a kind the backend has no shape for.
    """
    scene = checked_scene(mode, obstacles)
    model, geometry = loaded or reduced_geometry(robot, pin.GeometryType.COLLISION)
    if matrix is None:
        matrix = build_matrix(robot, model, geometry, DEFAULT_SAMPLES, 0)
    links = links_of(model, geometry)
    joints: set[int] = set()
    for g in geometry.geometryObjects:
        j = int(g.parentJoint)
        while j > 0:
            joints.add(j)
            j = int(model.parents[j])
    ordered = sorted(joints)  # Pinocchio numbers parents before children
    body_of = {j: b for b, j in enumerate(ordered)}
    shapes = _Shapes(cover_error)
    of_link: dict[str, list[int]] = {}
    names: list[str] = []
    for g in geometry.geometryObjects:
        link = model.frames[g.parentFrame].name
        added = shapes.add_geometry(
            body_of.get(int(g.parentJoint), -1), g.geometry, _placement(g.placement), g.name
        )
        of_link.setdefault(link, []).extend(added)
        names += [link] * len(added)
    # each two bodies' pairs in one orientation, the higher body first (a world shape, body -1, second):
    # the advancement then takes them as one group
    pairs = [
        (i, j) if shapes.body[i] >= shapes.body[j] else (j, i)
        for a, b in _enabled_pairs(matrix, links)
        for i in of_link[a]
        for j in of_link[b]
    ]
    if mode == "all":
        taken = sorted({o.name for o in scene.items} & set(links))
        if taken:
            raise InvalidInput(f"obstacle {taken[0]!r} has the name of a link of {robot.name}")
        world = _scene_shapes(shapes, scene, names)
        moving = [s for s, b in enumerate(shapes.body) if b >= 0]
        pairs += [(i, j) for i in moving for j in world]
    arrays = shapes.arrays(_kinematics(model, ordered), pairs)
    return arrays, names
