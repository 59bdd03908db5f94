"""The frontier kernels against a plain-Python reference: visited cells, frontier cells and their centres,
goal choice, growth of the table, state round trip, and what bad input and corrupt states raise."""

from __future__ import annotations

import itertools
from statistics import NormalDist

import numpy as np
import pytest

from gbds.exceptions import CorruptRun, InvalidInput
from gbds.exploration.frontier import Frontier
from gbds.voxels import voxel_centres, voxel_keys


def reference(points: np.ndarray, cell: float) -> tuple[set[int], set[int]]:
    """Visited voxel keys and the unvisited neighbours of visited ones, computed the slow way."""
    k = points.shape[1]
    visited = set(voxel_keys(points, cell).tolist())
    centres = voxel_centres(np.array(sorted(visited)), cell, k)
    steps = [np.array(d) * cell for d in itertools.product((-1, 0, 1), repeat=k) if any(d)]
    around = {int(key) for step in steps for key in voxel_keys(centres + step, cell)}
    return visited, around - visited


@pytest.mark.parametrize("k", [2, 3])
def test_visits_and_frontier_match_a_reference(k: int) -> None:
    rng = np.random.default_rng(k)
    # a random walk of 5000 points: thousands of cells, so the table and the arrays grow many times
    points = np.cumsum(rng.normal(0.0, 0.04, (5000, k)), axis=0)
    frontier = Frontier(0.1, k)
    new = [frontier.visit(p) for p in points]
    visited, border = reference(points, 0.1)
    assert frontier.n_visited == len(visited) == sum(new)
    live = frontier.live()
    assert set(voxel_keys(live, 0.1).tolist()) == border
    # centres are the voxels' own centres, not just points inside them
    assert np.allclose(live, voxel_centres(voxel_keys(live, 0.1), 0.1, k))
    assert not frontier.visit(points[0])  # a second visit is not new


def test_aim_points_at_the_nearest_live_cell_or_is_uniform() -> None:
    frontier = Frontier(0.1, 3)
    for x in ([0.05, 0.05, 0.05], [0.15, 0.05, 0.05], [0.25, 0.05, 0.05]):
        frontier.visit(x)
    here = np.array([0.25, 0.05, 0.05])
    normals = np.array([0.3, -0.4, 1.2])
    out = np.empty(3)
    # p_random = 1: the direction is the last k normals' direction, no goal
    row = frontier.aim(here, np.r_[0.5, 0.0, normals], np.array([0.1, 1.0, 0.0, 3, 1]), out)
    assert row == -1 and frontier.goal == -1
    assert np.allclose(out, normals / np.linalg.norm(normals))
    # p_random = 0, no spread: straight at the nearest frontier cell, one cell away
    row = frontier.aim(here, np.r_[0.5, 0.0, normals], np.array([0.1, 0.0, 0.0, 3, 1]), out)
    goal = frontier.centre(row)
    assert np.isclose(np.linalg.norm(goal - here), 0.1)
    assert np.allclose(out, (goal - here) / 0.1)
    # choices: the second draw (a normal, uniform through its CDF) picks among the nearest ones, all at
    # the smallest distance here
    seen = set()
    for u in np.linspace(0.01, 0.99, 12):
        f = Frontier(0.1, 3)
        f.visit(here)
        z = NormalDist().inv_cdf(u)
        r = f.aim(here, np.r_[0.5, z, normals], np.array([0.1, 0.0, 0.0, 3, 6]), out)
        assert np.isclose(np.linalg.norm(f.centre(r) - here), 0.1)
        seen.add(r)
    assert len(seen) == 6


@pytest.mark.parametrize("k", [2, 3])
def test_goal_is_among_the_nearest_live_cells(k: int) -> None:
    rng = np.random.default_rng(10 + k)
    walk = Frontier(0.1, k)
    for p in np.cumsum(rng.normal(0.0, 0.06, (3000, k)), axis=0):
        walk.visit(p)
    state, live = walk.state(), walk.live()
    lo, hi = live.min(axis=0), live.max(axis=0)
    out = np.empty(k)
    for i in range(60):
        # inside the explored region, and now and then far outside it
        x = rng.uniform(lo, hi) if i % 6 else hi + rng.uniform(1.0, 3.0, k)
        d = np.sort(np.linalg.norm(live - x, axis=1))
        for choices in (1, 5):
            f = Frontier(0.1, k)
            f.set_state(state)
            row = f.aim(x, np.r_[0.5, rng.normal(), np.ones(k)], np.array([0.1, 0.0, 0.0, 3, choices]), out)
            assert np.linalg.norm(f.centre(row) - x) <= d[choices - 1] + 1e-12


