"""A sparse occupancy grid of task space: voxel keys, occupied volume, coverage of a ground truth.

A voxel of edge ``cell`` [m] is the half-open box ``origin + cell * [c, c + 1)`` for integer cell
coordinates ``c = floor((p - origin) / cell)``. Its key packs the k <= 3 cell coordinates into one
int64, 21 bits per axis: ``key = sum((c_i + 2**20) << (21 * i))``. Each cell coordinate must lie in
``[-2**20, 2**20)``, i.e. points within about ``origin +- 1.05e6 * cell`` (+-10 km at 1 cm); points
outside raise :class:`InvalidInput`. The default origin is 0 on every axis, so keys computed from
different point sets (ground truth, exploration) are comparable.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._validation import as_matrix, as_vector, positive_float, task_dimension
from gbds.exceptions import InvalidInput, ShapeError

__all__ = [
    "CELL_RANGE",
    "KEY_BITS",
    "coverage",
    "coverage_curve",
    "key_coverage",
    "occupied",
    "samples_to_coverage",
    "voxel_centres",
    "voxel_keys",
    "voxel_volume",
]

_BITS = 21
_OFFSET = 1 << (_BITS - 1)
_MASK = (1 << _BITS) - 1
CELL_RANGE = (-_OFFSET, _OFFSET)
"""Half-open range of the integer cell coordinate on each axis."""
KEY_BITS = _BITS
"""The bits of a key per axis: axis a's cell coordinate, shifted by -CELL_RANGE[0], at bit KEY_BITS a."""

# Points per chunk: bounds the float temporaries of voxel_keys to a few tens of MB for any N.
_CHUNK = 1 << 20


def _check_origin(origin: ArrayLike | None, k: int) -> NDArray[np.float64]:
    if origin is None:
        return np.zeros(k)
    return as_vector(origin, k, "origin")


def _as_points(points: ArrayLike, name: str, k: int | None = None) -> NDArray[np.float64]:
    """``points`` as finite float64 (N, k), 1 <= k <= 3 (k taken from the array unless given)."""
    if k is None:
        try:
            shape = np.shape(points)
        except ValueError:  # ragged nested sequence: let as_matrix word the error
            shape = ()
        if len(shape) == 2 and not 1 <= shape[1] <= 3:
            raise ShapeError(f"{name} must have shape (N, k) with k in 1..3, got {shape}")
        k = shape[1] if len(shape) == 2 else 3
    return as_matrix(points, k, name)


def voxel_keys(points: ArrayLike, cell: float, origin: ArrayLike | None = None) -> NDArray[np.int64]:
    """The voxel key of each point.

    Args:
        points: positions (N, k) [m], k <= 3.
        cell: the voxel edge [m].
        origin: a corner of the grid (k,) [m] (default 0).

    Returns:
        int64 keys (N,).
    """
    pts = _as_points(points, "points")
    step = positive_float(cell, "cell", "m")
    orig = _check_origin(origin, pts.shape[1])
    keys = np.empty(len(pts), dtype=np.int64)
    for start in range(0, len(pts), _CHUNK):
        cells = np.floor((pts[start : start + _CHUNK] - orig) / step)
        bad = ~((cells >= -_OFFSET) & (cells < _OFFSET)).all(axis=1)
        if bad.any():
            row = start + int(np.flatnonzero(bad)[0])
            raise InvalidInput(
                f"point {row} {pts[row]} lies outside the voxel key range: cell coordinates must be in "
                f"[{CELL_RANGE[0]}, {CELL_RANGE[1]}) at cell {step} m from origin {orig}"
            )
        shifted = cells.astype(np.int64) + _OFFSET
        chunk_keys = shifted[:, 0].copy()
        for axis in range(1, pts.shape[1]):
            chunk_keys |= shifted[:, axis] << (_BITS * axis)
        keys[start : start + len(cells)] = chunk_keys
    return keys


def voxel_centres(
    keys: ArrayLike, cell: float, k: int = 3, origin: ArrayLike | None = None
) -> NDArray[np.float64]:
    """The centres of the voxels with the given keys: the inverse of :func:`voxel_keys`.

    Args:
        keys: voxel keys (M,).
        cell: the voxel edge [m].
        k: the task dimension.
        origin: a corner of the grid (k,) [m] (default 0).

    Returns:
        Centres (M, k) [m].
    """
    step = positive_float(cell, "cell", "m")
    dim = task_dimension(k)
    orig = _check_origin(origin, dim)
    arr = np.asarray(keys, dtype=np.int64).reshape(-1)
    cells = np.stack([((arr >> (_BITS * axis)) & _MASK) - _OFFSET for axis in range(dim)], axis=1)
    return orig + (cells + 0.5) * step


def occupied(points: ArrayLike, cell: float, origin: ArrayLike | None = None) -> NDArray[np.int64]:
    """The voxels that hold at least one of the points.

    Args:
        points: positions (N, k) [m].
        cell: the voxel edge [m].
        origin: a corner of the grid (k,) [m] (default 0).

    Returns:
        Their keys, sorted and unique.
    """
    return np.unique(voxel_keys(points, cell, origin))


