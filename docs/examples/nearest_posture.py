"""A learner of your own, in one file: the posture of the nearest sample seen, moved towards each new one.

Samples x (k,) [m] more than ``spacing`` from every stored one are stored with their posture q (n,);
a sample near a stored one pulls that posture towards its own by ``rate * weight``. g(x*) is the posture
of the stored sample nearest x* (q_home before the first). A zeroth-order map: much coarser than the local
linear map, but every part of the interface a run needs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


class NearestPosture:
    """g(x*) = the posture of the stored sample nearest x*.

    Args:
        q_home: the home posture (n,) [rad, m], the answer before any sample (supplied by the run).
        n_task: k, the task dimension (supplied by the run).
        spacing: a sample farther than this [m] from every stored one is stored.
        rate: how far a near sample pulls the stored posture, times its weight.
    """

    def __init__(self, q_home: ArrayLike, n_task: int, spacing: float = 0.03, rate: float = 0.5) -> None:
        self.q_home = np.array(q_home, dtype=np.float64)
        self.spacing, self.rate = float(spacing), float(rate)
        self.X = np.zeros((0, int(n_task)))
        self.Q = np.zeros((0, self.q_home.size))

    @property
    def n_task(self) -> int:
        """k."""
        return int(self.X.shape[1])

    @property
    def n_joints(self) -> int:
        """n."""
        return int(self.q_home.size)

    def _nearest(self, x: NDArray[np.float64]) -> tuple[int, float]:
        d2 = np.sum((self.X - x) ** 2, axis=1)
        i = int(np.argmin(d2))
        return i, float(d2[i])

    def predict(self, x: ArrayLike) -> NDArray[np.float64]:
        """g(x) (n,) for one target x (k,) [m]."""
        x = np.asarray(x, dtype=np.float64)
        return self.q_home.copy() if len(self.X) == 0 else self.Q[self._nearest(x)[0]].copy()

    def predict_batch(self, X: ArrayLike) -> NDArray[np.float64]:
        """g(x) (N, n) for many targets (N, k) [m]."""
        return np.array([self.predict(x) for x in np.asarray(X, dtype=np.float64)]).reshape(-1, self.n_joints)

    def update(self, x: ArrayLike, q: ArrayLike, weight: float) -> None:
        """Learn one weighted sample: x (k,) [m] reached by q (n,)."""
        x, q = np.asarray(x, dtype=np.float64), np.asarray(q, dtype=np.float64)
        if len(self.X) and (near := self._nearest(x))[1] <= self.spacing**2:
            self.Q[near[0]] += min(1.0, self.rate * weight) * (q - self.Q[near[0]])
        else:
            self.X, self.Q = np.vstack([self.X, x]), np.vstack([self.Q, q])

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit, as arrays."""
        return {
            "q_home": self.q_home,
            "X": self.X,
            "Q": self.Q,
            "params": np.array([self.spacing, self.rate]),
        }

    @classmethod
    def from_state(cls, state: Mapping[str, ArrayLike]) -> NearestPosture:
        """The learner a :meth:`state` describes."""
        X, params = np.asarray(state["X"], dtype=np.float64), np.asarray(state["params"], dtype=np.float64)
        learner = cls(state["q_home"], X.shape[1], spacing=float(params[0]), rate=float(params[1]))
        learner.X, learner.Q = X, np.asarray(state["Q"], dtype=np.float64)
        return learner
