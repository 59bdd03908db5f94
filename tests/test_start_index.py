"""The learned inverse's index of the prototypes: the exact K nearest, ties to the lower index."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from gbds._typing import FloatArray, IntArray
from gbds.ik._start_index import StartIndex, nearest_prototypes, start_index


@numba.njit(cache=False)  # calls a helper, which has no Python wrapper
def _search(X: FloatArray, index: StartIndex, found: IntArray, dist2: FloatArray, counts: IntArray) -> None:
    for i in range(X.shape[0]):
        counts[i] = nearest_prototypes(X[i], index, found[i], dist2[i])


def search(X: FloatArray, index: StartIndex, K: int) -> tuple[IntArray, FloatArray, IntArray]:
    found, dist2 = np.full((len(X), K), -1, np.int64), np.full((len(X), K), np.nan)
    counts = np.zeros(len(X), np.int64)
    _search(X, index, found, dist2, counts)
    return found, dist2, counts


def by_hand(X: FloatArray, C: FloatArray, K: int) -> tuple[IntArray, FloatArray]:
    """The K nearest by brute force, the squared distances summed axis by axis as the search sums them."""
    d2 = np.zeros((len(X), len(C)))
    for j in range(X.shape[1]):
        d2 += (X[:, None, j] - C[None, :, j]) ** 2
    order = np.lexsort((np.broadcast_to(np.arange(len(C)), d2.shape), d2), axis=1)[:, :K]
    return order, np.take_along_axis(d2, order, axis=1)


@pytest.mark.parametrize("k", [2, 3, 6])
def test_the_k_nearest_are_exact_with_ties_to_the_lower_index(k: int) -> None:
    rng = np.random.default_rng(k)
    P = 3000
    C = np.zeros((P, 3 if k <= 3 else 6))
    C[:, :k] = rng.normal(size=(P, k)) * [1.0, 0.5, 0.2, 0.3, 0.3, 0.3][:k]
    C[200:300] = C[:100]  # equal centres: the lower index first
    near = rng.normal(size=(200, k)) * 0.5
    far = rng.normal(size=(50, k)) * 20.0  # far from every centre, where a search visits the most
    X = np.vstack([near, far, C[:20, :k], C[150:170, :k] + 1e-9])
    found, dist2, counts = search(X, start_index(C, P), 4)
    order, expected = by_hand(X, C[:, :k], 4)
    assert (counts == 4).all()
    np.testing.assert_array_equal(found, order)
    np.testing.assert_array_equal(dist2, expected)
    assert (found[250:270, 0] == np.arange(20)).all() and (found[250:270, 1] == np.arange(200, 220)).all()


def test_fewer_prototypes_than_asked_and_none() -> None:
    C = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    found, dist2, counts = search(np.array([[0.9, 0.1, 0.0]]), start_index(C, 3), 5)
    assert counts[0] == 3 and list(found[0, :3]) == [1, 0, 2]
    np.testing.assert_allclose(dist2[0, :3], [0.02, 0.82, 4.42])
    _, _, counts = search(np.array([[0.9, 0.1, 0.0]]), start_index(C, 0), 2)
    assert counts[0] == 0