def test_far_goal_when_the_shells_are_exhausted() -> None:
    frontier = Frontier(0.1, 2)
    # a filled 9 x 9 block: from its centre, no frontier cell lies within 3 cells
    for i, j in itertools.product(range(-4, 5), repeat=2):
        frontier.visit([0.1 * i + 0.05, 0.1 * j + 0.05])
    out, params = np.empty(2), np.array([0.1, 0.0, 0.0, 3, 1])
    row = frontier.aim(np.array([0.05, 0.05]), np.r_[0.5, 0.0, 1.0, 0.0], params, out)
    assert row >= 0 and np.isclose(np.abs(frontier.centre(row) - 0.05).max(), 0.5)


def test_known_needs_both_cells_visited() -> None:
    frontier = Frontier(0.1, 3)
    for x in ([0.05, 0.05, 0.05], [0.15, 0.05, 0.05]):
        frontier.visit(x)
    east, west = np.array([1.0, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0])
    a = np.array([0.02, 0.05, 0.05])
    assert frontier.known(a, east, 0.1)  # from the first cell into the second
    assert not frontier.known(a, east, 0.2)  # the cell beyond is only frontier
    assert not frontier.known(a, west, 0.1)  # behind it too
    assert not frontier.known(np.array([0.25, 0.05, 0.05]), west, 0.2)  # the start must be visited
    assert not frontier.known(np.array([np.nan, 0.0, 0.0]), east, 0.1)
    assert not frontier.known(np.array([1e9, 0.0, 0.0]), east, 0.1)


def test_state_round_trip_and_corrupt_states() -> None:
    rng = np.random.default_rng(3)
    a = Frontier(0.1, 3)
    for p in np.cumsum(rng.normal(0.0, 0.05, (800, 3)), axis=0):
        a.visit(p)
    out_a, out_b = np.empty(3), np.empty(3)
    params = np.array([0.1, 0.0, 0.2, 2, 1])
    a.aim(np.zeros(3), np.r_[0.5, 0.0, 0.1, 0.2, 0.3], params, out_a)
    b = Frontier(0.1, 3)
    b.set_state(a.state())
    for p in np.cumsum(rng.normal(0.0, 0.05, (800, 3)), axis=0):
        assert a.visit(p) == b.visit(p)
        draws = rng.normal(size=5)
        assert a.aim(p, draws, params, out_a) == b.aim(p, draws, params, out_b)
        assert np.array_equal(out_a, out_b)
    assert np.array_equal(a.live(), b.live())
    state = a.state()
    twice = dict(state, cells=np.vstack([state["cells"], state["cells"][:1]]))
    scrambled = state["status"].copy()
    linked = np.flatnonzero(scrambled[:, 2] >= 0)[0]
    scrambled[scrambled[linked, 2], 2] = linked  # a list that loops back: the search would never end
    for bad in (
        {k: v for k, v in state.items() if k != "goal"},
        dict(state, status=state["status"][:-1]),
        dict(state, goal=np.array(len(state["centres"]))),
        twice,
        dict(state, status=scrambled),
    ):
        with pytest.raises(CorruptRun):
            Frontier(0.1, 3).set_state(bad)


def test_bad_input() -> None:
    with pytest.raises(InvalidInput, match="cell"):
        Frontier(0.0, 3)
    with pytest.raises(InvalidInput, match="dimension"):
        Frontier(0.1, 4)
    frontier = Frontier(0.1, 3)
    with pytest.raises(InvalidInput, match="NaN"):
        frontier.visit([0.0, np.nan, 0.0])
    with pytest.raises(InvalidInput, match="not finite"):  # the explorer's path: the kernel checks
        frontier.visit_unchecked(np.array([0.0, np.inf, 0.0]))
    with pytest.raises(InvalidInput, match="key range"):
        frontier.visit([1e9, 0.0, 0.0])
    with pytest.raises(InvalidInput):
        frontier.visit([0.0, 0.0])
    assert frontier.n_visited == 0
