"""The robot's geometry for meshcat: URDF meshes resolved, a stick figure for a URDF without visuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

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
