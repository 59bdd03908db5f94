"""ExploredRegion: the voxels a run's positions visited."""

from __future__ import annotations

import numpy as np
import pytest

from gbds import Robot
from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError
from gbds.ik.region import ExploredRegion
from gbds.voxels import occupied


def test_contains_the_visited_points_and_not_far_ones(planar20: Robot) -> None:
    x = planar20.fk_batch(planar20.sample(3000, 0))
    region = ExploredRegion.from_points(x, cell=0.1)
    assert region.k == 2 and region.cell == 0.1
    assert region.keys.dtype == np.int64
    assert np.array_equal(region.keys, np.unique(region.keys))
    assert np.array_equal(region.keys, occupied(x, 0.1))
    assert region.contains(x).all()
    far = x[:50] + np.array([10.0, -10.0])
    assert not region.contains(far).any()


def test_voxels_are_half_open_from_origin_zero() -> None:
    region = ExploredRegion.from_points([[0.05, 0.05, 0.05]], cell=0.1)
    inside = [[0.0, 0.0, 0.0], [0.0999, 0.0999, 0.0999]]
    outside = [[0.1, 0.05, 0.05], [-0.0001, 0.05, 0.05], [0.15, 0.05, 0.05]]
    assert region.contains(inside).tolist() == [True, True]
    assert region.contains(outside).tolist() == [False, False, False]


def test_points_beyond_the_key_range_are_not_explored() -> None:
    region = ExploredRegion.from_points([[0.0, 0.0]], cell=0.1)
    assert region.contains([[1e9, 0.0], [0.0, -1e9], [0.01, 0.01]]).tolist() == [False, False, True]


def test_empty_region_contains_nothing() -> None:
    region = ExploredRegion.from_points(np.empty((0, 3)))
    assert region.keys.size == 0 and region.k == 3
    assert not region.contains([[0.0, 0.0, 0.0]]).any()


def test_constructor_sorts_and_uniques_keys() -> None:
    region = ExploredRegion(np.array([5, 3, 5, 1]), 0.2, 1)
    assert region.keys.tolist() == [1, 3, 5] and region.keys.dtype == np.int64


def test_bad_input_names_the_argument() -> None:
    region = ExploredRegion.from_points([[0.0, 0.0]], cell=0.1)
    with pytest.raises(NonFiniteError, match="X"):
        region.contains([[np.nan, 0.0]])
    with pytest.raises(ShapeError, match="X"):
        region.contains([[0.0, 0.0, 0.0]])
    with pytest.raises(InvalidInput, match="cell"):
        ExploredRegion.from_points([[0.0, 0.0]], cell=0.0)
    with pytest.raises(ShapeError, match="x must have shape"):
        ExploredRegion.from_points([[0.0] * 4])
    with pytest.raises(NonFiniteError, match="x"):
        ExploredRegion.from_points([[np.inf, 0.0]])
    with pytest.raises(ShapeError, match="keys"):
        ExploredRegion(np.array([0.5]), 0.1, 2)
    with pytest.raises(InvalidInput, match="dimension|k"):
        ExploredRegion(np.array([1]), 0.1, 4)
