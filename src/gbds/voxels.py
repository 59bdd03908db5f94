"""A sparse occupancy grid of task space: voxel keys, occupied volume, coverage of a ground truth.

A voxel of edge ``size`` [m] is the half-open cell ``origin + size * [c, c + 1)`` for integer cell
coordinates ``c = floor((p - origin) / size)``. Its key packs the k <= 3 cell coordinates into one
int64, 21 bits per axis: ``key = sum((c_i + 2**20) << (21 * i))``. Each cell coordinate must lie in
``[-2**20, 2**20)``, i.e. points within about ``origin +- 1.05e6 * size`` (+-10 km at 1 cm); points
outside raise :class:`InvalidInput`. The default origin is 0 on every axis, so keys computed from
different point sets (ground truth, exploration) are comparable.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._validation import as_matrix, as_vector
from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError

_Point = Sequence[float] | NDArray[np.floating]

__all__ = [
    "CELL_RANGE",
    "OccupancyGrid",
    "coverage",
    "key_coverage",
    "occupied",
    "voxel_centres",
    "voxel_keys",
    "voxel_volume",
]

_BITS = 21
_OFFSET = 1 << (_BITS - 1)
_MASK = (1 << _BITS) - 1
CELL_RANGE = (-_OFFSET, _OFFSET)
"""Half-open range of the integer cell coordinate on each axis."""

# Points per chunk: bounds the float temporaries of voxel_keys to a few tens of MB for any N.
_CHUNK = 1 << 20


def _check_size(size: float) -> float:
    try:
        value = float(size)
    except (TypeError, ValueError):
        raise InvalidInput(f"voxel size must be a number [m], got {size!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise InvalidInput(f"voxel size must be finite and > 0 [m], got {size!r}")
    return value


def _check_k(k: int) -> int:
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 1 <= k <= 3:
        raise InvalidInput(f"task dimension k must be 1, 2 or 3, got {k!r}")
    return int(k)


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


def voxel_keys(points: ArrayLike, size: float, origin: ArrayLike | None = None) -> NDArray[np.int64]:
    """Voxel key of each of the (N, k) points [m] for voxels of edge ``size`` [m]: int64 (N,)."""
    pts = _as_points(points, "points")
    step = _check_size(size)
    orig = _check_origin(origin, pts.shape[1])
    keys = np.empty(len(pts), dtype=np.int64)
    for start in range(0, len(pts), _CHUNK):
        cells = np.floor((pts[start : start + _CHUNK] - orig) / step)
        bad = ~((cells >= -_OFFSET) & (cells < _OFFSET)).all(axis=1)
        if bad.any():
            row = start + int(np.flatnonzero(bad)[0])
            raise InvalidInput(
                f"point {row} {pts[row]} lies outside the voxel key range: cell coordinates must be in "
                f"[{CELL_RANGE[0]}, {CELL_RANGE[1]}) at size {step} m from origin {orig}"
            )
        shifted = cells.astype(np.int64) + _OFFSET
        chunk_keys = shifted[:, 0].copy()
        for axis in range(1, pts.shape[1]):
            chunk_keys |= shifted[:, axis] << (_BITS * axis)
        keys[start : start + len(cells)] = chunk_keys
    return keys


def voxel_centres(
    keys: ArrayLike, size: float, k: int = 3, origin: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Centres [m] of the voxels with the given keys: (M, k), the inverse of :func:`voxel_keys`."""
    step = _check_size(size)
    dim = _check_k(k)
    orig = _check_origin(origin, dim)
    arr = np.asarray(keys, dtype=np.int64).reshape(-1)
    cells = np.stack([((arr >> (_BITS * axis)) & _MASK) - _OFFSET for axis in range(dim)], axis=1)
    return orig + (cells + 0.5) * step


def occupied(points: ArrayLike, size: float, origin: ArrayLike | None = None) -> NDArray[np.int64]:
    """Sorted unique keys of the voxels of edge ``size`` [m] that hold at least one of the points."""
    return np.unique(voxel_keys(points, size, origin))


def voxel_volume(points: ArrayLike, size: float, origin: ArrayLike | None = None) -> float:
    """Occupied volume [m^k] (m^3 for 3-D points): number of occupied voxels times ``size**k``."""
    pts = _as_points(points, "points")
    return float(occupied(pts, size, origin).size * _check_size(size) ** pts.shape[1])


