"""The sparse occupancy grid: keys, centres, occupied volume, coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gbds.exceptions import GbdsError, InvalidInput, NonFiniteError, ShapeError
from gbds.voxels import (
    CELL_RANGE,
    coverage,
    coverage_curve,
    key_coverage,
    occupied,
    samples_to_coverage,
    voxel_centres,
    voxel_keys,
    voxel_volume,
)


def cells_of(points: np.ndarray, size: float) -> set[tuple[int, ...]]:
    """Occupied cells computed independently of the key packing."""
    return {tuple(math.floor(v / size) for v in p) for p in points.tolist()}


@pytest.fixture(scope="module")
def cloud() -> np.ndarray:
    return np.random.default_rng(3).normal(0.0, 0.4, (20_000, 3))


def test_keys_pack_cells() -> None:
    # cells (0, 1, -1) and (2, 0, 0) at 0.1 m
    keys = voxel_keys([[0.05, 0.15, -0.05], [0.2501, 0.0, 0.0999]], 0.1)
    offset = 1 << 20
    assert keys.dtype == np.int64
    assert keys[0] == offset + ((offset + 1) << 21) + ((offset - 1) << 42)
    assert keys[1] == offset + 2 + (offset << 21) + (offset << 42)


def test_keys_equal_iff_same_cell(cloud: np.ndarray) -> None:
    keys = voxel_keys(cloud, 0.1)
    cells = np.floor(cloud / 0.1).astype(np.int64)
    _, key_groups = np.unique(keys, return_inverse=True)
    _, cell_groups = np.unique(cells, axis=0, return_inverse=True)
    # same partition of the points
    pairs = set(zip(key_groups.tolist(), cell_groups.ravel().tolist(), strict=True))
    assert len(pairs) == len(set(key_groups.tolist())) == len(set(cell_groups.ravel().tolist()))


def test_centres_invert_keys_with_origin(cloud: np.ndarray) -> None:
    origin = [0.013, -0.2, 5.0]
    keys = occupied(cloud, 0.07, origin)
    centres = voxel_centres(keys, 0.07, 3, origin)
    assert np.array_equal(voxel_keys(centres, 0.07, origin), keys)
    # a centre is half a voxel above its cell's lower corner
    corner = np.floor((cloud[:1] - origin) / 0.07) * 0.07 + origin
    assert np.allclose(voxel_centres(voxel_keys(cloud[:1], 0.07, origin), 0.07, 3, origin), corner + 0.035)


def test_keys_range_is_enforced() -> None:
    lo, hi = CELL_RANGE
    size = 0.5  # exact in binary: the bounds are hit exactly
    inside = np.array([[lo * size, (hi - 0.5) * size, 0.0]])
    assert voxel_centres(voxel_keys(inside, size), size)[0, 0] == pytest.approx((lo + 0.5) * size)
    for outside in ([[(lo - 1) * size, 0.0, 0.0]], [[0.0, 0.0, hi * size]]):
        with pytest.raises(InvalidInput, match="outside the voxel key range"):
            voxel_keys(outside, size)


def test_keys_in_chunks_match_small_batches() -> None:
    points = np.random.default_rng(0).uniform(-3.0, 3.0, ((1 << 20) + 4321, 3))  # more than one chunk
    keys = voxel_keys(points, 0.05)
    tail = voxel_keys(points[-10_000:], 0.05)
    assert np.array_equal(keys[-10_000:], tail)
    with pytest.raises(InvalidInput, match="point 1048580"):
        points[1_048_580] = 1e9
        voxel_keys(points, 0.05)


def test_occupied_and_volume(cloud: np.ndarray) -> None:
    keys = occupied(cloud, 0.1)
    assert np.all(np.diff(keys) > 0)
    assert keys.size == len(cells_of(cloud, 0.1))
    assert voxel_volume(cloud, 0.1) == pytest.approx(keys.size * 1e-3)
    # eight octants of the unit cube at 0.5 m: 1 m^3; 2-D points give m^2
    unit = np.random.default_rng(1).random((1000, 3))
    assert voxel_volume(unit, 0.5) == pytest.approx(1.0)
    assert voxel_volume(unit[:, :2], 0.25) == pytest.approx(1.0)


def test_coverage_of_half_the_points(cloud: np.ndarray) -> None:
    half = cloud[::2]
    truth = cells_of(cloud, 0.1)
    expected = len(truth & cells_of(half, 0.1)) / len(truth)
    assert 0.3 < expected < 0.95  # the test is not trivial
    assert coverage(half, cloud, 0.1) == pytest.approx(expected, abs=1e-15)
    assert coverage(cloud, cloud, 0.1) == 1.0
    assert coverage(cloud + 100.0, cloud, 0.1) == 0.0
    assert coverage(np.empty((0, 3)), cloud, 0.1) == 0.0


@pytest.mark.parametrize("k", [1, 2])
def test_lower_dimensions(k: int, cloud: np.ndarray) -> None:
    points = cloud[:, :k]
    keys = occupied(points, 0.1)
    assert keys.size == len(cells_of(points, 0.1))
    centres = voxel_centres(keys, 0.1, k=k)
    assert centres.shape == (keys.size, k)
    assert np.array_equal(voxel_keys(centres, 0.1), keys)
    assert voxel_volume(points, 0.1) == pytest.approx(keys.size * 0.1**k)


def test_bad_input() -> None:
    good = np.zeros((5, 3))
    cases = [
        (ShapeError, lambda: voxel_keys(np.zeros((5, 4)), 0.1)),
        (ShapeError, lambda: voxel_keys(np.zeros(5), 0.1)),
        (ShapeError, lambda: voxel_keys(good, 0.1, origin=[0.0, 0.0])),
        (NonFiniteError, lambda: voxel_keys([[0.0, np.nan, 0.0]], 0.1)),
        (InvalidInput, lambda: voxel_keys(good, 0.0)),
        (InvalidInput, lambda: voxel_keys(good, -1.0)),
        (InvalidInput, lambda: voxel_keys(good, np.inf)),
        (InvalidInput, lambda: occupied(good, "big")),  # type: ignore[arg-type]
        (InvalidInput, lambda: coverage(good, np.empty((0, 3)), 0.1)),
        (ShapeError, lambda: coverage(np.zeros((5, 2)), good, 0.1)),
        (InvalidInput, lambda: voxel_centres([0], 0.1, k=4)),
        (InvalidInput, lambda: voxel_centres([0], np.nan)),
        (InvalidInput, lambda: voxel_keys([[1e9, 0.0, 0.0]], 0.1)),
    ]
    for error, call in cases:
        with pytest.raises(error) as info:
            call()
        assert isinstance(info.value, GbdsError)


def test_coverage_curve_equals_coverage_of_each_prefix(cloud: np.ndarray) -> None:
    truth = occupied(np.random.default_rng(4).normal(0.0, 0.5, (5_000, 3)), 0.1)
    budgets = [0, 1, 10, 333, 5_000, 20_000]
    curve = coverage_curve(cloud, truth, 0.1, budgets)
    expected = [key_coverage(occupied(cloud[:b], 0.1), truth) if b else 0.0 for b in budgets]
    np.testing.assert_allclose(curve, expected, rtol=0, atol=1e-15)
    assert np.all(np.diff(curve) >= 0)


def test_coverage_curve_refuses_budgets_beyond_the_points(cloud: np.ndarray) -> None:
    truth = occupied(cloud, 0.1)
    with pytest.raises(InvalidInput):
        coverage_curve(cloud[:10], truth, 0.1, [11])


def test_samples_to_coverage_is_the_first_prefix_that_reaches_each_level(cloud: np.ndarray) -> None:
    truth = occupied(cloud[::3], 0.1)
    levels = [0.5, 0.9, 1.0]
    needed = samples_to_coverage(cloud, truth, 0.1, levels)
    for level, n in zip(levels, needed, strict=True):
        assert n is not None
        assert key_coverage(occupied(cloud[:n], 0.1), truth) >= level
        assert key_coverage(occupied(cloud[: n - 1], 0.1), truth) < level
    assert samples_to_coverage(cloud[:100], truth, 0.1, [0.99]) == [None]  # never reached
