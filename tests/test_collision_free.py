"""Learned IK within the collision-free set (gbds.ik.collision_free): the two-link arm and a wall."""

from __future__ import annotations

import numpy as np
import pytest

from gbds.exceptions import InvalidInput
from gbds.ik.solver import LearnedIK
from gbds.runs.config import RunConfig
from gbds.runs.run import explore
from tests.conftest import DATA


@pytest.fixture(scope="module")
def ik(tmp_path_factory: pytest.TempPathFactory) -> LearnedIK:
    out = tmp_path_factory.mktemp("arm") / "run"
    config = RunConfig(
        robot={"spec": str(DATA / "two_link_arm.urdf"), "task_axes": "xy", "home": [0.0, 0.0]},
        samples=3000,
        collisions="all",
        obstacles=str(DATA / "obstacles_wall.json"),
        eval_targets=[],
    )
    explore(config, out=out)
    return LearnedIK.from_run(out)


def test_answers_stay_free_and_stop_at_the_wall(ik: LearnedIK) -> None:
    """Targets beyond the wall's face (y = 0.6 m; the ball's centre stops at y = 0.55 m) end before it;
    targets in front of it are reached."""
    assert ik.checker is not None
    X = np.array([[0.6, 0.2], [0.9, -0.3], [0.5, 0.8], [0.0, 0.95]])
    for refine in ("none", "jacobian"):
        sol = ik.solve(X, refine=refine)
        assert sol.collision_free.all()
        assert np.all(sol.position[:, 1] <= 0.55 + 1e-3)
    sol = ik.solve(X, refine="jacobian")
    assert sol.reached[:2].all() and not sol.reached[2:].any()
    # the same map and refinement without the checks go through the wall
    free_of_checks = LearnedIK(ik.robot, ik.learner, ik.region).solve(X, refine="jacobian")
    assert free_of_checks.collision_free is None and free_of_checks.reached[2:].all()
    assert ik.checker.in_collision_batch(free_of_checks.q[2:]).all()


def test_feedback_is_refused_with_collision_checks(ik: LearnedIK) -> None:
    with pytest.raises(InvalidInput, match="feedback' does not check its probes"):
        ik.solve(np.array([0.6, 0.2]), refine="feedback")
    assert ik.solve(np.array([0.6, 0.2]), refine="jacobian").collision_free is True
