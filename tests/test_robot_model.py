"""The FK oracle: Pinocchio and the compiled chain against an independent URDF computation (yourdfpy),
Jacobians, sampling within the limits, and what bad arrays raise; task spaces with orientation: fk, fk_batch,
the Jacobian and the exact chain's rotations."""

from __future__ import annotations

import io

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from gbds import InvalidInput, NonFiniteError, Robot, ShapeError, load_robot
from gbds.robot.exact_chain import exact_poses
from tests.conftest import DATA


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


def test_sample_and_clip(coman: Robot) -> None:
    Q = coman.sample(10000, 0)
    assert Q.shape == (10000, 9)
    assert (coman.lower <= Q).all() and (coman.upper >= Q).all()
    assert np.allclose(Q.min(axis=0), coman.lower, atol=0.01 * (coman.upper - coman.lower))
    q = coman.clip(coman.upper + 1.0)
    assert np.array_equal(q, coman.upper)
    assert np.array_equal(coman.sample(5, 42), coman.sample(5, 42))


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


def test_frames_and_sample_counts(coman: Robot) -> None:
    assert {"hand", "wrist"} <= set(coman.frame_names())  # the end-effectors gbds info --frames lists
    assert coman.sample(0, 0).shape == (0, 9)
    with pytest.raises(InvalidInput, match="number of samples"):
        coman.sample(-1)


def test_bad_input_to_every_method(coman: Robot) -> None:
    # a wrong type, a wrong length, NaN: one ShapeError / NonFiniteError / InvalidInput line each
    for method in (coman.fk, coman.jacobian, coman.to_pinocchio, coman.placement):
        with pytest.raises(ShapeError, match=r"q must be a numeric array of shape \(9,\)"):
            method(["a"] * 9)
        with pytest.raises(ShapeError, match=r"q must .*\(9,\)"):
            method(["a"] * 5)
        with pytest.raises(ShapeError, match=r"shape \(9,\), got \(2, 9\)"):
            method(np.zeros((2, 9)))
        with pytest.raises(NonFiniteError):
            method([0.0] * 8 + [float("nan")])
    with pytest.raises(ShapeError, match=r"got \(8,\)"):
        coman.fk([0] * 8)  # a list of ints: not the fast path
    with pytest.raises(ShapeError, match="numeric array"):
        coman.fk_batch([["a"] * 9])
    with pytest.raises(ShapeError, match=r"\(9,\) or \(N, 9\)"):
        coman.clip(["a"] * 9)
    with pytest.raises(ShapeError, match=r"\(9,\) or \(N, 9\)"):
        coman.clip(np.zeros((2, 2, 9)))
    with pytest.raises(NonFiniteError, match="NaN"):
        coman.clip(np.full(9, np.nan))
    assert np.array_equal(coman.clip(np.full(9, np.inf)), coman.upper)  # inf clips to the limit
    for rng in ("seed", -1, 1.5, True):
        with pytest.raises(InvalidInput, match="rng must be"):
            coman.sample(3, rng)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="number of samples"):
        coman.sample(1.5)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="frame name must be a string"):
        coman.placement(coman.home, 5)  # type: ignore[arg-type]
    assert coman.fk(coman.home.tolist()).tolist() == coman.home_position.tolist()  # lists still work


def test_non_finite_messages_name_the_joints_on_one_line(coman: Robot) -> None:
    q = coman.home.copy()
    q[[3, 5]] = np.nan, np.inf
    for call in (
        coman.fk,
        coman.jacobian,
        lambda v: coman.fk(list(v)),
        lambda v: coman.clip(np.array([coman.home, v])),
    ):
        with pytest.raises(NonFiniteError, match=r"\((row 1, )?joints WaistSag(, RShSag)?\)$") as info:
            call(q)
        assert "\n" not in str(info.value)
    with pytest.raises(NonFiniteError, match="home holds NaN or inf for joints WaistLat$"):
        load_robot("coman", home=[0, 0, np.nan, 0, 0, 0, 0, 0, -1])


