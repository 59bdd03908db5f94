"""The bucket distances in SIMD lanes: the bits of the scalar sum in axis order, for every entry."""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
import pytest
from numpy.typing import NDArray

from gbds.learning._llm_grid import BUCKET, _padded, _padded_wide
from gbds.learning._llm_lanes import _bucket_dist2


@numba.njit(cache=False)  # calls helpers, which have no Python wrapper, and takes one as an argument
def _lanes(slots: NDArray[np.float64], X: NDArray[np.float64], out: NDArray[np.float64], pad: Any) -> None:
    """out[r, b] = the BUCKET distances of bucket b to X[r] (padded by ``pad``), then the smallest."""
    for r in range(X.shape[0]):
        xs = pad(X[r])
        for b in range(slots.shape[0]):
            d2, low = _bucket_dist2(slots, b, xs)
            for t in range(len(d2)):
                out[r, b, t] = d2[t]
            out[r, b, len(d2)] = low


def _scalar(slots: NDArray[np.float64], x: NDArray[np.float64], a: int) -> NDArray[np.float64]:
    """|x - c_t|^2 per entry t, summed one axis after the other from 0, as _dist2 sums (Python floats)."""
    xs = list(x) + [0.0] * (a - len(x))
    out = np.empty((slots.shape[0], BUCKET))
    for b in range(slots.shape[0]):
        for t in range(BUCKET):
            s = 0.0
            for j in range(a):
                d = xs[j] - float(slots[b, j * BUCKET + t])
                s += d * d
            out[b, t] = s
    return out


@pytest.mark.parametrize("k", [1, 3, 4, 6])
def test_lanes_give_the_bits_of_the_scalar_sum(k: int) -> None:
    """Centres over twelve orders of magnitude and unused entries (+inf): every lane equals the scalar
    sum bit for bit (an FMA or a reordered sum would round differently), and the last column is the least."""
    rng = np.random.default_rng(k)
    a = 3 if k <= 3 else 6
    slots = rng.normal(size=(40, BUCKET * a)) * 10.0 ** rng.uniform(-6, 6, (40, BUCKET * a))
    for t in (BUCKET - 2, BUCKET - 1):  # the last two entries of bucket 3 unused
        slots[3, t::BUCKET] = np.inf
    slots[7, :] = np.inf  # a bucket with no entry
    X = rng.normal(size=(25, k)) * 10.0 ** rng.uniform(-3, 3, (25, k))
    out = np.empty((len(X), len(slots), BUCKET + 1))
    _lanes(slots, X, out, _padded if k <= 3 else _padded_wide)
    for r, x in enumerate(X):
        expected = _scalar(slots, x, a)
        np.testing.assert_array_equal(out[r, :, :BUCKET], expected)
        np.testing.assert_array_equal(out[r, :, BUCKET], expected.min(axis=1))
    assert np.isinf(out[:, 3, BUCKET - 2 : BUCKET]).all() and np.isfinite(out[:, 3, : BUCKET - 2]).all()
    assert np.isinf(out[:, 7, :]).all()
