"""The region of task space a run explored: the voxels its observed positions visited.

A target is *explored* when its voxel (:mod:`gbds.voxels`, origin 0, edge ``cell``) holds at least one
position the robot reached while learning: there the learned map has data; elsewhere it extrapolates.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._typing import IntArray
from gbds._validation import as_matrix, positive_float, task_dimension
from gbds.exceptions import ShapeError
from gbds.voxels import CELL_RANGE, occupied, voxel_keys

__all__ = ["DEFAULT_CELL", "ExploredRegion"]

#: The voxel edge [m] of a run's explored region.
DEFAULT_CELL = 0.1


class ExploredRegion:
    """The visited voxels of a k-dimensional task space.

    Args:
        keys: the visited voxels' keys (:func:`gbds.voxels.voxel_keys`); kept sorted and unique.
        cell: the voxel edge [m].
        k: the task dimension (1 to 3).
    """

    def __init__(self, keys: ArrayLike, cell: float, k: int) -> None:
        arr = np.asarray(keys)
        if arr.ndim != 1 or not (arr.size == 0 or np.issubdtype(arr.dtype, np.integer)):
            raise ShapeError(
                f"keys must be a vector of integer voxel keys, got {arr.dtype} shape {arr.shape}"
            )
        self.keys: IntArray = np.unique(arr.astype(np.int64))
        self.cell = positive_float(cell, "cell", "m")
        self.k = task_dimension(k)

    @classmethod
    def from_points(cls, x: ArrayLike, cell: float = DEFAULT_CELL) -> ExploredRegion:
        """The region the positions visited.

        Args:
            x: visited positions (N, k) [m], k from 1 to 3.
            cell: the voxel edge [m].

        Returns:
            The region of their voxels.
        """
        shape = np.shape(x)
        if len(shape) != 2 or not 1 <= shape[1] <= 3:
            raise ShapeError(f"x must have shape (N, k) with k in 1..3, got {shape}")
        pts = as_matrix(x, shape[1], "x")
        return cls(occupied(pts, cell), cell, pts.shape[1])

    @property
    def size(self) -> int:
        """The number of visited voxels."""
        return int(self.keys.size)

    def contains(self, X: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point's voxel was visited.

        Args:
            X: points (N, k) [m], finite (points beyond the voxel key range are not explored).

        Returns:
            A bool (N,).
        """
        pts = as_matrix(X, self.k, "X")
        cells = np.floor(pts / self.cell)
        inside = ((cells >= CELL_RANGE[0]) & (cells < CELL_RANGE[1])).all(axis=1)
        out = np.zeros(len(pts), dtype=bool)
        if self.keys.size and inside.any():
            keys = voxel_keys(pts[inside], self.cell)
            where = np.minimum(np.searchsorted(self.keys, keys), self.keys.size - 1)
            out[inside] = self.keys[where] == keys
        return out

    def __repr__(self) -> str:
        return f"ExploredRegion({self.size} voxels of {self.cell} m, k={self.k})"
