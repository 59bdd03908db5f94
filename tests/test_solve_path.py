"""The compiled single-target solve, warm starts and paths of :class:`gbds.ik.solver.LearnedIK`, on panda's
learned inverse trained on FK samples near home (``tests/pose_ik.py``), position and pose."""

from __future__ import annotations

import numpy as np
import pytest

from gbds.exceptions import InvalidInput, ShapeError
from gbds.ik._solve_kernel import NEIGHBOURS
from gbds.ik.solution import STARTS
from gbds.ik.solver import DEFAULT_BUDGET, DEFAULT_STEPS, LearnedIK
from tests.pose_ik import near_home, pose_ik


@pytest.fixture(scope="module", params=["xyz", "pose"])
def ik(request: pytest.FixtureRequest) -> LearnedIK:
    return pose_ik(request.param)


@pytest.fixture(scope="module")
def targets(ik: LearnedIK) -> np.ndarray:
    """Targets near home (in the map's data) and over the whole joint space (where the map extrapolates
    and home is often the start kept)."""
    near = ik.robot.fk_batch(near_home(ik.robot, 40, 7))
    far = ik.robot.fk_batch(ik.robot.sample(40, 3))
    return np.concatenate([near, far])


def line(ik: LearnedIK, points: int) -> np.ndarray:
    """A straight line of task vectors 1 mm apart in position from a target near home."""
    start = ik.robot.fk_batch(near_home(ik.robot, 1, 11))[0]
    step = np.zeros_like(start)
    step[:3] = np.array([1.0, -1.0, 0.5]) / np.linalg.norm([1.0, -1.0, 0.5]) * 1e-3
    return start + np.arange(points)[:, None] * step


def test_one_target_is_the_batch_paths_answer(ik: LearnedIK, targets: np.ndarray) -> None:
    batch = ik.solve(targets, refine="jacobian", max_steps=4, restarts=0)
    assert set(batch.start) <= {"map", "home", "neighbour"}
    assert "home" in set(batch.start)  # 4 steps leave far targets to the retry from home
    for i, x in enumerate(targets):
        one = ik.solve(x, refine="jacobian", max_steps=4, restarts=0)
        assert np.array_equal(one.q, batch.q[i])  # the same kernels, bit for bit
        assert (one.steps, one.start, one.explored, one.reached) == (
            batch.steps[i],
            batch.start[i],
            batch.explored[i],
            batch.reached[i],
        )
        # the compiled path's errors come from the compiled chain, Pinocchio's to 1e-12 m
        assert one.error == pytest.approx(batch.error[i], abs=1e-9)
        if batch.angle_error is not None:
            assert one.angle_error == pytest.approx(batch.angle_error[i], abs=1e-9)
        np.testing.assert_allclose(one.position, batch.position[i], atol=1e-12)


def test_one_target_without_refinement_is_the_maps_answer(ik: LearnedIK, targets: np.ndarray) -> None:
    batch = ik.solve(targets)
    for i in (0, 45):
        one = ik.solve(targets[i])
        assert np.array_equal(one.q, batch.q[i])
        assert (one.steps, one.start) == (0, "map")


def test_explored_flag_of_one_target_is_the_regions(ik: LearnedIK, targets: np.ndarray) -> None:
    outside = targets[0].copy()
    outside[:3] += 5.0
    beyond_keys = targets[0].copy()
    beyond_keys[:3] = 1e9  # beyond the voxel keys' range
    for x in (*targets[:10], outside, beyond_keys):
        assert ik.solve(x).explored == ik.explored(x)
    assert ik.solve(targets[0]).explored and not ik.solve(outside).explored


def test_warm_start_at_the_answer_takes_no_step(ik: LearnedIK, targets: np.ndarray) -> None:
    cold = ik.solve(targets[3], refine="jacobian")
    warm = ik.solve(targets[3], refine="jacobian", q0=cold.q)
    assert warm.start == "warm" and warm.steps == 0 and warm.reached
    assert np.array_equal(warm.q, cold.q)


def test_a_failed_warm_start_falls_back_to_the_map(ik: LearnedIK, targets: np.ndarray) -> None:
    x = targets[0]
    cold = ik.solve(x, refine="jacobian", max_steps=3)
    assert cold.reached and cold.start == "map"
    far = ik.robot.clip(ik.robot.lower + 1e-3)  # a corner of the joint space: 3 steps do not get there
    warm = ik.solve(x, refine="jacobian", max_steps=3, q0=far)
    assert warm.reached and warm.start == "map"
    assert np.array_equal(warm.q, cold.q)
    assert warm.steps == 2 * 3 + cold.steps  # the warm start's two tries (boxed, free) are counted too


