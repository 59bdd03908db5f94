"""Exploratory noise E_t(x*) = A_t x~ + b_t, a random linear function of the target that drifts, and the
per-joint noise weights w of the paper's eq. 3 (Noise Scaling): q_t = g(x*_t) + E_t(x*_t) * w.

x~ = (x* - centre) / scale makes sigma mean the same for every robot size. Entries of A (n, k) and
b (n,) start N(0, sigma^2) and drift after each use, A <- nu (A + sigma_delta N(0, 1)) with
nu = sqrt(sigma^2 / (sigma^2 + sigma_delta^2)), so their variance stays sigma^2.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._numba import entry
from gbds._state import rng_state, set_rng_state
from gbds._typing import FloatArray, IntArray
from gbds._validation import as_float, as_vector
from gbds.exceptions import InvalidInput

__all__ = ["ExplorationNoise"]

#: Normal variates drawn per refill: one draw of many is far cheaper than one call per sample.
_BLOCK = 1024
#: The noise as kernels take it (:meth:`ExplorationNoise.kernel_arrays`): (A (n, k), b (n,), vectors,
#: params, normals (rows, n k + n), [next row]).
NoiseArrays = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, IntArray]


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
    """The drifting random-linear noise E_t for n joints and k task axes, with noise weights w (n,).

    The defaults are the run's (docs/protocol.md).

    Args:
        n_joints: n, the number of joints.
        n_task: k, the task-space dimension.
        sigma: standard deviation of the entries of A and b [rad or m per unit of x~], >= 0.
        sigma_delta: drift per use [rad or m per unit of x~], >= 0.
        weights: noise weights w (n,), >= 0 (default: all 1).
        centre: the target that maps to x~ = 0 (k,) [m] (default: the origin; runs use the home position).
        scale: the target offset that counts as one unit of x~ [m], > 0.
        rng: the random generator, or a seed for a new one.
        lower: joint lower limits (n,) [rad or m] the commands are clipped to (default: none).
        upper: joint upper limits (n,) [rad or m] (default: none).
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
        for name, value in (("sigma", sigma), ("sigma_delta", sigma_delta)):
            if not as_float(value, name) >= 0:  # also refuses NaN
                raise InvalidInput(f"{name} must be >= 0, got {value!r}")
        if not as_float(scale, "noise scale") > 0:
            raise InvalidInput(f"the noise scale must be > 0 [m], got {scale!r}")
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
        """q <- clip(q + E_t(x*) * w, lower, upper), then drift E one step.

        The command is clipped to the joint limits here, where it is formed, to save the inner loop a
        separate call.

        Args:
            x_star: the target x* (k,) [m], a contiguous float64 array.
            q: the command g(x*) (n,) [rad or m], a contiguous float64 array, perturbed in place.
        """
        if self._next == len(self._normals):
            self._normals = self.rng.standard_normal((_BLOCK, self._width))
            self._next = 0
        _perturb(q, x_star, self.A, self.b, self._vectors, self._params, self._normals[self._next])
        self._next += 1

    def value(self, x_star: ArrayLike) -> FloatArray:
        """The current noise at a target, without drifting (for inspection).

        Args:
            x_star: the target x* (k,) [m].

        Returns:
            E_t(x*) * w (n,) [rad or m], before clipping.
        """
        x = as_vector(x_star, self.n_task, "x*")
        return (self.A @ ((x - self.centre) / self.scale) + self.b) * self.weights

    def kernel_arrays(self) -> NoiseArrays:
        """The noise as the compiled loop's kernels take it (A and b its own, changed in place).

        Returns:
            (A (n, k), b (n,), the centre, weights and limits, [1 / scale, nu, sigma_delta], the pre-drawn
            normals (rows, n k + n), [the next row]).
        """
        nxt = np.array([self._next], dtype=np.int64)
        return self.A, self.b, self._vectors, self._params, self._normals, nxt

    def set_draws(self, normals: FloatArray, next_row: int) -> None:
        """Take the pre-drawn normals a kernel left (a refill, perhaps) and the next row to use.

        Args:
            normals: the rows of normal variates (rows, n k + n).
            next_row: the next row.
        """
        self._normals, self._next = normals, int(next_row)

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            A (n, k), b (n,), the pre-drawn normal variates ``normals`` (rows, n k + n), the index ``next``
            of the next row (0-d) and the generator's state ``rng`` (0-d JSON string).
        """
        return {
            "A": self.A.copy(),
            "b": self.b.copy(),
            "normals": self._normals.copy(),
            "next": np.array(self._next),
            "rng": rng_state(self.rng),
        }

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Continue from what :meth:`state` returned (the other parameters stay as constructed).

        Args:
            state: the arrays of :meth:`state`.
        """
        self.A = np.array(state["A"], dtype=np.float64)
        self.b = np.array(state["b"], dtype=np.float64)
        self._normals = np.array(state["normals"], dtype=np.float64).reshape(-1, self._width)
        self._next = int(state["next"])
        set_rng_state(self.rng, state["rng"])
