"""The forest of k-d trees that finds a k > 3 map's nearest prototype: exact, ties to the lowest index, and
the same whether grown one insertion at a time or rebuilt from the state."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from numpy.typing import NDArray

from gbds._hashgrid import EMPTY
from gbds.learning._llm_forest import BUFFER, LEAF, forest_nearest, new_forest, uses_forest
from gbds.learning._llm_grid import _padded_wide
from gbds.learning.local_linear_map import LocalLinearMap


def nearest_model(model: LocalLinearMap, X: NDArray[np.float64]) -> NDArray[np.float64]:
    """g(x) as the linear model of the prototype of smallest (squared distance, index), by brute force."""
    st = model.state()
    C, o, W, d = st["centres"], st["offsets"], st["slopes"], float(st["radius"])
    out = np.empty((len(X), model.n_joints))
    for r, x in enumerate(X):
        diff = x - C
        p = int(np.argmin((diff**2).sum(axis=1)))  # the first of equals: the lowest index
        out[r] = o[p] + W[p] @ (x - C[p]) / d
    return out


@numba.njit(cache=False)  # calls a helper, which has no Python wrapper
def _nearest_within(
    X: NDArray[np.float64],
    C: NDArray[np.float64],
    kd_order: NDArray[np.int64],
    kd_rows: NDArray[np.float64],
    P: int,
    bound2: NDArray[np.float64],
    out: NDArray[np.int64],
) -> None:
    """out[r] = the forest's nearest prototype to X[r], told it lies within squared distance bound2[r]."""
    for r in range(X.shape[0]):
        out[r] = forest_nearest(_padded_wide(X[r]), C, kd_order, kd_rows, P, EMPTY, bound2[r])


def test_only_maps_with_orientation_use_a_forest() -> None:
    assert [uses_forest(k) for k in range(1, 7)] == [False, False, False, True, True, True]
    order, rows = new_forest(10, 3)
    assert order.shape == (0, 2)
    order, rows = new_forest(10, 6)
    assert order.shape == (10, 2) and rows.shape == (10, 7)


@pytest.mark.parametrize("k", [4, 6])
def test_grown_forest_equals_the_rebuilt_one(k: int) -> None:
    """Insertions merge trees as they go; from_state builds them at once: the same rows, the same answers."""
    rng = np.random.default_rng(k)
    model = LocalLinearMap(np.zeros(3), k, initial_capacity=16)  # grows, copying the forest, several times
    for x in rng.uniform(0.0, 1.0, (2000, k)):
        model.update(x, rng.normal(size=3), 1.0)
    P = model.n_prototypes
    assert P > 5 * BUFFER and P % BUFFER != 0  # several trees and a part-filled buffer
    rebuilt = LocalLinearMap.from_state(model.state())
    np.testing.assert_array_equal(rebuilt._kd_order[:P], model._kd_order[:P])
    np.testing.assert_array_equal(rebuilt._kd_rows[:P], model._kd_rows[:P])
    far = rng.uniform(1.5, 3.0, (200, k))  # no prototype within the cutoff: the forest answers
    np.testing.assert_array_equal(model.predict_batch(far), rebuilt.predict_batch(far))
    np.testing.assert_allclose(model.predict_batch(far), nearest_model(model, far), rtol=1e-12, atol=1e-12)


def test_every_tree_row_is_a_prototype_once_and_splits_its_range() -> None:
    """Each tree is a permutation of its range, and every split row bounds its two halves."""
    rng = np.random.default_rng(7)
    model = LocalLinearMap(np.zeros(2), 6)
    for x in rng.uniform(0.0, 1.0, (1500, 6)):
        model.update(x, rng.normal(size=2), 0.5)
    P = model.n_prototypes
    order, rows = model._kd_order, model._kd_rows
    trees, lo, ranges = P // BUFFER, 0, []
    for bit in range(62, -1, -1):
        if (trees >> bit) & 1:
            ranges.append((lo, lo + (BUFFER << bit)))
            lo += BUFFER << bit
    assert len(ranges) >= 2
    for lo, hi in ranges:
        assert sorted(order[lo:hi, 0]) == list(range(lo, hi))
        np.testing.assert_array_equal(rows[lo:hi, :6], model.centres[order[lo:hi, 0]])
        stack = [(lo, hi)]
        while stack:
            s, e = stack.pop()
            if e - s <= LEAF:
                continue
            m = (s + e) // 2
            axis, value = order[m, 1], rows[m, 6]
            assert (rows[s:m, axis] <= value).all() and (rows[m:e, axis] >= value).all()
            stack += [(s, m), (m, e)]


