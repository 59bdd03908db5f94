"""Active Direction Sampling: directions towards the frontier, dropped goals, the transit step through
visited cells, state, parameters."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from gbds import InvalidInput
from gbds.exploration import ActiveDirectionSampling
from tests.test_explorer import assert_continues_identically, new_direction


def test_active_heads_for_the_frontier_and_drops_unreachable_goals() -> None:
    ex = ActiveDirectionSampling(step_width=0.05, p_random=0.0, spread=0.0, max_tries=2, choices=1)
    ex.start(np.zeros(3), np.random.default_rng(0))
    # the home cell and its 26 neighbours: the frontier
    assert ex.frontier.n_visited == 1 and len(ex.frontier.live()) == 26
    for x in ([0.15, 0.05, 0.05], [0.25, 0.05, 0.05], [0.35, 0.05, 0.05]):  # a corridor along +x
        ex.frontier.visit(x)
    here = np.array([0.35, 0.05, 0.05])
    d = new_direction(ex, here)
    goal = ex.frontier.centre(ex.frontier.goal)
    assert np.allclose(d, (goal - here) / np.linalg.norm(goal - here))
    assert np.linalg.norm(goal - here) < 0.2  # the nearest frontier cell, next to the corridor's end
    first = ex.frontier.goal
    new_direction(ex, here)  # the first attempt failed
    new_direction(ex, here)  # the second too: dropped, a new goal
    assert ex.frontier.goal not in (first, -1)
    assert not any(np.array_equal(c, goal) for c in ex.frontier.live())
    assert ex.frontier.visit(goal)  # a dropped cell that turns out reachable is simply visited
    assert ex.frontier.n_visited == 5


def test_active_crosses_visited_cells_with_the_transit_step() -> None:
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
    rng = np.random.default_rng(5)
    a, b = assert_continues_identically(
        ActiveDirectionSampling, lambda x_star: x_star + rng.normal(0, 0.02, 3), 400, 400
    )
    assert a.frontier.n_visited == b.frontier.n_visited > 10
    assert a.frontier.goal == b.frontier.goal


def test_active_bad_parameters() -> None:
    for bad in ({"cell": 0.0}, {"p_random": 1.5}, {"spread": -0.1}, {"max_tries": 0}, {"choices": 0}):
        with pytest.raises(InvalidInput, match=next(iter(bad))):
            ActiveDirectionSampling(**bad)  # type: ignore[arg-type]


def test_active_refuses_more_than_three_task_dimensions() -> None:
    with pytest.raises(InvalidInput, match="at most 3 dimensions.*k = 6"):
        ActiveDirectionSampling().start(np.zeros(6), np.random.default_rng(0))
