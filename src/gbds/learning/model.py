"""The interface of an inverse estimate g(x*): what the exploration loop calls, and its fast path.

Any online regressor from task positions x (k,) [m] to joint commands q (n,) [m, rad] that starts at the
home posture q_home and learns one weighted sample at a time can be the learner of a run:
:class:`InverseModel` is all the loop needs. A learner that also offers :class:`FastInverseModel`'s two
allocation-free methods ``predict_into`` and ``update_unchecked`` is driven through them instead (the
built-in :class:`~gbds.learning.local_linear_map.LocalLinearMap` is); the results are the same, only the
per-sample cost of Python argument checks is saved.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, Self, runtime_checkable

from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray

__all__ = ["FastInverseModel", "InverseModel"]


@runtime_checkable
class InverseModel(Protocol):
    """An online regressor x (k,) -> q (n,), the inverse estimate g(x*) of Goal Babbling."""

    @property
    def n_task(self) -> int:
        """k, the task-space dimension."""
        ...

    @property
    def n_joints(self) -> int:
        """n, the number of joints."""
        ...

    def predict(self, x: ArrayLike) -> FloatArray:
        """g(x) for one target.

        Args:
            x: target x* (k,) [m].

        Returns:
            The command g(x) (n,) [rad or m], a new array.
        """
        ...

    def predict_batch(self, X: ArrayLike) -> FloatArray:
        """g for many targets at once (the same values as :meth:`predict` row by row).

        Args:
            X: targets x* (N, k) [m], one per row.

        Returns:
            The commands (N, n) [rad or m], row r = g(X[r]).
        """
        ...

    def update(self, x: ArrayLike, q: ArrayLike, weight: float) -> None:
        """One learning step on an observed sample.

        Args:
            x: the observed position (k,) [m] that the command reached.
            q: the command (n,) [rad or m].
            weight: the sample weight w >= 0 (see :func:`gbds.learning.weights.sample_weight`).
        """
        ...

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            Arrays by name (scalars as 0-d arrays), as a checkpoint stores them.
        """
        ...

    @classmethod
    def from_state(cls, state: Mapping[str, ArrayLike]) -> Self:
        """The model that :meth:`state` described.

        Args:
            state: what :meth:`state` returned.

        Returns:
            A model that continues exactly as the recorded one would.
        """
        ...


@runtime_checkable
class FastInverseModel(InverseModel, Protocol):
    """An :class:`InverseModel` with the loop's allocation-free path (arguments valid by construction)."""

    def predict_into(self, x: FloatArray, out: FloatArray) -> FloatArray:
        """Write g(x) into ``out`` and return it, allocating nothing.

        Args:
            x: target x* (k,) [m], a C-contiguous float64 array.
            out: a writable, C-contiguous float64 array (n,), overwritten with g(x) [rad or m].

        Returns:
            ``out``.
        """
        ...

    def update_unchecked(self, x: FloatArray, q: FloatArray, weight: float) -> None:
        """:meth:`update` without Python-side checks of its arguments.

        Args:
            x: the observed position (k,) [m], a C-contiguous float64 array.
            q: the command (n,) [rad or m], a C-contiguous float64 array.
            weight: the sample weight w >= 0, a float.
        """
        ...
