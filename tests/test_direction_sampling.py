"""Direction Sampling (eqs. 1-2): steps of eps along a direction, a new one when the robot stops
following, the home period, state, parameters."""

from __future__ import annotations

import numpy as np
import pytest

from gbds import InvalidInput
from gbds.exploration import DirectionSampling
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_DIRECTION
from tests.test_explorer import HOME, assert_continues_identically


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


def test_state_round_trip() -> None:
    assert_continues_identically(DirectionSampling, lambda x_star: x_star * 0.99, 57, 300)


def test_bad_parameters() -> None:
    with pytest.raises(InvalidInput):
        DirectionSampling(step_width=0)
    with pytest.raises(InvalidInput, match="home_period"):
        DirectionSampling(home_period=0)