def test_ties_go_to_the_lowest_index_in_trees_and_buffer() -> None:
    """Twelve prototypes exactly as far from the origin, inserted among others: the first one answers."""
    rng = np.random.default_rng(3)
    model = LocalLinearMap(np.zeros(2), 6)
    ring = [sign * 0.5 * np.eye(6)[j] for j in (5, 2, 0, 4, 1, 3) for sign in (1.0, -1.0)]
    filler = iter(rng.uniform(2.0, 3.0, (5000, 6)))
    for x in ring:  # spread over the first trees and the buffer, each before up to 60 far prototypes
        for _ in range(int(rng.integers(0, 60))):
            model.update(next(filler), rng.normal(size=2), 1.0)
        model.update(x, rng.normal(size=2), 1.0)
    assert model.n_prototypes > 2 * BUFFER
    origin = np.zeros((1, 6))
    np.testing.assert_array_equal(model.predict_batch(origin), nearest_model(model, origin))
    first = int(np.flatnonzero((np.abs(model.centres) == 0.5).any(axis=1))[0])
    st = model.state()
    np.testing.assert_array_equal(
        model.predict(origin[0]),
        st["offsets"][first] + st["slopes"][first] @ (-st["centres"][first]) / model.radius,
    )


def test_lattice_with_equal_coordinates_matches_brute_force() -> None:
    """Many equal values on every split axis (a lattice 0.06 m apart): the selection still splits exactly."""
    rng = np.random.default_rng(5)
    model = LocalLinearMap(np.zeros(2), 4)
    axes = np.arange(6) * 0.06
    lattice = np.stack(np.meshgrid(axes, axes, axes, axes, indexing="ij"), axis=-1).reshape(-1, 4)
    for x in lattice[rng.permutation(len(lattice))]:
        model.update(x, rng.normal(size=2), 1.0)
    assert model.n_prototypes == len(lattice)
    Q = rng.uniform(-0.5, 0.8, (300, 4))
    gap2 = np.min(((Q[:, None, :] - lattice[None]) ** 2).sum(axis=2), axis=1)
    Q = Q[gap2 > (model.cutoff * model.radius) ** 2]
    assert len(Q) > 100
    np.testing.assert_allclose(model.predict_batch(Q), nearest_model(model, Q), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("k", [5, 6])
def test_queries_inside_the_cloud_match_brute_force(k: int) -> None:
    """Queries among the prototypes, none within the cutoff: the search goes far on one axis after another,
    where a box bound that counted an axis twice would prune the nearest prototype."""
    rng = np.random.default_rng(11 + k)
    model = LocalLinearMap(np.zeros(3), k, radius=0.01)  # 2000 prototypes about 0.3 apart in 6-D
    for x in rng.uniform(0.0, 1.0, (2000, k)):
        model.update(x, rng.normal(size=3), 1.0)
    assert model.n_prototypes == 2000
    Q = rng.uniform(0.0, 1.0, (1000, k))
    gap2 = np.min(((Q[:, None, :] - model.centres[None]) ** 2).sum(axis=2), axis=1)
    assert (gap2 > (model.cutoff * model.radius) ** 2).all()  # the forest answers every query
    np.testing.assert_allclose(model.predict_batch(Q), nearest_model(model, Q), rtol=1e-12, atol=1e-12)


def test_a_bound_just_above_the_nearest_still_finds_it() -> None:
    """Told only that the nearest prototype lies within its distance (+1e-9), the search must not prune its
    box: the trees are deep enough (6000 prototypes in 4-D) that their paths split each axis several times,
    so a box bound that overestimated on any path would lose it."""
    rng = np.random.default_rng(2)
    model = LocalLinearMap(np.zeros(2), 4, radius=0.002)
    for x in rng.uniform(0.0, 1.0, (6000, 4)):
        model.update(x, rng.normal(size=2), 1.0)
    P = model.n_prototypes
    assert P == 6000
    Q = rng.normal(0.5, 0.4, (2000, 4))
    d2 = ((Q[:, None, :] - model.centres[None]) ** 2).sum(axis=2)
    out = np.empty(len(Q), dtype=np.int64)
    _nearest_within(Q, model._C, model._kd_order, model._kd_rows, P, d2.min(axis=1) * (1 + 1e-9), out)
    np.testing.assert_array_equal(out, d2.argmin(axis=1))