def test_warm_starts_per_target(ik: LearnedIK, targets: np.ndarray) -> None:
    cold = ik.solve(targets[:5], refine="jacobian")
    warm = ik.solve(targets[:5], refine="jacobian", q0=cold.q)
    assert list(warm.start) == ["warm"] * 5 and not warm.steps.any()
    with pytest.raises(ShapeError, match="one posture per target: 4 rows for 5 targets"):
        ik.solve(targets[:5], refine="jacobian", q0=cold.q[:4])
    with pytest.raises(InvalidInput, match="needs refine 'jacobian'"):
        ik.solve(targets[0], q0=cold.q[0])


def test_a_path_moves_less_than_each_point_solved_cold(ik: LearnedIK) -> None:
    X = line(ik, 60)
    path = ik.solve_path(X)
    cold = ik.solve(X, refine="jacobian")
    assert path.reached.all() and cold.reached.all()
    assert path.start[0] == "map" and set(path.start[1:]) == {"warm"}
    moved = np.abs(np.diff(path.q, axis=0)).sum()
    assert moved < np.abs(np.diff(cold.q, axis=0)).sum()
    # from a given posture: the first point is refined from it
    start = ik.solve_path(X[:3], q0=path.q[0])
    assert list(start.start) == ["warm"] * 3 and np.array_equal(start.q[0], path.q[0])


def test_starts_name_every_start() -> None:
    assert STARTS == ("map", "warm", "home", "random", "neighbour")


def test_restarts_reach_what_the_map_and_home_do_not(ik: LearnedIK, targets: np.ndarray) -> None:
    cold = ik.solve(targets, refine="jacobian", max_steps=4, restarts=0)
    again = ik.solve(targets, refine="jacobian", max_steps=4, restarts=10)
    assert again.reached.sum() > cold.reached.sum()
    kept = cold.reached
    assert np.array_equal(again.q[kept], cold.q[kept])  # restarts only where the others failed
    assert "random" in set(again.start[~kept]) and set(again.start[kept]) <= {"map", "home", "neighbour"}
    # the same postures for every target: one target alone gets its row of the batch
    i = int(np.flatnonzero(again.start == "random")[0])
    assert np.array_equal(ik.solve(targets[i], refine="jacobian", max_steps=4, restarts=10).q, again.q[i])
    with pytest.raises(InvalidInput, match="restarts need refine 'jacobian'"):
        ik.solve(targets, restarts=3)


def test_the_defaults_restart_within_the_budget(ik: LearnedIK, targets: np.ndarray) -> None:
    alone = ik.solve(targets, refine="jacobian", max_steps=4, restarts=0)
    default = ik.solve(targets, refine="jacobian", max_steps=4)  # DEFAULT_RESTARTS, DEFAULT_BUDGET
    assert default.reached.sum() > alone.reached.sum()
    assert (default.steps <= DEFAULT_BUDGET).all()
    # the neighbouring prototypes' answers come after home, before the random postures: a target near
    # the map's data that nothing reaches took a step from each (fewer where fewer lie in its cells)
    near = ik.solve(targets[:40], refine="jacobian", max_steps=1, restarts=0)
    assert max(near.steps[~near.reached]) == 2 + NEIGHBOURS - 1
    tight = ik.solve(targets, refine="jacobian", max_steps=4, budget=10)
    assert (tight.steps <= 10).all() and tight.reached.sum() < default.reached.sum()
    start = ik.solve(targets[:5], refine="jacobian", budget=0)  # no step: the map's answer clipped
    assert not start.steps.any() and set(start.start) == {"map"}
    with pytest.raises(InvalidInput, match="budget"):
        ik.solve(targets[0], refine="jacobian", budget=-1)


def test_out_of_reach_spends_the_budget_and_keeps_the_closest(ik: LearnedIK) -> None:
    far = ik.robot.fk(ik.robot.home)
    far[:3] *= 10.0  # about 5 m away: out of reach
    first = ik.solve(far, refine="jacobian", restarts=0, budget=DEFAULT_STEPS["jacobian"])
    every = ik.solve(far, refine="jacobian", budget=1000)
    assert not first.reached and not every.reached
    assert first.steps == DEFAULT_STEPS["jacobian"] and every.steps == 1000
    assert every.error <= first.error  # the closest of every start tried is kept


def test_a_warm_start_keeps_its_branch_where_nothing_reaches(ik: LearnedIK, targets: np.ndarray) -> None:
    far = targets[0].copy()
    far[:3] *= 10.0
    cold = ik.solve(far, refine="jacobian", budget=500)
    q0 = ik.robot.clip(cold.q + 0.3)
    warm = ik.solve(far, refine="jacobian", budget=500, q0=q0)
    assert not warm.reached and warm.start == "warm" and warm.steps == 500
    alone = ik.solve(far, refine="jacobian", budget=DEFAULT_STEPS["jacobian"], q0=q0)  # the warm start only
    assert np.array_equal(warm.q, alone.q)
