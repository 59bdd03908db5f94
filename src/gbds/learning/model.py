"""The interface of an inverse estimate g(x*): what the exploration loop calls, and its fast path.

Any online regressor from task positions x (k,) [m] to joint commands q (n,) [m, rad] that starts at the
home posture q_home and learns one weighted sample at a time can be the learner of a run:
:class:`InverseModel` is all the loop needs. A learner that also offers :class:`FastInverseModel`'s two
allocation-free methods is driven through them instead (the built-in local linear map does); the results
are the same, only the per-sample cost of Python argument checks is saved.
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
    def n_inputs(self) -> int:
        """k, the task-space dimension."""
        ...

    @property
    def n_outputs(self) -> int:
        """n, the number of joints."""
        ...

    def predict(self, x: ArrayLike) -> FloatArray:
        """g(x) (n,) for one target x (k,) [m]."""
        ...

    def predict_batch(self, X: ArrayLike) -> FloatArray:
        """g for each row of X (N, k) [m]: (N, n)."""
        ...

    def update(self, x: ArrayLike, q: ArrayLike, weight: float) -> None:
        """One learning step on the observed position x (k,) reached by the command q (n,), weight >= 0."""
        ...

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit, as arrays (scalars 0-d)."""
        ...

    @classmethod
    def from_state(cls, state: Mapping[str, ArrayLike]) -> Self:
        """The model that :meth:`state` described."""
        ...


@runtime_checkable
class FastInverseModel(InverseModel, Protocol):
    """An :class:`InverseModel` with the loop's allocation-free path (arguments valid by construction)."""

    def predict_into(self, x: FloatArray, out: FloatArray) -> FloatArray:
        """Write g(x) into ``out`` (float64, C-contiguous, (n,)) and return it."""
        ...

    def update_unchecked(self, x: FloatArray, q: FloatArray, weight: float) -> None:
        """:meth:`update` for C-contiguous float64 vectors and a float weight, without Python-side checks."""
        ...
