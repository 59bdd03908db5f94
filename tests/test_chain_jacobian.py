"""The compiled chain's Jacobian (gbds.robot.chain.chain_jacobians) against Pinocchio's."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gbds import Robot, load_robot
from gbds.robot.chain import chain_jacobians, chain_positions
from tests.conftest import DATA


def robot_for(name: str) -> Robot:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # planar20's straight home posture is singular
        if name == "branchy":  # a continuous joint and a planar base (prismatic joints)
            return load_robot(DATA / "branchy.urdf", end_effector="tip_a", planar_base=((-1, 1), (-0.5, 0.5)))
        if name == "planar20":
            return load_robot(DATA / "planar20.urdf", task_axes="xy")
        return load_robot(name)


@pytest.mark.parametrize("name", ["coman", "panda", "branchy", "planar20"])
def test_chain_jacobian_equals_pinocchio(name: str) -> None:
    robot = robot_for(name)
    Q = np.ascontiguousarray(robot.sample(100, 7))
    pos = np.empty((len(Q), 3))
    jac = np.empty((len(Q), 3, robot.n_joints))
    chain_jacobians(Q, robot.chain, pos, jac)
    axes = ["xyz".index(a) for a in robot.task_axes]
    worst = max(np.abs(jac[i][axes] - robot.jacobian(q)).max() for i, q in enumerate(Q))
    assert worst < 1e-10
    # the position is the chain's own, bit for bit (fk_batch's)
    out = np.empty((len(Q), 3))
    chain_positions(Q, robot.chain, out)
    assert np.array_equal(pos, out)
    assert np.array_equal(pos[:, axes], robot.fk_batch(Q))


def test_continuous_joint_column_is_the_angle_derivative() -> None:
    robot = robot_for("branchy")
    assert robot.joints[-1].type == "continuous"
    q = robot.sample(1, 3)
    pos = np.empty((1, 3))
    jac = np.empty((1, 3, robot.n_joints))
    chain_jacobians(q, robot.chain, pos, jac)
    h = 1e-6
    dq = np.zeros(robot.n_joints)
    dq[-1] = h
    numeric = (robot.fk(q[0] + dq) - robot.fk(q[0] - dq)) / (2 * h)
    assert np.abs(jac[0][:, -1] - numeric).max() < 1e-8
    assert np.abs(jac[0][:, -1]).max() > 1e-3  # the joint moves the tip


def test_chain_property_is_what_fk_batch_walks(coman: Robot) -> None:
    cols, kinds, G, P, tip = coman.chain
    assert cols.dtype == np.int64 and kinds.dtype == np.int64
    assert G.shape == (len(cols), 9, 3) and P.shape == (len(cols), 3) and tip.shape == (3,)
    Q = coman.sample(10, 1)
    out = np.empty((10, 3))
    chain_positions(Q, coman.chain, out)
    assert np.array_equal(out, coman.fk_batch(Q))
