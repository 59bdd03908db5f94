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


#: A pose's home task vector: the position and a zero orientation part (k = 6).
POSE_HOME = np.concatenate([HOME, np.zeros(3)])


def test_direction_sampling_in_six_dimensions() -> None:
    """Directions in the scaled 6-D pose space: eq. 1's step is eps in 6-D, eq. 2 compares 6-D moves."""
    ds = DirectionSampling(step_width=0.05, home_period=1000)
    ds.start(POSE_HOME, np.random.default_rng(3))
    assert np.array_equal(ds.propose().x_star, POSE_HOME)
    ds.observe(POSE_HOME)
    p1 = ds.propose()
    ds.observe(p1.x_star)
    p2 = ds.propose()
    direction = p2.x_star - p1.x_star
    assert direction.shape == (6,)
    assert np.linalg.norm(direction) == pytest.approx(0.05)
    assert np.all(np.abs(direction[3:]) > 0)  # the orientation part moves too
    # the position follows but the orientation turns back: the 6-D move opposes the step, eq. 2 fires
    moved = p1.x_star + np.concatenate([0.01 * direction[:3], -10.0 * direction[3:]])
    assert float((moved - p1.x_star) @ direction) < 0
    ds.observe(moved)
    p3 = ds.propose()
    assert p3.event == EVENT_NEW_DIRECTION
    assert np.linalg.norm(p3.x_star - moved) == pytest.approx(0.05)


def test_direction_sampling_state_round_trip_in_six_dimensions() -> None:
    rng = np.random.default_rng(8)
    a = DirectionSampling(home_period=50)
    a.start(POSE_HOME, np.random.default_rng(0))
    for _ in range(120):
        a.observe(a.propose().x_star + rng.normal(0.0, 0.02, 6))
    b = DirectionSampling(home_period=50)
    b.start(POSE_HOME, np.random.default_rng(1))
    b.set_state(a.state())
    for _ in range(200):
        pa, pb = a.propose(), b.propose()
        assert np.array_equal(pa.x_star, pb.x_star) and pa.event == pb.event
        x = pa.x_star + rng.normal(0.0, 0.02, 6)
        a.observe(x)
        b.observe(x)
