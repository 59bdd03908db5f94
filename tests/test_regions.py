"""Regions of task space: a full region splits at its goals' median along their widest spread, its
interest follows competence progress, and its state round-trips."""

from __future__ import annotations

import numpy as np
import pytest

from gbds import CorruptRun
from gbds.exploration import Regions


def test_a_full_region_splits_along_the_widest_spread_at_the_median() -> None:
    regions = Regions(3, max_goals=10, window=4)
    rng = np.random.default_rng(0)
    goals = rng.uniform([-1.0, -0.1, 0.0], [1.0, 0.1, 0.1], (11, 3))  # widest in x
    for g in goals:
        regions.add(0, g, -0.1)
    assert len(regions) == 2
    cut = float(np.median(goals[:, 0]))
    assert regions.hi[0, 0] == cut == regions.lo[1, 0]
    assert np.isinf(regions.lo[0, 0]) and np.isinf(regions.hi[1, 0])
    assert np.isinf(regions.lo[:, 1:]).all() and np.isinf(regions.hi[:, 1:]).all()
    _, _, box = regions.goals()
    assert np.array_equal(box, (goals[:, 0] >= cut).astype(int))
    assert regions.counts.tolist() == [5, 6] and regions.counts.sum() == regions.n_goals


def test_interest_is_the_competence_progress_over_the_window() -> None:
    regions = Regions(2, max_goals=1000, window=4)
    for _ in range(4):
        regions.add(0, np.zeros(2), -0.3)  # no progress
    assert regions.interest[0] == 0.0
    for c in (-0.3, -0.3, -0.1, -0.1):  # the newer half is 0.2 m better
        regions.add(0, np.zeros(2), c)
    assert regions.interest[0] == pytest.approx(0.2)
    for c in (-0.1, -0.1):  # mastered: the progress fades out of the window
        regions.add(0, np.zeros(2), c)
    assert regions.interest[0] == 0.0


def test_split_regions_keep_their_own_recent_competences() -> None:
    regions = Regions(1, max_goals=4, window=2)
    for x, c in ((-1.0, -0.5), (-0.9, -0.1), (1.0, -0.2), (1.1, -0.2), (1.2, -0.2)):
        regions.add(0, np.array([x]), c)
    assert len(regions) == 2
    assert regions.interest.tolist() == pytest.approx([0.4, 0.0])  # left improved, right did not


def test_regions_state_round_trip_and_refusal() -> None:
    regions = Regions(3, max_goals=5, window=4)
    rng = np.random.default_rng(1)
    for _ in range(40):
        regions.add(0, rng.normal(size=3), -abs(rng.normal()))
    other = Regions(3, max_goals=5, window=4)
    other.set_state(regions.state())
    for key, value in regions.state().items():
        assert np.array_equal(value, other.state()[key]), key
    bad = regions.state()
    bad["box"] = bad["box"] + 100
    with pytest.raises(CorruptRun):
        other.set_state(bad)
