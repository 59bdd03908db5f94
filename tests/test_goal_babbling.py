"""Goal Babbling (Algorithm 1): paths of L targets between goals, returns home, state, parameters."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from gbds import InvalidInput
from gbds.exploration import GoalBabbling
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_TARGET
from gbds.exploration.targets import path
from tests.test_explorer import HOME, assert_continues_identically


def test_goal_babbling_paths_of_l_steps_between_targets() -> None:
    targets = np.array([[0.3, 0, 0.5], [-0.3, 0, 0.5], [0, 0.3, 0.5]])
    gb = GoalBabbling(targets, steps=4, p_home=0.0)
    gb.start(HOME, np.random.default_rng(0))
    props = [gb.propose() for _ in range(40)]
    for p in props:
        gb.observe(p.x_star)
    ends = [props[i].x_star for i in range(3, 40, 4)]
    for e in ends:  # every L-th target is one of the goals
        assert np.min(np.linalg.norm(targets - e, axis=1)) < 1e-12
    assert all(not np.allclose(a, b) for a, b in itertools.pairwise(ends))  # never the same goal twice
    assert props[0].event == EVENT_NEW_TARGET
    steps = np.diff([p.x_star for p in props[4:8]], axis=0)
    assert np.allclose(steps, steps[0])  # straight, evenly spaced
    assert all(p.home < 0 for p in props)


def test_goal_babbling_returns_home() -> None:
    gb = GoalBabbling(np.array([[0.3, 0, 0.5], [-0.3, 0, 0.5]]), steps=5, p_home=1.0)
    gb.start(HOME, np.random.default_rng(0))
    props = [gb.propose() for _ in range(10)]
    assert props[5].event == EVENT_HOME
    assert [p.home for p in props[5:10]] == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0])
    assert np.allclose(props[9].x_star, HOME)


def test_goal_babbling_paths_are_the_target_paths() -> None:
    targets = np.random.default_rng(2).uniform(-0.3, 0.3, (6, 3)) + HOME
    gb = GoalBabbling(targets, steps=3, p_home=0.3)
    gb.start(HOME, np.random.default_rng(4))
    start = HOME
    for _ in range(20):
        props = [gb.propose() for _ in range(3)]
        x_star = np.array([p.x_star for p in props])
        assert np.array_equal(x_star, path(start, x_star[-1], 3))  # the same arithmetic, bit for bit
        start = x_star[-1]


def test_goal_babbling_state_round_trip() -> None:
    targets = np.random.default_rng(2).uniform(-0.3, 0.3, (6, 3)) + HOME
    for before in (0, 1, 7, 30):  # at the start, on a path, at a path's end
        assert_continues_identically(lambda: GoalBabbling(targets, p_home=0.3), lambda x: x, before, 60)


def test_goal_babbling_defaults_and_bad_parameters() -> None:
    gb = GoalBabbling(np.zeros((2, 3)))
    assert (gb.steps, gb.p_home) == (5, 0.1)  # docs/protocol.md's L and p_home
    with pytest.raises(InvalidInput):
        GoalBabbling(np.zeros((2, 3)), p_home=2)
    with pytest.raises(InvalidInput, match="steps"):
        GoalBabbling(np.zeros((2, 3)), steps=0)
    with pytest.raises(InvalidInput, match="at least one target"):
        GoalBabbling(np.zeros((0, 3)))
    with pytest.raises(InvalidInput, match="axes"):
        GoalBabbling(np.zeros((2, 2))).start(HOME, np.random.default_rng(0))


def test_goal_babbling_on_six_dimensional_targets() -> None:
    """Targets (M, 6) of task vectors (position and scaled orientation): paths of L targets between them."""
    home = np.concatenate([HOME, np.zeros(3)])
    targets = home + np.random.default_rng(3).uniform(-0.2, 0.2, (5, 6))
    gb = GoalBabbling(targets, steps=4, p_home=0.2)
    with pytest.raises(InvalidInput, match="axes"):
        gb.start(HOME, np.random.default_rng(0))
    gb.start(home, np.random.default_rng(0))
    start = home
    for _ in range(15):
        props = [gb.propose() for _ in range(4)]
        x_star = np.array([p.x_star for p in props])
        assert x_star.shape == (4, 6)
        assert np.array_equal(x_star, path(start, x_star[-1], 4))
        assert props[0].event in (EVENT_HOME, EVENT_NEW_TARGET)
        goal = home if props[0].event == EVENT_HOME else x_star[-1]
        assert np.min(np.linalg.norm(np.vstack([targets, home]) - goal, axis=1)) < 1e-12
        start = x_star[-1]
