"""Goal Babbling and Direction Sampling as explorers: their proposals, on their own."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from gbds import InvalidInput
from gbds.exploration import DirectionSampling, Explorer, GoalBabbling
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_DIRECTION, EVENT_NEW_TARGET

HOME = np.array([0.0, 0.0, 0.5])


def test_protocol() -> None:
    assert isinstance(GoalBabbling(np.zeros((2, 3))), Explorer)
    assert isinstance(DirectionSampling(), Explorer)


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


def test_direction_sampling_eq1_and_eq2() -> None:
    ds = DirectionSampling(step_width=0.05, home_period=100)
    ds.start(HOME, np.random.default_rng(3))
    first = ds.propose()
    assert first.event == EVENT_HOME and first.home == 1.0
    ds.observe(HOME)
    p1 = ds.propose()
    assert p1.event == EVENT_NEW_DIRECTION
    ds.observe(p1.x_star)  # the robot follows
    p2 = ds.propose()
    assert np.linalg.norm(p2.x_star - p1.x_star) == pytest.approx(0.05)  # eq. 1
    assert p2.event == 0
    direction = p2.x_star - p1.x_star
    ds.observe(p1.x_star - direction)  # it moved backwards: eq. 2 fires
    p3 = ds.propose()
    assert p3.event == EVENT_NEW_DIRECTION
    # the new direction starts where the robot is
    assert np.linalg.norm(p3.x_star - (p1.x_star - direction)) == pytest.approx(0.05)


def test_direction_sampling_goes_home_every_period() -> None:
    ds = DirectionSampling(home_period=10)
    ds.start(HOME, np.random.default_rng(0))
    homes = []
    for t in range(35):
        p = ds.propose()
        ds.observe(p.x_star)
        if p.event & EVENT_HOME:
            homes.append(t)
    assert homes == [0, 10, 20, 30]


def assert_continues_identically(
    make: Callable[[], Explorer], move: Callable[[np.ndarray], np.ndarray], before: int, after: int
) -> tuple[Any, Any]:
    """Run ``make()`` for ``before`` samples, restore its state into a fresh one, and check that both go on
    alike for ``after`` more, reached positions given by ``move(x_star)``; returns (original, restored)."""
    a = make()
    a.start(HOME, np.random.default_rng(0))
    for _ in range(before):
        a.observe(move(a.propose().x_star))
    b = make()
    b.start(HOME, np.random.default_rng(1))
    b.set_state(a.state())
    for _ in range(after):
        pa, pb = a.propose(), b.propose()
        assert np.array_equal(pa.x_star, pb.x_star) and pa.event == pb.event
        x = move(pa.x_star)
        a.observe(x)
        b.observe(x)
    return a, b


def test_state_round_trip() -> None:
    assert_continues_identically(DirectionSampling, lambda x_star: x_star * 0.99, 57, 300)


def test_bad_parameters() -> None:
    with pytest.raises(InvalidInput):
        DirectionSampling(step_width=0)
    with pytest.raises(InvalidInput):
        GoalBabbling(np.zeros((2, 3)), p_home=2)


def test_active_heads_for_the_frontier_and_drops_unreachable_goals() -> None:
    from gbds.exploration import ActiveDirectionSampling

    ex = ActiveDirectionSampling(step_width=0.05, p_random=0.0, spread=0.0, max_tries=2, choices=1)
    ex.start(np.zeros(3), np.random.default_rng(0))
    # the home cell and its 26 neighbours: the frontier
    assert ex.frontier.n_visited == 1 and len(ex.frontier.live()) == 26
    for x in ([0.15, 0.05, 0.05], [0.25, 0.05, 0.05], [0.35, 0.05, 0.05]):  # a corridor along +x
        ex.frontier.visit(x)
    here = np.array([0.35, 0.05, 0.05])
    d = ex.new_direction(here)
    goal = ex.frontier.centre(ex.frontier.goal)
    assert np.allclose(d, (goal - here) / np.linalg.norm(goal - here))
    assert np.linalg.norm(goal - here) < 0.2  # the nearest frontier cell, next to the corridor's end
    first = ex.frontier.goal
    ex.new_direction(here)  # the first attempt failed
    ex.new_direction(here)  # the second too: dropped, a new goal
    assert ex.frontier.goal not in (first, -1)
    assert not any(np.array_equal(c, goal) for c in ex.frontier.live())
    assert ex.frontier.visit(goal)  # a dropped cell that turns out reachable is simply visited
    assert ex.frontier.n_visited == 5


def test_active_crosses_visited_cells_with_the_transit_step() -> None:
    from gbds.exploration import ActiveDirectionSampling

    home = np.array([0.05, 0.05, 0.05])  # the centre of cell (0, 0, 0)
    ex = ActiveDirectionSampling(step_width=0.05, p_random=0.0, spread=0.0, transit_step=0.2)
    ex.start(home, np.random.default_rng(0))
    for key in itertools.product(range(-4, 5), repeat=3):  # a visited 0.9 m cube: the frontier its shell
        ex.frontier.visit(home + 0.1 * np.array(key))
    steps = []
    x = ex.propose().x_star  # home
    ex.observe(x)
    for _ in range(12):
        target = ex.propose().x_star
        steps.append(float(np.linalg.norm(target - x)))
        x = target
        ex.observe(x)  # the robot follows exactly
    # through the cube with long steps while the target and the point ahead are visited, then eps
    n_long = sum(np.isclose(steps, 0.2))
    assert n_long >= 1 and np.allclose(steps[:n_long], 0.2) and np.allclose(steps[n_long:], 0.05)
    plain = ActiveDirectionSampling(step_width=0.05, transit_step=0.05)
    plain.start(home, np.random.default_rng(0))
    for key in itertools.product(range(-4, 5), repeat=3):
        plain.frontier.visit(home + 0.1 * np.array(key))
    plain.propose()
    plain.observe(home)
    target = plain.propose().x_star
    assert np.isclose(np.linalg.norm(target - home), 0.05)
    with pytest.raises(InvalidInput):
        ActiveDirectionSampling(step_width=0.05, transit_step=0.01)


def test_active_state_round_trip() -> None:
    from gbds.exploration import ActiveDirectionSampling

    rng = np.random.default_rng(5)
    a, b = assert_continues_identically(
        ActiveDirectionSampling, lambda x_star: x_star + rng.normal(0, 0.02, 3), 400, 400
    )
    assert a.frontier.n_visited == b.frontier.n_visited > 10
    assert a.frontier.goal == b.frontier.goal
