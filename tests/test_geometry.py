"""The robot's geometry for meshcat: URDF meshes resolved, a stick figure for a URDF without visuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import trimesh

from gbds import load_robot
from gbds.viewer.geometry import RobotGeometry
from tests.conftest import DATA


@pytest.mark.parametrize(("spec", "ext"), [("panda", ".dae"), ("so100", ".stl")])
def test_example_robot_data_meshes_resolve(spec: str, ext: str) -> None:
    robot = load_robot(spec)
    geometry = RobotGeometry(robot)
    objects = list(geometry.visual_model.geometryObjects)
    assert objects and all(Path(o.meshPath).is_file() and o.meshPath.endswith(ext) for o in objects)
    # the geometry follows the learned joints: the links move with q
    q0, q1 = robot.to_pinocchio(robot.home), robot.to_pinocchio(robot.sample(1, 0)[0])
    moved = [
        np.linalg.norm(np.subtract(a[0], b[0]))
        for a, b in zip(geometry.poses(q0), geometry.poses(q1), strict=True)
    ]
    assert max(moved) > 0.01


def test_stick_figure_for_a_urdf_without_visuals() -> None:
    robot = load_robot(DATA / "branchy.urdf", end_effector="tip_a", planar_base=((-1, 1), (-0.5, 0.5)))
    geometry = RobotGeometry(robot)
    names = [o.name for o in geometry.visual_model.geometryObjects]
    assert "end_effector" in names and sum(n.startswith("joint_") for n in names) == robot.n_joints
    q = robot.sample(1, 2)[0]
    tip = geometry.poses(robot.to_pinocchio(q))[names.index("end_effector")][0]
    np.testing.assert_allclose(tip, robot.fk(q), atol=1e-9)


def test_bounds_hold_every_mesh_vertex() -> None:
    """The box of the first view holds the robot's visuals, vertex by vertex, at any configuration."""
    robot = load_robot("so100", home=np.zeros(6))
    geometry = RobotGeometry(robot)
    q_pin = robot.to_pinocchio(robot.sample(1, 4)[0])
    lo, hi = geometry.bounds(q_pin)
    world = []
    poses = geometry.poses(q_pin)
    for obj, (position, (x, y, z, w)) in zip(geometry.visual_model.geometryObjects, poses, strict=True):
        mesh = trimesh.load(obj.meshPath, force="mesh")
        assert isinstance(mesh, trimesh.Trimesh)
        vertices = mesh.vertices * obj.meshScale
        world.append(vertices @ pin.Quaternion(w, x, y, z).toRotationMatrix().T + position)
    every = np.vstack(world)
    # the box holds every vertex, and not much more (each object's box turned with it)
    assert (every >= lo - 1e-9).all() and (every <= hi + 1e-9).all()
    assert (hi - lo <= 1.2 * np.ptp(every, axis=0) + 0.01).all()


def test_bounds_of_a_stick_figure_hold_its_end_effector() -> None:
    robot = load_robot(DATA / "branchy.urdf", end_effector="tip_a", planar_base=((-1, 1), (-0.5, 0.5)))
    q = robot.sample(1, 5)[0]
    lo, hi = RobotGeometry(robot).bounds(robot.to_pinocchio(q))
    tip = robot.fk(q)
    assert (tip > lo).all() and (tip < hi).all()  # inside, with the end-effector's sphere around it
