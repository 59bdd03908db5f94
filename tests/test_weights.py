"""Sample weights w = w_dir * w_eff and the per-joint unit scale S."""

from __future__ import annotations

import numpy as np
import pytest

from gbds.learning.weights import sample_weight, unit_scale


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
