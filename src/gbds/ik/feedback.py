"""Model-free refinement: the robot as a black box (command q, observe x), from the learned answer.

The setting Goal Babbling exists for: a robot without an accurate kinematic model. From a start posture
q_0 (first the map's answer clip(g(x*))) the refinement probes each joint once by a small step h (n robot
steps: the columns of a forward Jacobian estimate, J[:, c] = (x(q_0 + h e_c) - x_0) / h), then takes
damped least-squares steps on that estimate with the joint limits clamped
(:func:`gbds.ik._dls_kernel.clamped_step`) and corrects it after every step from the motion it observed
(Broyden's update, J += (dx - J dq) dq^T / |dq|^2). A step that does not bring a target closer is not
kept and raises that target's damping (Levenberg-Marquardt), so no error grows; after
:data:`REPROBE_AFTER` such steps in a row the estimate has drifted from the robot, and the joints are
probed again at the best posture so far. Every command counts as a robot step, the probes included.

A start gets n + :data:`START_ROOM` robot steps; a target it leaves unreached moves on to the next start
(:func:`neighbour_starts`: the home posture, then the map's answers at targets displaced around x*, which
reach other solution branches than the map's own answer), within the target's whole budget, and the
closest posture of all its starts is kept.

A task space with orientation (k = 6) is refined the same way on the task vectors the robot reports: the
black box observes x, and "closer" is the task-space distance. For a pose the difference of two reports
is taken on the rotations they stand for, (p_a - p_b, s log3(R_a R_b^T)), the geometric error, not the
difference of rotation vectors (which bends away from it far from the target and jumps at pi from
R_ref); the probes estimate the Jacobian of that difference, so a pose target anywhere is in reach. A
target stops once reached in both position and angle (:mod:`gbds.ik.errors`).

The map's own slopes were tried first as the Jacobian estimate (no probes): the responsibility-weighted
blend of the prototypes' W_p / d is a poor estimate of dg/dx where the map is least accurate, exactly
where refinement is needed (docs/ik.md has the figures).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry
from gbds._typing import FloatArray, IntArray
from gbds.ik._dls_kernel import dls_steps_kernel
from gbds.ik.errors import reached
from gbds.robot.model import Robot
from gbds.robot.task_kernels import KIND_POSE, exp3, log3
from gbds.robot.task_space import TaskSpace

__all__ = [
    "DEFAULT_PROBE",
    "NEIGHBOURS",
    "NEIGHBOUR_OFFSET",
    "REPROBE_AFTER",
    "START_ROOM",
    "feedback_refine",
    "neighbour_starts",
]

#: The probing step h [rad; m for prismatic joints]: large enough for a real robot's position sensing
#: (about 5 mm of hand motion on COMAN), small enough for a local estimate.
DEFAULT_PROBE = 1e-2
#: The robot steps a start gets after its n probes (re-probes count against them).
START_ROOM = 40
#: Rejected steps in a row after which the Jacobian is probed again.
REPROBE_AFTER = 2
#: The map's answers at displaced targets tried as starts after home (:func:`neighbour_starts`).
NEIGHBOURS = 4
#: The j-th displaced target lies j * this [m] from x* on every coordinate of the task space (in a random
#: direction, the same for every target).
NEIGHBOUR_OFFSET = 0.05
#: The seed of the displacements' directions.
_NEIGHBOUR_SEED = 25

#: The tolerances of a target: the position [m] and the angle [rad].
Tolerances = tuple[float, float]


@entry
def _difference(A: FloatArray, B: FloatArray, kind: int, scale: float, out: FloatArray) -> None:
    """out = A - B per row for task vectors (N, k); for a pose its orientation part s log3(R_a R_b^T)."""
    out[:] = A - B
    if kind != KIND_POSE:
        return
    Ra, Rb, D = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for i in range(A.shape[0]):
        exp3(A[i, 3] / scale, A[i, 4] / scale, A[i, 5] / scale, Ra)
        exp3(B[i, 3] / scale, B[i, 4] / scale, B[i, 5] / scale, Rb)
        for a in range(3):
            for b in range(3):
                D[a, b] = Ra[a, 0] * Rb[b, 0] + Ra[a, 1] * Rb[b, 1] + Ra[a, 2] * Rb[b, 2]
        log3(D, out[i], 3, scale)


def _diff(space: TaskSpace, A: FloatArray, B: FloatArray) -> FloatArray:
    """The task-space difference A - B (N, k) of reports (see the module)."""
    out = np.empty(np.broadcast_shapes(A.shape, B.shape))
    kind, scale = space.path_arguments
    _difference(
        np.ascontiguousarray(np.broadcast_to(A, out.shape)),
        np.ascontiguousarray(np.broadcast_to(B, out.shape)),
        kind,
        scale,
        out,
    )
    return out


def neighbour_starts(robot: Robot, predict: Callable[[FloatArray], FloatArray], X: FloatArray) -> FloatArray:
    """The further starts of :func:`feedback_refine` after the map's answer: the home posture, then the
    map's answers clip(g(x* + j h u_j)), j = 1..:data:`NEIGHBOURS`, h = :data:`NEIGHBOUR_OFFSET`, u_j unit
    directions of the task space drawn once (the same for every target: an answer does not depend on the
    others).

    Args:
        robot: the robot (its home posture and limits).
        predict: the map, task vectors (N, k) -> postures (N, n).
        X: the targets (N, k).

    Returns:
        The starts (1 + NEIGHBOURS, N, n) [m, rad].
    """
    u = np.random.default_rng(_NEIGHBOUR_SEED).normal(size=(NEIGHBOURS, X.shape[1]))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    shifted = X[None] + NEIGHBOUR_OFFSET * np.arange(1, NEIGHBOURS + 1)[:, None, None] * u[:, None, :]
    answers = robot.clip(predict(shifted.reshape(-1, X.shape[1]))).reshape(NEIGHBOURS, len(X), -1)
    return np.concatenate([np.broadcast_to(robot.home, (1, *answers.shape[1:])), answers])


def feedback_refine(
    robot: Robot,
    X: FloatArray,
    Q0: FloatArray,
    tol: float,
    max_steps: int,
    damping: float,
    max_joint_step: float,
    angle_tol: float,
    probe: float = DEFAULT_PROBE,
    predict: Callable[[FloatArray], FloatArray] | None = None,
) -> tuple[FloatArray, IntArray]:
    """Refine start postures towards their targets with the robot as a black box.

    Args:
        robot: the robot, used only through ``fk_batch`` (the commanded postures' observed positions)
            and its joint limits.
        X: targets (N, k), task vectors, finite.
        Q0: start postures (N, n) [m, rad], within the limits.
        tol: the position error [m] at which a target stops (with its angle error within
            ``angle_tol``), > 0.
        max_steps: the most robot steps per target (probes included), over all its starts; fewer than
            n + 1 leaves the start postures as they are.
        damping: the starting lambda^2 [m^2] of the least-squares steps.
        max_joint_step: the largest change of one joint in a step [rad; m].
        angle_tol: the angle error [rad] at which a target stops (orientation tasks).
        probe: the probing step h [rad; m].
        predict: the map (task vectors (N, k) -> postures (N, n)), asked for the further starts of the
            targets Q0 leaves unreached (:func:`neighbour_starts`; None: Q0 alone). Moving the robot to
            a further start is one robot step.

    Returns:
        (Q, steps): the closest posture of each target (N, n) and the robot steps taken (N,).
    """
    n, space = robot.n_joints, robot.task_space
    tolerances = (tol, angle_tol)
    Q, x = Q0.copy(), robot.fk_batch(Q0)
    distance = np.linalg.norm(_diff(space, x, X), axis=1)
    steps = np.zeros(len(X), dtype=np.int64)
    todo = _unreached(space, x, X, tolerances)
    # (the targets, their start postures, whether this is Q0: the robot is there already, no step to move)
    starts: list[tuple[IntArray, FloatArray, bool]] = [(np.arange(len(X)), Q0, True)]
    while starts:
        among, S, first = starts.pop(0)
        fits = todo[among] & (steps[among] + n + (0 if first else 1) < max_steps)
        rows, S = among[fits], S[fits]
        if rows.size == 0:
            continue
        xs = x[rows] if first else robot.fk_batch(S)
        steps[rows] += 0 if first else 1
        budget = np.minimum(max_steps - steps[rows], n + START_ROOM)
        q, xq, taken = _from_start(
            robot, X[rows], S, xs, budget, (damping, max_joint_step, probe), tolerances
        )
        steps[rows] += taken
        d = np.linalg.norm(_diff(space, xq, X[rows]), axis=1)
        better = d < distance[rows]
        kept = rows[better]
        Q[kept], x[kept], distance[kept] = q[better], xq[better], d[better]
        todo[rows] = _unreached(space, x[rows], X[rows], tolerances)
        if first and predict is not None:
            left = rows[todo[rows] & (steps[rows] + n + 1 < max_steps)]
            starts = (
                [(left, S, False) for S in neighbour_starts(robot, predict, X[left])] if left.size else []
            )
    return Q, steps


def _from_start(
    robot: Robot,
    X: FloatArray,
    Q0: FloatArray,
    x0: FloatArray,
    budget: IntArray,
    settings: tuple[float, float, float],
    tolerances: Tolerances,
) -> tuple[FloatArray, FloatArray, IntArray]:
    """One start per target (see the module), Q0 where the robot reported x0, within ``budget`` robot
    steps each (N,): the closest postures (N, n), what the robot reported there (N, k) and the steps
    taken (N,)."""
    damping, max_joint_step, h = settings
    n, space = robot.n_joints, robot.task_space
    best_q, best_x = Q0.copy(), x0.copy()
    best = np.linalg.norm(_diff(space, best_x, X), axis=1)
    steps = np.zeros(len(X), dtype=np.int64)
    todo = _unreached(space, best_x, X, tolerances)
    J = np.zeros((len(X), X.shape[1], n))
    stale = np.ones(len(X), dtype=bool)
    lam, rejected = np.full(len(X), damping), np.zeros(len(X), dtype=np.int64)
    while True:
        p = np.flatnonzero(todo & stale)
        todo[p[steps[p] + n >= budget[p]]] = False  # no room left for probes and a step
        p = p[steps[p] + n < budget[p]]
        if p.size:
            J[p] = _probe(robot, best_q[p], best_x[p], h)
            steps[p] += n
            stale[p], lam[p], rejected[p] = False, damping, 0
        r = np.flatnonzero(todo & (steps < budget))
        if r.size == 0:
            break
        Jr, q = J[r], np.empty((r.size, n))
        dls_steps_kernel(
            Jr, _diff(space, X[r], best_x[r]), best_q[r], robot.lower, robot.upper, lam[r], max_joint_step, q
        )
        x = robot.fk_batch(q)
        steps[r] += 1
        dq, dx = q - best_q[r], _diff(space, x, best_x[r])
        dd = np.einsum("ri,ri->r", dq, dq)
        moved = dd > 0.0
        res = dx - np.einsum("rij,rj->ri", Jr, dq)
        Jr[moved] += np.einsum("ri,rj->rij", res[moved], dq[moved]) / dd[moved, None, None]
        J[r] = Jr
        err = np.linalg.norm(_diff(space, x, X[r]), axis=1)
        better = err < best[r]
        lam[r] = np.where(better, np.maximum(0.5 * lam[r], damping), 4.0 * lam[r])
        rejected[r] = np.where(better, 0, rejected[r] + 1)
        stale[r] = rejected[r] >= REPROBE_AFTER
        kept = r[better]
        best_q[kept], best_x[kept], best[kept] = q[better], x[better], err[better]
        todo[kept] = _unreached(space, best_x[kept], X[kept], tolerances)
        todo[r] &= steps[r] < budget[r]
    return best_q, best_x, steps


def _unreached(space: TaskSpace, x: FloatArray, X: FloatArray, tolerances: Tolerances) -> NDArray[np.bool_]:
    """Which observed task vectors x (N, k) are not yet reached: the position or the angle error (the
    space's) beyond its tolerance (``tolerances``: [m], [rad])."""
    return ~reached(*space.errors(x, X), *tolerances)


def _probe(robot: Robot, Q: FloatArray, x0: FloatArray, h: float) -> FloatArray:
    """Forward-difference Jacobians (N, k, n) of the reports' difference from one probe per joint, stepping
    inwards at an upper limit."""
    N, n = Q.shape
    H = np.where(Q + h <= robot.upper, h, -h)
    probes = np.repeat(Q[:, None, :], n, axis=1)
    idx = np.arange(n)
    probes[:, idx, idx] += H
    reports = robot.fk_batch(probes.reshape(N * n, n))
    dx = _diff(robot.task_space, reports, np.repeat(x0, n, axis=0)).reshape(N, n, -1)
    return np.ascontiguousarray(np.transpose(dx / H[:, :, None], (0, 2, 1)))
