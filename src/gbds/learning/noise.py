"""Exploratory noise E_t(x*) = A_t x~ + b_t, a random linear function of the target that drifts, and the
per-joint noise weights w of the paper's eq. 3 (Noise Scaling): q_t = g(x*_t) + E_t(x*_t) * w.

x~ = (x* - centre) / scale makes sigma mean the same for every robot size. Entries of A (n, k) and
b (n,) start N(0, sigma^2) and drift after each use, A <- nu (A + sigma_delta N(0, 1)) with
nu = sqrt(sigma^2 / (sigma^2 + sigma_delta^2)), so their variance stays sigma^2.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from gbds._numba import entry
from gbds._typing import FloatArray
from gbds._validation import as_vector
from gbds.exceptions import InvalidInput

__all__ = ["ExplorationNoise"]

#: Normal variates drawn per refill: one draw of many is far cheaper than one call per sample.
_BLOCK = 1024


@entry
def _perturb(
    q: FloatArray,
    x_star: FloatArray,
    A: FloatArray,
    b: FloatArray,
    vectors: FloatArray,
    params: FloatArray,
    normals: FloatArray,
) -> None:
    """q += (A x~ + b) * w clipped to [lower, upper], then one drift step of A and b with ``normals``.

    vectors (4, max(n, k)): rows centre, w, lower, upper; params: 1/scale, nu, sigma_delta (packed:
    numba's call overhead grows with the number of arguments, and this runs once per sample).
    """
    n, k = A.shape
    inv_scale, nu, sigma_delta = params[0], params[1], params[2]
    for i in range(n):
        e = b[i]
        for j in range(k):
            e += A[i, j] * (x_star[j] - vectors[0, j]) * inv_scale
        v = q[i] + e * vectors[1, i]
        q[i] = min(max(v, vectors[2, i]), vectors[3, i])
    m = 0
    for i in range(n):
        for j in range(k):
            A[i, j] = nu * (A[i, j] + sigma_delta * normals[m])
            m += 1
    for i in range(n):
        b[i] = nu * (b[i] + sigma_delta * normals[m])
        m += 1


class ExplorationNoise:
    """The drifting random-linear noise for n joints and k task axes, with noise weights w (n,).

    sigma, sigma_delta: in joint units ([rad] or [m]) per unit of x~; scale [m]: the target offset that
    counts as one unit; lower, upper (n,): the joint limits commands are clipped to.
    """

    def __init__(
        self,
        n_joints: int,
        n_task: int,
        sigma: float = 0.05,
        sigma_delta: float = 0.02,
        weights: ArrayLike | None = None,
        centre: ArrayLike | None = None,
        scale: float = 0.3,
        rng: np.random.Generator | int | None = None,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
    ) -> None:
        if not (sigma >= 0 and sigma_delta >= 0 and scale > 0):
            raise InvalidInput(
                f"need sigma >= 0, sigma_delta >= 0, scale > 0; got {sigma}, {sigma_delta}, {scale}"
            )
        self.n_joints, self.n_task = n_joints, n_task
        self.sigma, self.sigma_delta, self.scale = float(sigma), float(sigma_delta), float(scale)
        self.weights = np.ones(n_joints) if weights is None else as_vector(weights, n_joints, "noise weights")
        if (self.weights < 0).any():
            raise InvalidInput(f"noise weights must be >= 0, got {self.weights}")
        self.centre = np.zeros(n_task) if centre is None else as_vector(centre, n_task, "noise centre")
        total = sigma**2 + sigma_delta**2
        self.nu = float(np.sqrt(sigma**2 / total)) if total > 0 else 1.0
        self.rng = np.random.default_rng(rng)
        self.A = (
            self.rng.normal(0.0, sigma, (n_joints, n_task)) if sigma > 0 else np.zeros((n_joints, n_task))
        )
        self.b = self.rng.normal(0.0, sigma, n_joints) if sigma > 0 else np.zeros(n_joints)
        self._width = n_joints * n_task + n_joints
        self._vectors = np.zeros((4, max(n_joints, n_task)))
        self._vectors[0, :n_task] = self.centre
        self._vectors[1, :n_joints] = self.weights
        self._vectors[2, :n_joints] = -np.inf if lower is None else as_vector(lower, n_joints, "lower")
        self._vectors[3, :n_joints] = np.inf if upper is None else as_vector(upper, n_joints, "upper")
        self._params = np.array([1.0 / self.scale, self.nu, self.sigma_delta])
        self._normals = np.empty((0, self._width))
        self._next = 0

    def perturb_into(self, x_star: FloatArray, q: FloatArray) -> None:
        """q (n,) <- clip(q + E_t(x*) * w, lower, upper) for the target x* (k,), then drift E.

        Both arrays float64 and contiguous. The command is clipped to the joint limits here, where it is
        formed, to save the inner loop a separate call.
        """
        if self._next == len(self._normals):
            self._normals = self.rng.standard_normal((_BLOCK, self._width))
            self._next = 0
        _perturb(q, x_star, self.A, self.b, self._vectors, self._params, self._normals[self._next])
        self._next += 1

    def value(self, x_star: ArrayLike) -> FloatArray:
        """E_t(x*) * w (n,) without drifting (for inspection)."""
        x = as_vector(x_star, self.n_task, "x*")
        return (self.A @ ((x - self.centre) / self.scale) + self.b) * self.weights

    def state(self) -> dict[str, Any]:
        """Everything needed to continue bit for bit (arrays and a JSON string)."""
        return {
            "A": self.A.copy(),
            "b": self.b.copy(),
            "normals": self._normals.copy(),
            "next": np.array(self._next),
            "rng": np.array(json.dumps(self.rng.bit_generator.state)),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        self.A = np.array(state["A"], dtype=np.float64)
        self.b = np.array(state["b"], dtype=np.float64)
        self._normals = np.array(state["normals"], dtype=np.float64).reshape(-1, self._width)
        self._next = int(state["next"])
        self.rng.bit_generator.state = json.loads(str(state["rng"]))
