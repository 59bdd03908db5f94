"""Loading robots: the COMAN chain against the paper's table, home postures, chosen and locked joints,
default end-effectors, and what bad names, files, robots and arguments raise."""

from __future__ import annotations

import numpy as np
import pytest

from gbds import (
    FrameNotFound,
    GbdsError,
    InvalidInput,
    JointNotFound,
    Robot,
    RobotFileError,
    RobotNotFound,
    UnsupportedRobot,
    XacroError,
    add_planar_base,
    load_robot,
)
from tests.conftest import DATA

# The paper's chain (notes/algorithms.md): joint, origin xyz [m], axis, lower, upper [rad or m].
COMAN_TABLE = [
    ("base_x", None, (1, 0, 0), -1.5, 1.5),
    ("base_y", (0, 0, 0.52), (0, 1, 0), -1.5, 1.5),
    ("WaistLat", (0.020281504, 0, 0.11912053), (0.93969262078, 0, 0.34202014332), -0.5236, 0.5235),
    ("WaistSag", (0, 0, 0), (0, 1, 0), -0.3491, 0.8727),
    ("WaistYaw", (0, 0, 0.04749999), (0, 0, 1), -1.3963, 1.3962),
    ("RShSag", (-0.014976504, -0.0825, 0.15770847), (0, 1, 0), -3.4034, 1.6581),
    ("RShLat", (0, -0.0733, 0), (1, 0, 0), -2.094, 0.31415),
    ("RShYaw", (0, 0, -0.04480847), (0, 0, 1), -1.5708, 1.5708),
    ("RElbj", (0.015, 0, -0.13519153), (0, 1, 0), -2.3562, 0.0),
]


def test_coman_chain_matches_the_paper_table(coman: Robot) -> None:
    assert coman.joint_names == tuple(row[0] for row in COMAN_TABLE)
    assert coman.end_effector == "hand"
    for j, (name, origin, axis, lower, upper) in enumerate(COMAN_TABLE, start=1):
        assert coman.model.names[j] == name
        jm = coman.model.joints[j]
        short = jm.shortname()
        got_axis = (
            np.asarray(jm.extract().axis) if "Unaligned" in short else np.eye(3)["XYZ".index(short[-1])]
        )
        assert np.allclose(got_axis, axis, atol=1e-10), name
        if origin is not None:
            assert np.allclose(coman.model.jointPlacements[j].translation, origin, atol=1e-9), name
        assert coman.lower[j - 1] == pytest.approx(lower)
        assert coman.upper[j - 1] == pytest.approx(upper)
    assert coman.locked == {"RForearmPlate": 0.0, "RWrj1": 0.0, "RWrj2": 0.0}


def test_coman_home_and_hand_positions(coman: Robot) -> None:
    home = [0, 0, 0, 0, 0, 0.7047622086892001, -0.5677635252336075, 0.2890564140758947, -1.6532190021255193]
    assert np.allclose(coman.home, home)
    # algorithms.md: with the Waist at the origin the hand is at (0.087, -0.182, 0.007) at home and
    # (0.0053, -0.1558, -0.1204) at q = 0; our Waist stands 0.52 m above the floor.
    assert np.allclose(coman.home_position, [0.0874, -0.1816, 0.0065 + 0.52], atol=1e-3)
    assert np.allclose(coman.fk(np.zeros(9)), [0.0053, -0.1558, -0.1204 + 0.52], atol=1e-4)
    wrist = load_robot("coman", end_effector="wrist")
    assert np.linalg.norm(wrist.fk(coman.home) - coman.home_position) == pytest.approx(0.07, abs=1e-9)


def test_joint_selection_locks_the_rest(coman: Robot) -> None:
    arm = load_robot("coman", joints=["RShSag", "RShLat", "RShYaw", "RElbj"], locked={"base_x": 0.2})
    assert arm.joint_names == ("RShSag", "RShLat", "RShYaw", "RElbj")
    assert arm.locked["base_x"] == 0.2
    assert np.allclose(arm.home_position, coman.home_position + [0.2, 0, 0])
    planar = load_robot("coman", task_axes="xy")
    assert planar.fk(planar.home).shape == (2,)
    assert planar.jacobian(planar.home).shape == (2, 9)


def test_default_end_effectors() -> None:
    assert load_robot("panda").end_effector == "panda_hand_tcp"  # from its SRDF
    assert load_robot("panda").n_joints == 7  # the fingers do not move the hand frame
    assert load_robot(DATA / "planar20.urdf").end_effector == "tip"


def test_bad_names_list_valid_ones(coman: Robot) -> None:
    with pytest.raises(FrameNotFound, match="closest: hand"):
        load_robot("coman", end_effector="hnd")
    with pytest.raises(JointNotFound, match="RElbj"):
        load_robot("coman", joints=["RElbow", "RShSag"])
    with pytest.raises(RobotNotFound, match="unknown robot 'pandaa'.*panda"):
        load_robot("pandaa")


def test_bad_files() -> None:
    with pytest.raises(RobotFileError, match="not found"):
        load_robot(DATA / "missing.urdf")
    with pytest.raises(RobotFileError, match="malformed URDF"):
        load_robot(DATA / "malformed.urdf")
    with pytest.raises(XacroError, match="undefined_property"):
        load_robot(DATA / "broken.urdf.xacro")


def test_unsupported_robots_are_refused() -> None:
    with pytest.raises(UnsupportedRobot, match="several chains.*tip_a"):
        load_robot(DATA / "branchy.urdf")
    with pytest.raises(UnsupportedRobot, match="mimic"):
        load_robot(DATA / "branchy.urdf", end_effector="tip_b")


def test_bad_load_arguments() -> None:
    with pytest.raises(GbdsError):
        load_robot("coman", home=np.zeros(9) + 10)
    with pytest.raises(GbdsError, match="task_axes"):
        load_robot("coman", task_axes="xw")


def test_add_planar_base() -> None:
    urdf = (DATA / "planar20.urdf").read_text()
    based = add_planar_base(urdf, (-1.0, 1.0), (-0.5, 0.5), height=0.2)
    robot = load_robot(DATA / "planar20.urdf", planar_base=((-1.0, 1.0), (-0.5, 0.5)))
    assert robot.joint_names[:2] == ("base_x", "base_y")
    assert (robot.lower[:2] == [-1.0, -0.5]).all() and (robot.upper[:2] == [1.0, 0.5]).all()
    with pytest.raises(UnsupportedRobot, match="base_x"):
        add_planar_base(based)
    with pytest.raises(InvalidInput, match="lower < upper"):
        add_planar_base(urdf, (1.0, -1.0))
