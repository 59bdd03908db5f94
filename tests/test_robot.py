"""The FK oracle: Pinocchio against an independent URDF computation (yourdfpy), Jacobians, limits, errors."""

from __future__ import annotations

import io

import numpy as np
import pytest
import yourdfpy

from gbds import (
    FrameNotFound,
    GbdsError,
    JointNotFound,
    NonFiniteError,
    Robot,
    RobotFileError,
    RobotNotFound,
    ShapeError,
    UnsupportedRobot,
    XacroError,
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


def yourdfpy_positions(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """End-effector positions computed by yourdfpy from the same URDF text: no Pinocchio involved."""
    urdf = yourdfpy.URDF.load(
        io.BytesIO(robot.urdf.encode()),
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )
    out = np.empty((len(Q), robot.n_task))
    axes = ["xyz".index(a) for a in robot.task_axes]
    for i, q in enumerate(Q):
        cfg = dict(robot.locked)
        cfg.update(zip(robot.joint_names, q, strict=True))
        urdf.update_cfg({k: v for k, v in cfg.items() if k in urdf.actuated_joint_names})
        out[i] = urdf.get_transform(robot.end_effector, urdf.base_link)[:3, 3][axes]
    return out


@pytest.mark.parametrize("spec", ["coman", "panda", "ur5"])
def test_fk_agrees_with_yourdfpy(spec: str) -> None:
    robot = load_robot(spec)
    Q = robot.sample(1000, np.random.default_rng(7))
    ours = np.array([robot.fk(q) for q in Q])
    theirs = yourdfpy_positions(robot, Q)
    assert np.abs(ours - theirs).max() < 1e-9
    # the positions really vary: a constant FK would also "agree"
    assert ours.std(axis=0).min() > 0.05


def test_fk_batch_equals_fk(coman: Robot) -> None:
    Q = coman.sample(2000, 3)
    assert np.abs(coman.fk_batch(Q) - np.array([coman.fk(q) for q in Q])).max() < 1e-12


def test_fk_batch_continuous_and_planar_base() -> None:
    robot = load_robot(DATA / "branchy.urdf", end_effector="tip_a", planar_base=((-1, 1), (-0.5, 0.5)))
    assert robot.joint_names == ("base_x", "base_y", "shoulder", "wrist")
    assert [j.type for j in robot.joints] == ["prismatic", "prismatic", "revolute", "continuous"]
    Q = robot.sample(500, 1)
    assert np.abs(robot.fk_batch(Q) - np.array([robot.fk(q) for q in Q])).max() < 1e-12
    assert np.abs(robot.fk_batch(Q) - yourdfpy_positions(robot, Q)).max() < 1e-9
    # the base moves the end-effector one for one
    q = robot.home.copy()
    q[0] += 0.3
    assert np.allclose(robot.fk(q) - robot.home_position, [0.3, 0, 0], atol=1e-12)


@pytest.mark.parametrize("spec", ["coman", "panda"])
def test_jacobian_matches_finite_differences(spec: str) -> None:
    robot = load_robot(spec)
    rng = np.random.default_rng(0)
    for q in robot.sample(20, rng):
        J = robot.jacobian(q)
        assert J.shape == (3, robot.n_joints)
        h = 1e-6
        fd = np.empty_like(J)
        for i in range(robot.n_joints):
            dq = np.zeros(robot.n_joints)
            dq[i] = h
            fd[:, i] = (robot.fk(q + dq) - robot.fk(q - dq)) / (2 * h)
        assert np.abs(J - fd).max() < 1e-7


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


def test_sample_and_clip(coman: Robot) -> None:
    Q = coman.sample(10000, 0)
    assert Q.shape == (10000, 9)
    assert (coman.lower <= Q).all() and (coman.upper >= Q).all()
    assert np.allclose(Q.min(axis=0), coman.lower, atol=0.01 * (coman.upper - coman.lower))
    q = coman.clip(coman.upper + 1.0)
    assert np.array_equal(q, coman.upper)
    assert np.array_equal(coman.sample(5, 42), coman.sample(5, 42))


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


def test_bad_arrays(coman: Robot) -> None:
    with pytest.raises(ShapeError, match=r"\(9,\)"):
        coman.fk(np.zeros(8))
    with pytest.raises(NonFiniteError):
        coman.fk(np.full(9, np.nan))
    q = coman.home.copy()
    q[4] = np.inf
    with pytest.raises(NonFiniteError):
        coman.fk(q)
    with pytest.raises(NonFiniteError):
        coman.jacobian(q)
    with pytest.raises(ShapeError):
        coman.fk_batch(np.zeros((3, 8)))
    with pytest.raises(NonFiniteError, match="row 1"):
        coman.fk_batch(np.array([coman.home, q]))
    with pytest.raises(GbdsError):
        load_robot("coman", home=np.zeros(9) + 10)
    with pytest.raises(GbdsError, match="task_axes"):
        load_robot("coman", task_axes="xw")
