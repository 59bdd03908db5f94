"""The obstacles of a scene (:mod:`gbds.robot.obstacles`) and its floor, drawn in meshcat where the
collision checks see them: boxes, spheres, cylinders and meshes at their placements in the world, the
floor as a thin square slab at its height, under ``obstacles/<name>`` (each a node of meshcat's scene
tree, which shows and hides it)."""

from __future__ import annotations

import numpy as np

from gbds.exceptions import ViewerError
from gbds.robot.obstacles import Obstacle, Obstacles
from gbds.viewer._meshcat import meshcat, mg, mtf

__all__ = ["FLOOR_SIZE", "OBSTACLES", "OBSTACLE_COLOR", "draw_obstacles"]

#: The scene path of the obstacles, under meshcat's root.
OBSTACLES = "obstacles"
#: Their colour 0xRRGGBB (drawn translucent, so that the robot stays visible behind them).
OBSTACLE_COLOR = 0x8C564B
#: The edge of the drawn floor [m] and its thickness: the floor itself is unbounded.
FLOOR_SIZE, _FLOOR_THICKNESS = 4.0, 0.002


def _geometry(obstacle: Obstacle) -> tuple[mg.Geometry, np.ndarray]:
    """meshcat's geometry of an obstacle, and the transform (4, 4) from its frame to the drawn one."""
    fix = np.eye(4)
    if obstacle.shape == "box":
        return mg.Box(list(obstacle.dimensions)), fix
    if obstacle.shape == "sphere":
        return mg.Sphere(obstacle.dimensions[0]), fix
    if obstacle.shape == "cylinder":
        radius, length = obstacle.dimensions
        # coal's cylinders run along z, meshcat's along y
        return mg.Cylinder(length, radius), mtf.rotation_matrix(np.pi / 2, [1.0, 0.0, 0.0])
    loaders = {".obj": mg.ObjMeshGeometry, ".stl": mg.StlMeshGeometry, ".dae": mg.DaeMeshGeometry}
    path = obstacle.mesh
    if path is None or path.suffix.lower() not in loaders:
        raise ViewerError(f"obstacle {obstacle.name!r}: meshcat draws .obj, .stl and .dae meshes, not {path}")
    return loaders[path.suffix.lower()].from_file(str(path)), np.diag([*obstacle.dimensions, 1.0])


def draw_obstacles(vis: meshcat.Visualizer, obstacles: Obstacles) -> None:
    """Draw every obstacle and the floor.

    Args:
        vis: the scene's root.
        obstacles: the obstacles and the floor (:func:`gbds.robot.obstacles.load_obstacles`).

    Returns:
        Nothing: the scene holds them under ``obstacles``.

    Raises:
        ViewerError: a mesh of a format meshcat cannot draw.
    """
    material = mg.MeshLambertMaterial(color=OBSTACLE_COLOR, opacity=0.5, transparent=True)
    for obstacle in obstacles.items:
        geometry, fix = _geometry(obstacle)
        node = vis[f"{OBSTACLES}/{obstacle.name}"]
        node.set_object(geometry, material)
        node.set_transform(obstacle.placement().homogeneous @ fix)
    if obstacles.floor is not None:
        node = vis[f"{OBSTACLES}/floor"]
        node.set_object(mg.Box([FLOOR_SIZE, FLOOR_SIZE, _FLOOR_THICKNESS]), material)
        node.set_transform(mtf.translation_matrix([0.0, 0.0, obstacles.floor - _FLOOR_THICKNESS / 2]))