@pytest.fixture(scope="module")
def panda_pose() -> Robot:
    return load_robot("panda", task_axes="pose", orientation_scale=0.25)


def test_pose_fk_is_the_scaled_rotation_vector_from_home(panda_pose: Robot) -> None:
    robot = panda_pose
    assert (robot.n_task, robot.orientation_scale, robot.task_space.k) == (6, 0.25, 6)
    R_ref = robot.placement(robot.home).rotation
    assert np.array_equal(robot.task_space.reference, R_ref)
    # x_home: the home position and exactly no rotation
    assert np.array_equal(robot.home_position[:3], robot.placement(robot.home).translation)
    assert np.array_equal(robot.home_position[3:], np.zeros(3))
    for q in robot.sample(50, 4):
        x, placement = robot.fk(q), robot.placement(q)
        assert np.array_equal(x, robot.fk_unchecked(q))
        assert np.array_equal(x, robot.task_space.vector(placement))
        assert np.array_equal(x[:3], placement.translation)
        assert np.abs(x[3:] - 0.25 * pin.log3(placement.rotation @ R_ref.T)).max() < 1e-9


def test_axis_fk_is_the_scaled_tool_axis() -> None:
    robot = load_robot("coman", task_axes="xyz+z")
    assert robot.n_task == 6 and robot.task_space.coordinate_names[3:] == ("ax", "ay", "az")
    for q in robot.sample(20, 5):
        placement = robot.placement(q)
        x = robot.fk(q)
        assert np.array_equal(x[:3], placement.translation)
        assert np.array_equal(x[3:], robot.orientation_scale * placement.rotation[:, 2])


@pytest.mark.parametrize(("spec", "task_axes"), [("panda", "pose"), ("coman", "pose"), ("panda", "xyz+z")])
def test_fk_batch_equals_fk_with_orientation(spec: str, task_axes: str) -> None:
    robot = load_robot(spec, task_axes=task_axes)
    Q = robot.sample(1000, 6)
    X = robot.fk_batch(Q)
    assert X.shape == (1000, 6)
    assert np.abs(X - np.array([robot.fk(q) for q in Q])).max() < 1e-12
    # the orientations really vary
    assert X[:, 3:].std(axis=0).min() > 0.05


@pytest.mark.parametrize(("spec", "task_axes"), [("panda", "pose"), ("coman", "pose"), ("panda", "xyz+y")])
def test_jacobian_with_orientation_matches_finite_differences(spec: str, task_axes: str) -> None:
    robot = load_robot(spec, task_axes=task_axes)
    h = 1e-6
    for q in robot.sample(10, 8):
        J = robot.jacobian(q)
        assert J.shape == (6, robot.n_joints)
        steps = h * np.eye(robot.n_joints)
        fd = np.array([(robot.fk(q + dq) - robot.fk(q - dq)) / (2 * h) for dq in steps]).T
        assert np.abs(J - fd).max() < 1e-7


def test_exact_chain_reproduces_rotations_bit_for_bit(panda_pose: Robot) -> None:
    chain = panda_pose.exact_chain
    assert chain is not None
    Q = panda_pose.home + np.random.default_rng(3).normal(0.0, 2.0, (2000, panda_pose.n_joints))
    P, Rs = np.empty((len(Q), 3)), np.empty((len(Q), 3, 3))
    exact_poses(Q, chain, panda_pose.tip_rotation, P, Rs)
    for q, p, R in zip(Q, P, Rs, strict=True):
        placement = panda_pose.placement(q)
        assert np.array_equal(placement.translation, p) and np.array_equal(placement.rotation, R)


def test_info_describes_the_task_space(panda_pose: Robot, coman: Robot) -> None:
    info = panda_pose.info()
    assert info["task_axes"] == "pose" and info["task_space"] == "pose (pose, s = 0.25 m/rad)"
    assert info["task_coordinates"] == ["x", "y", "z", "ox", "oy", "oz"] and info["orientation_scale"] == 0.25
    assert len(info["home_position"]) == 6
    plain = coman.info()
    assert plain["task_space"] == "xyz" and "orientation_scale" not in plain
