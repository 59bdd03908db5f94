"""Learning-progress exploration: goals in the regions of most interest, attempts that end at the goal,
at eq. 2 or at home with their competence recorded, and runs that resume bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gbds import InvalidInput
from gbds.exploration import EVENT_HOME, LearningProgress
from gbds.runs.config import RunConfig
from gbds.runs.run import explore, resume
from tests.test_explorer import HOME, assert_continues_identically, new_direction
from tests.test_run import all_bits, assert_identical


def started(**kw: float) -> LearningProgress:
    ex = LearningProgress(**kw)  # type: ignore[arg-type]
    ex.start(HOME, np.random.default_rng(0))
    return ex


def test_goals_come_from_the_region_whose_competence_improves() -> None:
    ex = started(p_random=0.0, p_any_region=0.0, max_goals=10, progress_window=4, goal_margin=1.0)
    far = HOME + np.array([2.0, 0.0, 0.0])
    for g in (HOME, far):  # widen the box of reached positions to cover both
        ex.observe(g)
    for i in range(11):  # goals below x = 1 learned alike, above improving: a split at the median
        x = 0.5 if i < 5 else 1.5
        ex.regions.add(0, np.array([x, 0.0, 0.5]), -0.2 if x < 1 else -0.4 + 0.05 * i)
    assert len(ex.regions) == 2 and ex.regions.interest[0] == 0.0 < ex.regions.interest[1]
    for _ in range(50):
        new_direction(ex, HOME)
        goal = ex.state()["goal"]
        assert goal[0] >= ex.regions.lo[1, 0]  # always in the improving region
        assert np.all(goal >= HOME - 1.0) and np.all(goal <= far + 1.0)  # within the widened box


def test_an_attempt_ends_at_the_goal_and_records_its_competence() -> None:
    ex = started(p_random=0.0, spread=0.0)
    assert ex.propose().event == EVENT_HOME
    ex.observe(HOME)
    p = ex.propose()
    goal, steps = ex.state()["goal"], int(ex.state()["ints"][1]) + 1
    assert np.isclose(np.linalg.norm(p.x_star - HOME), ex.step_width)
    assert steps == int(np.ceil(np.linalg.norm(goal - HOME) / ex.step_width))
    x = p.x_star
    ex.observe(x)  # the robot follows exactly
    for _ in range(steps - 1):
        x = ex.propose().x_star
        ex.observe(x)
    assert ex.regions.n_goals == 1  # the target covered the distance: the attempt ended there
    assert -ex.regions.goals()[1][0] == pytest.approx(np.linalg.norm(x - goal))
    assert -ex.regions.goals()[1][0] < ex.step_width
    assert ex.propose().event != 0  # a new direction from where the robot is


def test_progress_state_round_trip() -> None:
    rng = np.random.default_rng(5)

    def make() -> LearningProgress:
        return LearningProgress(max_goals=5, progress_window=4)

    a, b = assert_continues_identically(make, lambda x_star: x_star + rng.normal(0, 0.02, 3), 600, 600)
    assert a.regions.n_goals == b.regions.n_goals > 20 and len(a.regions) == len(b.regions) > 2


def test_progress_bad_parameters() -> None:
    for bad in ({"max_goals": 1}, {"progress_window": 1}, {"p_any_region": 2.0}, {"goal_margin": -1.0}):
        with pytest.raises(InvalidInput, match=next(iter(bad))):
            LearningProgress(**bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="at most 3 dimensions.*k = 6"):
        LearningProgress().start(np.zeros(6), np.random.default_rng(0))


def small(**kw: object) -> RunConfig:
    opts: dict[str, object] = {"samples": 3000, "checkpoint_every": 1000, "eval_every": 1000, "max_goals": 8}
    opts.update(kw)
    return RunConfig(method="progress", **opts)  # type: ignore[arg-type]


def test_progress_runs_are_deterministic_and_resume_bit_for_bit(tmp_path: Path) -> None:
    explore(small(seed=4), out=tmp_path / "a")
    explore(small(seed=4), out=tmp_path / "b")
    assert_identical(tmp_path / "a", tmp_path / "b")
    explore(small(seed=5), out=tmp_path / "c")
    assert not np.array_equal(all_bits(tmp_path / "a")["sample.x"], all_bits(tmp_path / "c")["sample.x"])
    explore(small(seed=4, samples=1500), out=tmp_path / "part")
    resume(tmp_path / "part", samples=3000)  # extended: the run made with 3000 from the start
    assert_identical(tmp_path / "a", tmp_path / "part")
