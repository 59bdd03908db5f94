"""The FK oracle: Pinocchio and the compiled chain against an independent URDF computation (yourdfpy),
Jacobians, sampling within the limits, and what bad arrays raise."""

from __future__ import annotations

import io

import numpy as np
import pytest
import yourdfpy

from gbds import InvalidInput, NonFiniteError, Robot, ShapeError, load_robot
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
