"""Exploratory noise E_t(x*) w: drift keeps the variance, noise weights scale joints, state round trip."""

from __future__ import annotations

import numpy as np
import pytest

from gbds.exceptions import InvalidInput
from gbds.learning.noise import ExplorationNoise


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
