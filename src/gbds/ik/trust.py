"""The trust of a learned answer: the map-alone error expected at a target, from the run's own data near it.

A local linear map answers a target from its prototypes; each prototype p sits at a position c_p the robot
reached while learning and holds a posture o_p, its linear model's answer at c_p. The robot puts the
end-effector at x(clip(o_p)), so r_p = |x(clip(o_p)) - c_p| is the map's own error at that prototype,
measured once per solver with the robot (P forward kinematics, no query of the map). For a target x* the
raw score is

    s(x*) = r_p + |x* - c_p|,   p the prototype nearest to x*,

the error the map has where its data is, plus how far it extrapolates from there. Distances are in the
task space (positions [m]; with orientation the scaled coordinates, :class:`~gbds.robot.task_space.
TaskSpace`), the map's own metric.

**Calibration.** The score is turned into an expected error [m] on samples the run saw and held back: a
slice of the run's observed positions spread over the whole run (:data:`CALIBRATION_SAMPLES` at most),
each with its map-alone error |x(clip(g(x))) - x| measured with the robot. Sorted by score into
:data:`_BINS` bins of equal count, each bin gives a knot (its median score, its mean error), made
non-decreasing (pool-adjacent-violators); the expected error of a target is the knots' linear
interpolation at its score, the first knot's value below them and, beyond the last, that value plus the
score's excess (the score grows as the extrapolation does, by the same metres). A target then is
*trusted* when its expected error is within a tolerance (:data:`DEFAULT_TRUST_TOL`). docs/ik.md has the
measurements: how well the expected error predicts the error at random reachable targets, and what the
trusted / untrusted split means on panda and ur10.

The nearest prototype is found in a forest of k-d trees over the centres
(:func:`~gbds.learning.compiled.forest_nearest_row`): for a task space with orientation the map's own,
for positions one built here once per solver. :class:`MapTrust` keeps r_p and the knots only; a model file
stores both (:mod:`gbds.ik.model_file`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._numba import entry, helper
from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput
from gbds.learning.compiled import build_forest, forest_nearest_row
from gbds.robot.model import Robot

__all__ = [
    "CALIBRATION_SAMPLES",
    "DEFAULT_TRUST_TOL",
    "MapTrust",
    "TrustArrays",
    "expected_at",
    "expected_row",
    "held_back",
]

#: The expected map-alone error [m] up to which an answer is trusted (a target whose map answer is
#: expected within 5 cm: the map knows the region; beyond, it extrapolates or blends branches).
DEFAULT_TRUST_TOL = 0.05
#: The most held-back samples the calibration measures (one query and one FK each).
CALIBRATION_SAMPLES = 20_000
#: The calibration's bins (knots): 50 of 400 held-back samples each read poses' expected errors within
#: 10-20% of the mean error by quintile on panda, where 20 over-read them by up to 60% (docs/ik.md).
_BINS = 50


def held_back(count: int) -> NDArray[np.int64]:
    """The indices of the samples a run of ``count`` samples holds back for the calibration: at most
    :data:`CALIBRATION_SAMPLES`, evenly spread over the run (its regions early and late alike).

    Args:
        count: the run's samples.

    Returns:
        Sorted indices (M,).
    """
    m = min(count, CALIBRATION_SAMPLES)
    return np.unique(np.linspace(0, count - 1, m).astype(np.int64)) if m else np.empty(0, np.int64)


def _map_parts(learner: Any) -> tuple[FloatArray, FloatArray, int, NDArray[np.int64], FloatArray]:
    """A local linear map's centres' rows C (>= P, A), offsets rows F (>= P, n + ...), P, and its forest's
    rows (empty for k <= 3)."""
    arrays, P, _ = learner.kernel_arrays()
    C, F, _, _, kd_order, kd_rows, _ = arrays[1]
    return C, F, P, kd_order, kd_rows


def _task_distance(a: FloatArray, b: FloatArray) -> FloatArray:
    """|a - b| per row (N,) [m]: the distance of task vectors (N, k)."""
    return np.asarray(np.linalg.norm(a - b, axis=1))


def _monotone(values: FloatArray, weights: FloatArray) -> FloatArray:
    """The non-decreasing sequence nearest to ``values`` in weighted least squares (pool adjacent
    violators)."""
    blocks: list[list[float]] = []  # [value, weight, length]
    for v, w in zip(values.tolist(), weights.tolist(), strict=True):
        blocks.append([v, w, 1.0])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            v2, w2, n2 = blocks.pop()
            v1, w1, n1 = blocks.pop()
            blocks.append([(v1 * w1 + v2 * w2) / (w1 + w2), w1 + w2, n1 + n2])
    return np.concatenate([np.full(int(n), v) for v, _, n in blocks])


#: The trust as kernels take it (:meth:`MapTrust.kernel_arrays`): the map's centres' rows C (>= P, A), a
#: forest over them (kd_order, kd_rows), P, the prototypes' errors (P,), the knots (2, B) and the map's pad
#: (A zeros, :data:`~gbds.learning.compiled.LlmArrays`).
TrustArrays = tuple[FloatArray, NDArray[np.int64], FloatArray, int, FloatArray, FloatArray, tuple[float, ...]]


@helper
def expected_row(x: FloatArray, trust: TrustArrays, raw: bool) -> float:
    """The expected map-alone error of one target x (k,) [m] (the module's score through the knots), or
    with ``raw`` the score itself: for a compiled solve to call per target.

    Args:
        x: the target (k,), a task vector.
        trust: :meth:`MapTrust.kernel_arrays`.
        raw: the score r_p + |x - c_p| instead of the expected error.

    Returns:
        [m].
    """
    C, kd_order, kd_rows, P, _, _, pad = trust
    return expected_at(x, trust, forest_nearest_row(x, C, kd_order, kd_rows, P, pad), raw)


@helper
def expected_at(x: FloatArray, trust: TrustArrays, p: int, raw: bool) -> float:
    """:func:`expected_row` with the prototype nearest to x already found (a compiled solve's own search).

    Args:
        x: the target (k,), a task vector.
        trust: :meth:`MapTrust.kernel_arrays`.
        p: the prototype nearest to x (ties to the lower index).
        raw: the score r_p + |x - c_p| instead of the expected error.

    Returns:
        [m].
    """
    C, _, _, _, residuals, knots, _ = trust
    d2 = 0.0
    for a in range(x.shape[0]):
        d2 += (x[a] - C[p, a]) ** 2
    s = residuals[p] + math.sqrt(d2)
    m = knots.shape[1]
    if raw:
        return s
    if s <= knots[0, 0]:
        return knots[1, 0]
    if s >= knots[0, m - 1]:
        return knots[1, m - 1] + s - knots[0, m - 1]
    j = np.searchsorted(knots[0], s)
    t = (s - knots[0, j - 1]) / (knots[0, j] - knots[0, j - 1])
    return knots[1, j - 1] + t * (knots[1, j] - knots[1, j - 1])


@entry
def _trust_kernel(X: FloatArray, trust: TrustArrays, raw: bool, out: FloatArray) -> None:
    """out[i] = :func:`expected_row` of X[i]."""
    for i in range(X.shape[0]):
        out[i] = expected_row(X[i], trust, raw)


class MapTrust:
    """A local linear map's prototype errors and their calibration: the expected map-alone error of a
    target (see the module).

    Args:
        residuals: r_p per prototype (P,) [m], finite, >= 0.
        knots: the calibration (2, B): scores [m] non-decreasing, then expected errors [m] non-decreasing,
            B >= 1.
    """

    def __init__(self, residuals: ArrayLike, knots: ArrayLike) -> None:
        r = np.ascontiguousarray(residuals, dtype=np.float64)
        kn = np.ascontiguousarray(knots, dtype=np.float64)
        if r.ndim != 1 or not np.isfinite(r).all() or (r < 0).any():
            raise InvalidInput(f"residuals must be finite errors >= 0 (P,), got shape {r.shape}")
        if kn.ndim != 2 or kn.shape[0] != 2 or kn.shape[1] < 1 or not np.isfinite(kn).all():
            raise InvalidInput(f"knots must be finite (2, B) with B >= 1, got shape {kn.shape}")
        if (np.diff(kn, axis=1) < 0).any():
            raise InvalidInput("knots must be non-decreasing in score and in expected error")
        self.residuals: FloatArray = r
        self.knots: FloatArray = kn
        self._cached: tuple[tuple[int, int], TrustArrays] | None = None

    @classmethod
    def measure(cls, robot: Robot, learner: Any, held: FloatArray) -> MapTrust | None:
        """Measure a map's prototype errors with the robot and calibrate them on held-back samples.

        Args:
            robot: the robot the map was learned on.
            learner: the learned map (a local linear map: others have no prototypes to measure).
            held: observed task vectors the run held back (M, k), M >= 1.

        Returns:
            The trust, or None for a learner without prototypes or a map without any.
        """
        if not callable(getattr(learner, "kernel_arrays", None)) or len(held) == 0:
            return None
        C, F, P, _, _ = _map_parts(learner)
        if P == 0:
            return None
        k, n = robot.n_task, robot.n_joints
        centres = C[:P, :k]
        residuals = _task_distance(robot.fk_batch(robot.clip(F[:P, :n])), centres)
        scores = cls(residuals, np.zeros((2, 1)))._run(learner, held, raw=True)
        errors = _task_distance(robot.fk_batch(robot.clip(learner.predict_batch(held))), held)
        order = np.argsort(scores, kind="stable")
        bins = np.array_split(order, min(_BINS, len(order)))
        score = np.array([np.median(scores[b]) for b in bins])
        mean = _monotone(np.array([errors[b].mean() for b in bins]), np.array([len(b) for b in bins], float))
        return cls(residuals, np.vstack([np.maximum.accumulate(score), mean]))

    def expected_error(self, learner: Any, X: FloatArray) -> FloatArray:
        """The expected map-alone error of each target [m] (the calibrated score).

        Args:
            learner: the map these errors were measured on.
            X: targets (N, k), finite task vectors.

        Returns:
            (N,) [m].
        """
        return self._run(learner, X, raw=False)

    def _run(self, learner: Any, X: FloatArray, raw: bool) -> FloatArray:
        out = np.empty(len(X))
        _trust_kernel(np.ascontiguousarray(X), self.kernel_arrays(learner), raw, out)
        return out

    def kernel_arrays(self, learner: Any) -> TrustArrays:
        """The trust as kernels take it (:func:`expected_row`), kept while the map is this one and has as
        many prototypes (a map that grows reallocates its rows).

        Args:
            learner: the map these errors were measured on.

        Returns:
            The map's centres' rows, a forest over them (the map's own for k > 3, else one built here
            once), P, the prototypes' errors, the knots and the map's pad.
        """
        key = (id(learner), learner.n_prototypes)
        if self._cached is not None and self._cached[0] == key:
            return self._cached[1]
        C, _, P, kd_order, kd_rows = _map_parts(learner)
        if self.residuals.shape[0] != P:
            raise InvalidInput(f"the trust holds {self.residuals.shape[0]} prototypes' errors, the map {P}")
        if kd_order.shape[0] < P:  # positions: the map searches a grid, the trust a forest built once
            kd_order, kd_rows = np.zeros((P, 2), np.int64), np.zeros((P, C.shape[1] + 1))
            build_forest(C, kd_order, kd_rows, P)
        pad = learner.kernel_arrays()[0][4]
        self._cached = key, (C, kd_order, kd_rows, P, self.residuals, self.knots, pad)
        return self._cached[1]

    def __repr__(self) -> str:
        return f"MapTrust({self.residuals.size} prototypes, {self.knots.shape[1]} knots)"