def voxel_volume(points: ArrayLike, cell: float, origin: ArrayLike | None = None) -> float:
    """The occupied volume: the number of occupied voxels times ``cell**k``.

    Args:
        points: positions (N, k) [m].
        cell: the voxel edge [m].
        origin: a corner of the grid (k,) [m] (default 0).

    Returns:
        The volume [m^k] (m^3 for 3-D points).
    """
    pts = _as_points(points, "points")
    return float(occupied(pts, cell, origin).size * positive_float(cell, "cell", "m") ** pts.shape[1])


def coverage(
    visited_points: ArrayLike, truth_points: ArrayLike, cell: float, origin: ArrayLike | None = None
) -> float:
    """The fraction of the ground truth's occupied voxels that the visited points also occupy.

    Args:
        visited_points: positions a run reached (N, k) [m].
        truth_points: the ground truth's positions (M, k) [m] (motor babbling).
        cell: the voxel edge [m].
        origin: a corner of the grid (k,) [m] (default 0).

    Returns:
        The coverage, in [0, 1].
    """
    truth = _as_points(truth_points, "truth_points")
    visited = _as_points(visited_points, "visited_points", truth.shape[1])
    truth_keys = occupied(truth, cell, origin)
    if truth_keys.size == 0:
        raise InvalidInput("truth_points is empty: coverage of nothing is undefined")
    return key_coverage(occupied(visited, cell, origin), truth_keys)


def key_coverage(visited_keys: NDArray[np.int64], truth_keys: NDArray[np.int64]) -> float:
    """:func:`coverage` from voxel keys (for a ground truth voxelised once and measured against many runs).

    Args:
        visited_keys: the run's voxels, unique as :func:`occupied` gives them.
        truth_keys: the ground truth's voxels, likewise.

    Returns:
        The coverage, in [0, 1].
    """
    return float(np.isin(truth_keys, visited_keys, assume_unique=True).mean())


def _first_visits(
    visited_points: ArrayLike, truth_keys: NDArray[np.int64], cell: float, origin: ArrayLike | None
) -> tuple[NDArray[np.int64], int]:
    """The sorted index of the first point in each ground-truth voxel the points visit, and N."""
    if truth_keys.size == 0:
        raise InvalidInput("truth_keys is empty: coverage of nothing is undefined")
    keys = voxel_keys(visited_points, cell, origin)
    unique, first = np.unique(keys, return_index=True)
    return np.sort(first[np.isin(unique, truth_keys, assume_unique=True)]), keys.size


def coverage_curve(
    visited_points: ArrayLike,
    truth_keys: NDArray[np.int64],
    cell: float,
    budgets: ArrayLike,
    origin: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The coverage of the first b visited points for each budget b, from one pass over the points.

    Each ground-truth voxel counts from the index of the first point that falls in it, so the coverage
    of every prefix follows from the sorted first-visit indices: equal to :func:`key_coverage` of the
    prefix, at the cost of a single :func:`occupied`.

    Args:
        visited_points: positions a run reached, in sample order (N, k) [m].
        truth_keys: the ground truth's voxels, unique as :func:`occupied` gives them (non-empty).
        cell: the voxel edge [m].
        budgets: sample counts b (B,), each in 0..N.
        origin: a corner of the grid (k,) [m] (default 0).

    Returns:
        The coverage of ``visited_points[:b]`` for each b (B,), in [0, 1].
    """
    first, n = _first_visits(visited_points, truth_keys, cell, origin)
    b = np.asarray(budgets, dtype=np.int64).reshape(-1)
    if b.size and not (b.min() >= 0 and b.max() <= n):
        raise InvalidInput(f"budgets must lie in 0..{n} (the points given), got {b.tolist()}")
    # a voxel first visited at index i is covered by every prefix longer than i
    return np.searchsorted(first, b, side="left") / truth_keys.size


def samples_to_coverage(
    visited_points: ArrayLike,
    truth_keys: NDArray[np.int64],
    cell: float,
    levels: ArrayLike,
    origin: ArrayLike | None = None,
) -> list[int | None]:
    """How many of the visited points it took to reach each coverage level, exactly.

    Args:
        visited_points: positions a run reached, in sample order (N, k) [m].
        truth_keys: the ground truth's voxels, unique as :func:`occupied` gives them (non-empty).
        cell: the voxel edge [m].
        levels: coverage levels (L,), each in (0, 1].
        origin: a corner of the grid (k,) [m] (default 0).

    Returns:
        For each level, the smallest b with coverage of ``visited_points[:b]`` >= the level, or None when
        all N points do not reach it.
    """
    first, _ = _first_visits(visited_points, truth_keys, cell, origin)
    out: list[int | None] = []
    for level in np.asarray(levels, dtype=np.float64).reshape(-1):
        if not 0.0 < level <= 1.0:
            raise InvalidInput(f"coverage levels must lie in (0, 1], got {level!r}")
        need = int(np.ceil(level * truth_keys.size - 1e-9))  # voxels that make the level
        out.append(int(first[need - 1]) + 1 if need <= first.size else None)
    return out
