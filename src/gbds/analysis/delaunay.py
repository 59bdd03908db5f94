"""Delaunay tetrahedralisation of one tile: a numba Bowyer-Watson insertion with Qhull as the fallback.

The insertion costs a fraction of Qhull's time per point (docs/performance.md). Points are inserted in a
biased randomised order (BRIO: rounds of doubling size, each sorted along a Morton curve) inside a large
enclosing tetrahedron. The enclosing vertices change only tetrahedra near the hull, whose circumspheres are
huge: a tetrahedron of circumradius < R (R < 10 x the extent of the points) is Delaunay among the
points plus the 4 far vertices iff among the points alone. Predicates are plain floating point;
whenever round-off could make an insertion invalid (the cavity of a point not star-shaped from it,
a walk that does not end) the kernel gives up and the tile goes to Qhull, so the output is always a
valid triangulation.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray
from gbds.analysis._bw_kernel import BW_OK, Int32Array, bowyer_watson

__all__ = ["Engine", "Int32Array", "spans_volume", "tetrahedralise"]

#: How a tile is triangulated: the numba insertion (falling back to Qhull) or Qhull alone.
Engine = Literal["numba", "qhull"]


def spans_volume(points: FloatArray) -> bool:
    """Whether the points are not all on one plane (nor line, nor point).

    Args:
        points: the cloud (N, 3) [m].

    Returns:
        True when they span a volume (N >= 4 and the covariance is not rank deficient).
    """
    if len(points) < 4:
        return False
    spread = np.linalg.eigvalsh(np.cov(points.T))
    return bool(spread[0] > 1e-24 * spread[-1])


# -- the insertion order and the entry points ----------------------------------------------------------


def _brio_order(points: FloatArray) -> NDArray[np.intp]:
    """Insertion order: random rounds of doubling size, each along a Morton curve (10 bits per axis)."""
    span = float(np.ptp(points, axis=0).max())
    cells = ((points - points.min(axis=0)) * (1023.0 / span)).astype(np.int64)
    key = np.zeros(len(points), dtype=np.int64)
    for bit in range(10):
        for axis in range(3):
            key |= ((cells[:, axis] >> bit) & 1) << (3 * bit + axis)
    shuffled = np.random.default_rng(0).permutation(len(points))  # fixed: results are reproducible
    rounds = []
    end = len(points)
    while end > 0:
        start = end // 2 if end > 1000 else 0
        part = shuffled[start:end]
        rounds.append(part[np.argsort(key[part], kind="stable")])
        end = start
    return np.concatenate(rounds[::-1])


def _delaunay_bw(points: FloatArray) -> tuple[Int32Array, Int32Array] | None:
    """(simplices, neighbours) of the (n, 3) points as scipy's Delaunay gives them (up to the
    hull-region tetrahedra), or None when the floating-point insertion gave up."""
    order = _brio_order(points)
    lo, hi = points.min(axis=0), points.max(axis=0)
    enclosing = (lo + hi) / 2.0 + 50.0 * float((hi - lo).max()) * np.array(
        [[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]]
    )
    enclosing[[2, 3]] = enclosing[[3, 2]]  # positively oriented
    simplices, neighbours, status = bowyer_watson(np.concatenate([points[order], enclosing]))
    if status != BW_OK:
        return None
    return order.astype(np.int32)[simplices], neighbours


def tetrahedralise(points: FloatArray, radius: float, engine: Engine) -> tuple[Int32Array, Int32Array]:
    """Delaunay tetrahedralisation of one tile, exact for the tetrahedra of circumradius < ``radius``.

    The numba insertion is used when asked for and ``radius`` is below 10 x the extent of the points;
    Qhull (on the points centred at 0) otherwise, and whenever the insertion gave up.

    Args:
        points: the tile's cloud (n, 3) [m], spanning a volume (see :func:`spans_volume`).
        radius: the alpha radius R [m]: only tetrahedra of smaller circumradius need be Delaunay.
        engine: "numba" (the insertion, with Qhull as the fallback) or "qhull".

    Returns:
        The tetrahedra (M, 4), indices into ``points``, and their neighbours (M, 4) (row j: across the
        face opposite vertex j, -1 on the hull), as scipy's ``Delaunay.simplices`` and ``.neighbors``.
    """
    # The enclosing vertices lie 87 x the extent L away from the points, beyond every circumsphere of
    # radius < R through points when 2 R + L < 87 L: kept tetrahedra are then the same as Qhull's.
    near = radius < 10.0 * float(np.ptp(points, axis=0).max())
    found = _delaunay_bw(points) if engine == "numba" and near else None
    if found is None:
        # Qhull's lifted coordinate |x|^2 loses the shape's detail far from the origin (a unit cube
        # 1e4 m away already changes its result): triangulate the points centred at 0.
        from scipy.spatial import Delaunay  # imported here: see gbds.analysis.alpha_shape

        tri = Delaunay(points - (points.min(axis=0) + points.max(axis=0)) / 2.0)
        found = tri.simplices, tri.neighbors
        del tri  # its equations array is larger than the simplices
    return found
