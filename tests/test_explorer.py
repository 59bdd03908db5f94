"""The explorer protocol: every explorer implements it, proposes REACH or a home fraction, and continues
bit for bit from its recorded state (the helper the explorers' own tests use)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from gbds.exploration import ActiveDirectionSampling, DirectionSampling, Explorer, GoalBabbling
from gbds.exploration.explorer import REACH

HOME = np.array([0.0, 0.0, 0.5])


def test_protocol() -> None:
    assert isinstance(GoalBabbling(np.zeros((2, 3))), Explorer)
    assert isinstance(DirectionSampling(), Explorer)


def test_every_explorer_reaches_with_the_sentinel_or_homes_with_a_fraction() -> None:
    assert REACH < 0.0  # the loop takes any negative home value as "reach for x*"
    for explorer in (GoalBabbling(HOME + np.eye(3) * 0.1), DirectionSampling(), ActiveDirectionSampling()):
        assert isinstance(explorer, Explorer)
        explorer.start(HOME, np.random.default_rng(0))
        for _ in range(300):
            p = explorer.propose()
            assert p.home == REACH or 0.0 < p.home <= 1.0
            explorer.observe(p.x_star)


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


def new_direction(explorer: Any, here: np.ndarray) -> np.ndarray:
    """Make a Direction Sampling explorer draw its next direction from ``here`` (as after eq. 2 fired
    there) through its public arrays and ``propose``; returns the direction (k,)."""
    walk = explorer.walk()
    if walk.t[0] % explorer.home_period == 0:
        explorer.propose()  # the sample that returns home
    walk.x_prev[:] = here
    walk.x_star[:] = here
    walk.fresh[0] = 1
    explorer.propose()
    return np.array(walk.direction)
