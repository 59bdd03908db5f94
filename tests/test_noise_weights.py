"""Exploratory noise (drift keeps the variance; noise weights scale joints) and sample weights."""

from __future__ import annotations

import numpy as np
import pytest

from gbds import InvalidInput
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import sample_weight, unit_scale


def test_drift_keeps_the_variance_and_is_reproducible() -> None:
    noise = ExplorationNoise(4, 3, sigma=0.1, sigma_delta=0.05, rng=1)
    x = np.zeros(3)
    values = []
    for _ in range(20000):
        q = np.zeros(4)
        noise.perturb_into(x, q)
        values.append(q)
    V = np.array(values)
    # at x* = centre the noise is b: its entries stay N(0, sigma^2) as they drift
    assert V.std() == pytest.approx(0.1, rel=0.15)
    # it drifts slowly: consecutive values are strongly correlated, distant ones are not
    lag1 = np.corrcoef(V[:-1, 0], V[1:, 0])[0, 1]
    assert lag1 > 0.8
    again = ExplorationNoise(4, 3, sigma=0.1, sigma_delta=0.05, rng=1)
    q = np.zeros(4)
    again.perturb_into(x, q)
    assert np.array_equal(q, V[0])


def test_noise_weights_scale_each_joint() -> None:
    w = np.array([1.0, 0.5, 0.0])
    a = ExplorationNoise(3, 3, weights=w, rng=5)
    b = ExplorationNoise(3, 3, rng=5)
    x = np.array([0.1, -0.2, 0.3])
    assert np.allclose(a.value(x), b.value(x) * w)
    assert a.value(x)[2] == 0.0 and a.value(x)[0] != 0.0
    with pytest.raises(InvalidInput):
        ExplorationNoise(3, 3, weights=[1, -1, 1])


def test_state_round_trip_continues_identically() -> None:
    a = ExplorationNoise(5, 3, rng=2)
    x = np.array([0.3, 0.1, 0.0])
    for _ in range(1500):  # past one block of pre-drawn variates
        a.perturb_into(x, np.zeros(5))
    b = ExplorationNoise(5, 3, rng=99)
    b.set_state(a.state())
    for _ in range(2000):
        qa, qb = np.zeros(5), np.zeros(5)
        a.perturb_into(x, qa)
        b.perturb_into(x, qb)
        assert np.array_equal(qa, qb)


def test_sample_weight() -> None:
    s = unit_scale(["prismatic", "revolute"], prismatic=2.0)
    assert np.array_equal(s, [2.0, 1.0])
    z = np.zeros(3)
    ex = np.array([0.1, 0, 0])
    q0, q1 = np.zeros(2), np.array([0.0, 0.2])
    # moved as intended, 0.1 m for 0.2 rad: w_dir = 1, w_eff = 0.5
    assert sample_weight(ex, z, ex, z, q1, q0, s, 1.0) == pytest.approx(0.5)
    # moved against the target: w_dir = 0
    assert sample_weight(ex, z, -ex, z, q1, q0, s, 1.0) == pytest.approx(0.0)
    # perpendicular: w_dir = 1/2
    ey = np.array([0, 0.1, 0])
    assert sample_weight(ex, z, ey, z, q1, q0, s, 1.0) == pytest.approx(0.25)
    # w_eff clipped at eff_max; the prismatic scale enters ||dq||
    assert sample_weight(ex, z, ex, z, np.array([0.01, 0]), q0, s, 1.0) == pytest.approx(1.0)
    assert sample_weight(ex, z, ex, z, np.array([0.1, 0]), q0, s, 1.0) == pytest.approx(0.5)
    # no movement: no weight
    assert sample_weight(ex, z, z, z, q1, q0, s, 1.0) == 0.0
    assert sample_weight(ex, z, ex, z, q0, q0, s, 1.0) == 0.0