def coverage(
    visited_points: ArrayLike, truth_points: ArrayLike, size: float, origin: ArrayLike | None = None
) -> float:
    """Fraction in [0, 1] of the ground truth's occupied voxels that the visited points also occupy."""
    truth = _as_points(truth_points, "truth_points")
    visited = _as_points(visited_points, "visited_points", truth.shape[1])
    truth_keys = occupied(truth, size, origin)
    if truth_keys.size == 0:
        raise InvalidInput("truth_points is empty: coverage of nothing is undefined")
    return key_coverage(occupied(visited, size, origin), truth_keys)


def key_coverage(visited_keys: NDArray[np.int64], truth_keys: NDArray[np.int64]) -> float:
    """:func:`coverage` from voxel keys, each array unique as :func:`occupied` gives them (for a ground
    truth voxelised once and measured against many runs)."""
    return float(np.isin(truth_keys, visited_keys, assume_unique=True).mean())


class OccupancyGrid:
    """The set of voxels of edge ``size`` [m] visited so far in k-D task space, grown point by point.

    Keys are those of :func:`voxel_keys` with the same ``origin`` (computed here with plain float math,
    which is the same IEEE arithmetic, so the two always agree), kept in a Python set so that one
    :meth:`add` from an exploration loop costs about a microsecond.
    """

    __slots__ = ("_keys", "_origin3", "_pad", "_pad_key", "_size", "k", "origin", "size")

    def __init__(self, size: float, k: int = 3, origin: ArrayLike | None = None) -> None:
        self.size = _check_size(size)
        self.k = _check_k(k)
        self.origin = _check_origin(origin, self.k)
        self._size = self.size
        self._pad = (0.0,) * (3 - self.k)
        self._origin3 = (*(float(v) for v in self.origin), *self._pad)
        self._pad_key = sum(_OFFSET << (_BITS * axis) for axis in range(self.k, 3))
        self._keys: set[int] = set()

    def key(self, point: _Point) -> int:
        """Voxel key of one point (k,) [m]."""
        # Unrolled over 3 axes (k < 3 padded with zeros whose constant contribution is subtracted):
        # a Python loop over the axes would triple the cost of add() in an exploration loop.
        coords: Sequence[float] = point.tolist() if isinstance(point, np.ndarray) else point
        try:
            x, y, z = (*coords, *self._pad)
        except (TypeError, ValueError):
            raise ShapeError(f"point must have shape ({self.k},), got {point!r}") from None
        ox, oy, oz = self._origin3
        size = self._size
        try:
            a = math.floor((x - ox) / size) + _OFFSET
            b = math.floor((y - oy) / size) + _OFFSET
            c = math.floor((z - oz) / size) + _OFFSET
        except TypeError:
            raise ShapeError(f"point must be a sequence of {self.k} numbers, got {point!r}") from None
        except (ValueError, OverflowError):  # floor of NaN / inf
            raise NonFiniteError(f"point holds NaN or inf: {point!r}") from None
        if not (0 <= a <= _MASK and 0 <= b <= _MASK and 0 <= c <= _MASK):
            raise InvalidInput(
                f"point {point!r} lies outside the voxel key range at size {size} m from origin {self.origin}"
            )
        return (a | b << _BITS | c << (2 * _BITS)) - self._pad_key

    def add(self, point: _Point) -> bool:
        """Mark the voxel of ``point`` (k,) [m] visited; True when it was not visited before."""
        key = self.key(point)
        if key in self._keys:
            return False
        self._keys.add(key)
        return True

    def add_batch(self, points: ArrayLike) -> int:
        """Mark the voxels of (N, k) points [m] visited; returns the number of newly visited voxels."""
        keys = voxel_keys(_as_points(points, "points", self.k), self.size, self.origin)
        before = len(self._keys)
        self._keys.update(np.unique(keys).tolist())
        return len(self._keys) - before

    def __contains__(self, point: object) -> bool:
        return self.key(point) in self._keys  # type: ignore[arg-type]  # a non-point raises ShapeError

    def __len__(self) -> int:
        return len(self._keys)

    @property
    def count(self) -> int:
        """Number of visited voxels."""
        return len(self._keys)

    @property
    def volume(self) -> float:
        """Visited volume [m^k]: count times ``size**k``."""
        return len(self._keys) * self.size**self.k

    def keys(self) -> NDArray[np.int64]:
        """Sorted keys of the visited voxels, comparable with :func:`occupied`."""
        return np.sort(np.fromiter(self._keys, dtype=np.int64, count=len(self._keys)))

    def centres(self) -> NDArray[np.float64]:
        """Centres [m] of the visited voxels, (count, k), in key order."""
        return voxel_centres(self.keys(), self.size, self.k, self.origin)

    def __repr__(self) -> str:
        return f"OccupancyGrid(size={self.size}, k={self.k}, count={self.count})"
