"""LearnedIK and IKSolution: the learned map of a real (small) run as an IK solver."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import gbds.ik.solver
from gbds.exceptions import GbdsError, InvalidInput, NonFiniteError, RunError, ShapeError
from gbds.ik.dls import dls_batch
from gbds.ik.errors import DEFAULT_ANGLE_TOL
from gbds.ik.region import ExploredRegion
from gbds.ik.solution import IKSolution
from gbds.ik.solver import DEFAULT_BUDGET, DEFAULT_STEPS, LearnedIK
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.runs.config import RunConfig
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore
from tests.conftest import DATA
from tests.pose_ik import near_home, pose_ik

ROBOTS = {"coman": {"spec": "coman"}, "planar20": {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}}


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def run_dir(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("ik") / request.param
    config = RunConfig(
        robot=ROBOTS[request.param], method="ds", samples=4000, checkpoint_every=2000, eval_every=2000, seed=2
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # planar20's straight home posture is singular
        explore(config, out=out)
    return out


@pytest.fixture(scope="module")
def ik(run_dir: Path) -> LearnedIK:
    return LearnedIK.from_run(run_dir)


@pytest.fixture(scope="module")
def visited(run_dir: Path) -> np.ndarray:
    """300 positions the run reached: reachable targets."""
    with RunFolder.open(run_dir) as run:
        x = run.samples()["x"]
    return x[np.random.default_rng(0).choice(len(x), 300, replace=False)]


def test_from_run_reads_the_last_checkpoint_robot_and_region(run_dir: Path, ik: LearnedIK) -> None:
    with RunFolder.open(run_dir) as run:
        n = run.checkpoints[-1]
        x = run.samples(stop=n)["x"]
        state = run.checkpoint(n)
        path = run.path
    assert ik.robot.n_task == x.shape[1] and ik.source == path
    assert isinstance(ik.learner, LocalLinearMap)
    for key, value in ik.learner.state().items():
        assert np.array_equal(value, state["learner." + key])
    assert ik.region.cell == 0.1
    assert np.array_equal(ik.region.keys, ExploredRegion.from_points(x, 0.1).keys)


def test_from_run_at_a_missing_checkpoint_names_the_checkpoints(run_dir: Path) -> None:
    with pytest.raises(RunError, match="no checkpoint at 7 samples; checkpoints"):
        LearnedIK.from_run(run_dir, at=7)
    with pytest.raises(InvalidInput, match="at"):
        LearnedIK.from_run(run_dir, at=-1)


@pytest.mark.parametrize("refine", ["none", "feedback", "jacobian"])
def test_single_and_batch_forms(ik: LearnedIK, visited: np.ndarray, refine: str) -> None:
    n, k = ik.robot.n_joints, ik.robot.n_task
    batch = ik.solve(visited[:7], refine=refine)
    assert isinstance(batch, IKSolution)
    assert batch.q.shape == (7, n) and batch.position.shape == (7, k)
    for field in (batch.error, batch.reached, batch.explored, batch.steps):
        assert field.shape == (7,)
    assert batch.reached.dtype == bool and batch.explored.dtype == bool and batch.steps.dtype.kind == "i"
    assert np.array_equal(batch.reached, batch.error <= 1e-4)
    one = ik.solve(visited[0], refine=refine)
    assert one.q.shape == (n,) and one.position.shape == (k,)
    assert type(one.error) is float and type(one.reached) is bool
    assert type(one.explored) is bool and type(one.steps) is int
    assert np.array_equal(one.q, batch.q[0]) and one.error == batch.error[0]
    assert np.array_equal(ik.robot.fk_batch(batch.q), batch.position)
    assert ((batch.q >= ik.robot.lower) & (batch.q <= ik.robot.upper)).all()


def test_none_is_the_clipped_map(ik: LearnedIK, visited: np.ndarray) -> None:
    sol = ik.solve(visited)
    assert np.array_equal(sol.q, ik.robot.clip(ik.learner.predict_batch(visited)))
    assert (sol.steps == 0).all()
    assert np.array_equal(sol.error, np.linalg.norm(ik.robot.fk_batch(sol.q) - visited, axis=1))


def test_feedback_never_worse_and_improves(ik: LearnedIK, visited: np.ndarray) -> None:
    none = ik.solve(visited, refine="none")
    fb = ik.solve(visited, refine="feedback")
    assert (fb.error <= none.error).all()
    assert np.median(fb.error) < 0.5 * np.median(none.error)
    assert fb.reached.sum() > none.reached.sum()
    assert (fb.steps <= DEFAULT_STEPS["feedback"]).all()
    assert (ik.solve(visited, refine="feedback", max_steps=3).steps <= 3).all()


class CountingLearner:
    """Only predict_batch: what the black-box refinement may use of the map."""

    def __init__(self, learner: LocalLinearMap) -> None:
        self._learner = learner
        self.calls = 0

    def predict_batch(self, X: np.ndarray) -> np.ndarray:
        self.calls += 1
        return self._learner.predict_batch(X)


def test_feedback_uses_only_the_map_and_fk_batch(
    ik: LearnedIK, visited: np.ndarray, monkeypatch: pytest.MonkeyPatch
) -> None:
    learner = CountingLearner(ik.learner)
    black_box = LearnedIK(ik.robot, learner, ik.region)
    commanded = []
    real_fk_batch = ik.robot.fk_batch

    def forbidden(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("feedback used a model of the robot")

    def counted_fk_batch(Q: np.ndarray) -> np.ndarray:
        commanded.append(len(Q))
        return real_fk_batch(Q)

    monkeypatch.setattr(ik.robot, "jacobian", forbidden)
    monkeypatch.setattr(ik.robot, "fk", forbidden)
    monkeypatch.setattr(gbds.ik.solver, "dls_batch", forbidden)
    monkeypatch.setattr(ik.robot, "fk_batch", counted_fk_batch)
    budget = ik.robot.n_joints + 5
    sol = black_box.solve(visited, refine="feedback", max_steps=budget)
    assert learner.calls == 1  # the map's answer once; then the robot alone
    # every commanded posture is one observed position: the first commands, the steps counted, and
    # the final answers' positions read back once by the solution
    assert sum(commanded) == 2 * len(visited) + sol.steps.sum()
    assert (sol.steps <= budget).all()
    monkeypatch.undo()
    assert np.array_equal(sol.q, ik.solve(visited, refine="feedback", max_steps=budget).q)


def test_feedback_reaches_most_targets_within_its_budget(ik: LearnedIK, visited: np.ndarray) -> None:
    sol = ik.solve(visited, refine="feedback")
    # measured (300 visited targets): coman 99.3%, planar20 100%; DLS with the exact Jacobian alike
    assert sol.reached.mean() >= 0.9
    none = ik.solve(visited)
    assert (sol.error <= none.error).all()
    probes = ik.robot.n_joints
    assert (sol.steps[sol.reached & ~none.reached] > probes).all()  # the probes, then at least one step
    too_few = ik.solve(visited, refine="feedback", max_steps=probes)  # no room for a step after the probes
    assert np.array_equal(too_few.q, ik.solve(visited).q) and not too_few.steps.any()


def test_jacobian_reaches_reachable_targets(ik: LearnedIK, visited: np.ndarray) -> None:
    none = ik.solve(visited)
    jac = ik.solve(visited, refine="jacobian")
    assert jac.reached.mean() >= 0.85
    assert (jac.error[jac.reached] <= 1e-4).all()
    assert (jac.reached >= none.reached).all()
    assert (jac.steps <= DEFAULT_BUDGET).all()  # over every start tried
    from_answers = dls_batch(ik.robot, visited, none.q).reached
    assert (jac.reached >= from_answers).all()  # the other starts make up for the map's blend
    loose = ik.solve(visited, refine="jacobian", tol=1e-2)
    assert loose.reached.mean() >= jac.reached.mean()


def test_explored(ik: LearnedIK, visited: np.ndarray) -> None:
    assert ik.explored(visited).all()
    assert ik.solve(visited).explored.all()
    far = ik.robot.home_position + 10.0
    assert ik.explored(far) is False
    assert ik.explored(visited[0]) is True


@pytest.mark.parametrize("refine", ["none", "feedback", "jacobian"])
def test_unreachable_target_is_not_reached_without_error(ik: LearnedIK, refine: str) -> None:
    far = ik.robot.home_position + 10.0
    sol = ik.solve(far, refine=refine)
    assert sol.reached is False and sol.explored is False
    assert sol.error > 5.0 and np.isfinite(sol.q).all()
    assert np.isclose(sol.error, np.linalg.norm(ik.robot.fk(sol.q) - far))
    assert (ik.solve(far[None, :], refine=refine).error <= ik.solve(far[None, :]).error).all()


def test_bad_input_names_the_argument(ik: LearnedIK) -> None:
    k = ik.robot.n_task
    x = ik.robot.home_position
    with pytest.raises(NonFiniteError, match="X"):
        ik.solve(np.full(k, np.nan))
    with pytest.raises(NonFiniteError, match="X"):
        ik.solve(np.array([x, np.full(k, np.inf)]))
    with pytest.raises(ShapeError, match="X"):
        ik.solve(np.zeros(k + 1))
    with pytest.raises(ShapeError, match="X"):
        ik.solve(np.zeros((2, k + 1)))
    with pytest.raises(ShapeError, match="X"):
        ik.solve(np.zeros((2, 2, k)))
    with pytest.raises(ShapeError, match="X"):
        ik.solve("here")
    with pytest.raises(InvalidInput, match="refine"):
        ik.solve(x, refine="newton")
    for tol in (0.0, -1e-4, float("nan")):
        with pytest.raises(InvalidInput, match="tol"):
            ik.solve(x, tol=tol)
    with pytest.raises(InvalidInput, match="max_steps"):
        ik.solve(x, refine="jacobian", max_steps=-1)
    with pytest.raises(GbdsError, match="X"):
        ik.explored(np.zeros(k + 1))


def test_learner_must_fit_the_robot(ik: LearnedIK) -> None:
    other = LocalLinearMap(np.zeros(ik.robot.n_joints + 1), ik.robot.n_task)
    with pytest.raises(InvalidInput, match="number of joints"):
        LearnedIK(ik.robot, other, ik.region)
    with pytest.raises(InvalidInput, match="predict_batch"):
        LearnedIK(ik.robot, object(), ik.region)
    with pytest.raises(InvalidInput, match="task dimension"):
        LearnedIK(ik.robot, ik.learner, ExploredRegion(ik.region.keys, 0.1, 1 if ik.robot.n_task > 1 else 2))


def test_save_and_from_file_round_trip_through_a_real_file(ik: LearnedIK, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    ik.save(path)
    assert path.is_file() and not list(tmp_path.glob("*.tmp"))
    back = LearnedIK.from_file(path, robot=ik.robot)
    assert back.robot is ik.robot and back.source == path and back.checker is None
    X = ik.robot.fk_batch(near_home(ik.robot, 20, 5))
    mine, theirs = ik.solve(X), back.solve(X)
    np.testing.assert_array_equal(theirs.q, mine.q)  # the same map, region and refinement: the same bits
    np.testing.assert_array_equal(theirs.explored, mine.explored)
    np.testing.assert_array_equal(theirs.expected_error, mine.expected_error)  # the trust kept too
    np.testing.assert_array_equal(back.learner.predict_batch(X), ik.learner.predict_batch(X))


# -- a task space with orientation --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pose() -> LearnedIK:
    return pose_ik()


@pytest.mark.parametrize("refine", ["none", "feedback", "jacobian"])
def test_pose_answers_carry_both_errors(pose: LearnedIK, refine: str) -> None:
    robot = pose.robot
    X = robot.fk_batch(near_home(robot, 30, 1))
    s = pose.solve(X, refine=refine)
    assert s.position.shape == (30, 6) and s.angle_error.shape == (30,)
    np.testing.assert_array_equal(s.error, robot.task_space.position_errors(s.position, X))
    np.testing.assert_array_equal(s.angle_error, robot.task_space.angle_errors(s.position, X))
    assert np.array_equal(s.reached, (s.error <= 1e-4) & (s.angle_error <= DEFAULT_ANGLE_TOL))
    if refine != "none":  # measured: all 30 reached by both refinements, the map's answers none
        assert s.reached.all()
    one = pose.solve(X[0], refine=refine)
    # one target's errors are the compiled solve's, on the compiled chain: Pinocchio's to 1e-9 rad
    assert isinstance(one.angle_error, float) and one.angle_error == pytest.approx(s.angle_error[0], abs=1e-9)
    assert np.array_equal(one.q, s.q[0]) or refine == "feedback"
    assert pose.explored(X).all()  # the region is the positions'


def test_pose_angle_tolerance_decides_reached(pose: LearnedIK) -> None:
    X = pose.robot.fk_batch(near_home(pose.robot, 20, 2))
    loose = pose.solve(X, refine="jacobian", tol=1e-2, angle_tol=0.2)
    tight = pose.solve(X, refine="jacobian", tol=1e-2, angle_tol=1e-7)
    assert loose.reached.all() and tight.reached.all()
    assert loose.steps.sum() < tight.steps.sum() and (tight.angle_error <= 1e-7).all()
    with pytest.raises(InvalidInput, match="angle_tol"):
        pose.solve(X, angle_tol=-1.0)


def test_pose_targets_of_another_shape_are_refused(pose: LearnedIK) -> None:
    X = pose.robot.fk_batch(near_home(pose.robot, 4, 3))
    with pytest.raises(ShapeError, match=r"X must have shape \(N, 6\)"):
        pose.solve(X[:, :3])
    with pytest.raises(ShapeError, match=r"\(6,\)"):
        pose.solve(X[0, :5])


def test_feedback_takes_poses(pose: LearnedIK) -> None:
    X = pose.robot.fk_batch(near_home(pose.robot, 30, 4))
    none, fb = pose.solve(X), pose.solve(X, refine="feedback")
    s = pose.robot.orientation_scale  # feedback's distance: the geometric one, (dp, s log3(R R*^T))
    assert (
        np.hypot(fb.error, s * fb.angle_error) <= np.hypot(none.error, s * none.angle_error) + 1e-12
    ).all()
    assert fb.reached.mean() >= 0.9 and (fb.steps <= DEFAULT_STEPS["feedback"]).all()
