"""The damped-least-squares kernels behind :mod:`gbds.ik.dls`: every target of a batch, every step, in
one numba call, on the robot's compiled chain (:mod:`gbds.robot.chain`) or on given Jacobians.

A step respects the joint limits by clamping (Baerlocher and Boulic's clamping loop): a joint at a limit
whose step would push it further out is frozen, its Jacobian column dropped, and the step solved again
for the others; and no joint moves more than a set amount in one step. Clipping alone stalls at the
limits (every failure of the first, clip-only kernel on panda and COMAN ended with a joint at one), and
clamping without the step bound throws postures across the joint space where the reduced Jacobian is
near singular (docs/ik.md has the figures of each variant).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray
from gbds.robot.chain import Chain, chain_position_jacobian

__all__ = ["DlsWork", "clamped_step", "dls_kernel", "dls_row", "dls_steps_kernel", "dls_work", "step_scratch"]

#: The scratch arrays of :func:`dls_row` (:func:`dls_work`).
DlsWork = tuple[
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]],
]


@inlined
def _solve_spd(A: FloatArray, b: FloatArray, y: FloatArray) -> None:
    """y = A^-1 b for a small symmetric positive definite A (k, k), by Cholesky; A is overwritten."""
    k = b.shape[0]
    for i in range(k):
        for j in range(i + 1):
            acc = A[i, j]
            for m in range(j):
                acc -= A[i, m] * A[j, m]
            A[i, j] = math.sqrt(acc) if i == j else acc / A[j, j]
    for i in range(k):
        acc = b[i]
        for m in range(i):
            acc -= A[i, m] * y[m]
        y[i] = acc / A[i, i]
    for ii in range(k):
        i = k - 1 - ii
        acc = y[i]
        for m in range(i + 1, k):
            acc -= A[m, i] * y[m]
        y[i] = acc / A[i, i]


@helper
def step_scratch(k: int, n: int) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]:
    """The scratch arrays of :func:`clamped_step`.

    Args:
        k: the task dimension.
        n: the number of joints.

    Returns:
        Arrays (k, k), (k,), (n,) and bool (n,).
    """
    return np.empty((k, k)), np.empty(k), np.empty(n), np.empty(n, dtype=np.bool_)


@helper
def clamped_step(
    jac: FloatArray,
    rows: NDArray[np.int64],
    e: FloatArray,
    q: FloatArray,
    limits: tuple[FloatArray, FloatArray],
    damping: float,
    max_joint_step: float,
    scratch: tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]],
) -> None:
    """One damped least-squares step with the joint limits clamped: q <- clip(q + s dq), in place.

    dq = J_f^T (J_f J_f^T + damping I)^-1 e over the free joints f; a joint at a limit that dq pushes
    outwards is frozen and the step solved again (at most n times); s scales the step down to at most
    ``max_joint_step`` on every joint.

    Args:
        jac: the Jacobian, its task rows ``jac[rows]`` (k, n) [m/rad, m/m].
        rows: the task rows of ``jac`` (k,).
        e: the task error x* - x (k,) [m].
        q: the posture (n,) [m, rad], updated.
        limits: the joint limits' lower and upper ends, (n,) each.
        damping: lambda^2 [m^2] added to the diagonal, > 0.
        max_joint_step: the largest change of one joint in a step [rad; m for prismatic joints].
        scratch: arrays (k, k), (k,), (n,) and bool (n,).

    Returns:
        Nothing: q holds the new posture.
    """
    lower, upper = limits
    A, y, dq, free = scratch
    n = q.shape[0]
    k = rows.shape[0]
    free[:] = True
    for _ in range(n + 1):
        for a in range(k):
            for b in range(k):
                acc = damping if a == b else 0.0
                for c in range(n):
                    if free[c]:
                        acc += jac[rows[a], c] * jac[rows[b], c]
                A[a, b] = acc
        _solve_spd(A, e, y)
        frozen = False
        for c in range(n):
            dq[c] = 0.0
            if free[c]:
                acc = 0.0
                for a in range(k):
                    acc += jac[rows[a], c] * y[a]
                dq[c] = acc
                if (acc > 0.0 and q[c] >= upper[c]) or (acc < 0.0 and q[c] <= lower[c]):
                    free[c] = False
                    frozen = True
        if not frozen:
            break
    big = 0.0
    for c in range(n):
        big = max(big, abs(dq[c]))
    scale = 1.0 if big <= max_joint_step else max_joint_step / big
    for c in range(n):
        q[c] = min(max(q[c] + scale * dq[c], lower[c]), upper[c])


@helper
def dls_work(k: int, n: int, joints: int) -> DlsWork:
    """The scratch arrays of :func:`dls_row`.

    Args:
        k: the task dimension.
        n: the number of joints.
        joints: the chain's joints (J).

    Returns:
        R (J, 3, 3), pos (3,), jac (3, n), q (n,), e (k,) and :func:`step_scratch`'s arrays.
    """
    return (
        np.empty((joints, 3, 3)),
        np.empty(3),
        np.empty((3, n)),
        np.empty(n),
        np.empty(k),
        step_scratch(k, n),
    )


@helper
def dls_row(
    x: FloatArray,
    q0: FloatArray,
    limits: tuple[FloatArray, FloatArray],
    axes: NDArray[np.int64],
    chain: Chain,
    settings: tuple[float, int, float, float],
    q_out: FloatArray,
    work: DlsWork,
) -> tuple[float, int]:
    """Damped least squares on the task position from q0 towards x: one row of :func:`dls_kernel`.

    Each step: e = x - FK(q), then :func:`clamped_step` with the task rows of the positional Jacobian,
    until |e| <= tol or after ``max_steps`` steps; the closest posture seen is kept.

    Args:
        x: the target (k,) [m].
        q0: the start posture (n,) [m, rad] (clipped to the limits first).
        limits: the joint limits' lower and upper ends, (n,) each.
        axes: the task axes' coordinates of a world position (k,).
        chain: the robot's compiled chain.
        settings: tol [m], max_steps, damping lambda^2 [m^2] and max_joint_step [rad; m].
        q_out: written with the closest posture (n,).
        work: :func:`dls_work`'s arrays.

    Returns:
        Its error |FK(q) - x| [m] and the steps taken.
    """
    lower, upper = limits
    tol, max_steps, damping, max_joint_step = settings
    R, pos, jac, q, e, scratch = work
    n = q.shape[0]
    k = axes.shape[0]
    for c in range(n):
        q[c] = min(max(q0[c], lower[c]), upper[c])
    best = np.inf
    taken = 0
    for step in range(max_steps + 1):
        chain_position_jacobian(q, chain, R, pos, jac)
        err2 = 0.0
        for a in range(k):
            e[a] = x[a] - pos[axes[a]]
            err2 += e[a] * e[a]
        err = math.sqrt(err2)
        if err < best:
            best = err
            q_out[:] = q
        taken = step
        if err <= tol or step == max_steps:
            break
        clamped_step(jac, axes, e, q, (lower, upper), damping, max_joint_step, scratch)
    return best, taken


@entry
def dls_kernel(
    X: FloatArray,
    Q0: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    axes: NDArray[np.int64],
    chain: Chain,
    tol: float,
    max_steps: int,
    damping: float,
    max_joint_step: float,
    Q: FloatArray,
    errors: FloatArray,
    steps: NDArray[np.int64],
) -> None:
    """Damped least squares on the task position, from Q0[i] towards X[i], for each row i (:func:`dls_row`).

    Args:
        X: targets (N, k) [m].
        Q0: start postures (N, n) [m, rad].
        lower: the joint limits' lower ends (n,).
        upper: their upper ends (n,).
        axes: the task axes' coordinates of a world position (k,).
        chain: the robot's compiled chain.
        tol: the error [m] at which a row stops.
        max_steps: the most steps per row.
        damping: the damping lambda^2 [m^2] added to J J^T's diagonal, > 0.
        max_joint_step: the largest change of one joint in a step [rad; m].
        Q: written with the closest posture of each row (N, n).
        errors: written with its error |FK(q) - x| (N,) [m].
        steps: written with the steps each row took (N,).
    """
    work = dls_work(axes.shape[0], Q0.shape[1], chain.kinds.shape[0])
    for i in range(Q0.shape[0]):
        errors[i], steps[i] = dls_row(
            X[i], Q0[i], (lower, upper), axes, chain, (tol, max_steps, damping, max_joint_step), Q[i], work
        )


@entry
def dls_steps_kernel(
    J: FloatArray,
    E: FloatArray,
    Q: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    damping: FloatArray,
    max_joint_step: float,
    out: FloatArray,
) -> None:
    """One :func:`clamped_step` per row with given Jacobians: out[i] = Q[i] + the step for E[i].

    Args:
        J: the Jacobians (N, k, n) [m/rad, m/m] (estimated ones, for the model-free refinement).
        E: the task errors x* - x (N, k) [m].
        Q: the postures (N, n) [m, rad].
        lower: the joint limits' lower ends (n,).
        upper: their upper ends (n,).
        damping: lambda^2 per row (N,) [m^2], > 0.
        max_joint_step: the largest change of one joint in a step [rad; m].
        out: written with the new postures (N, n).
    """
    n_rows, k, n = J.shape
    rows = np.arange(k)
    scratch = step_scratch(k, n)
    for i in range(n_rows):
        out[i, :] = Q[i]
        clamped_step(J[i], rows, E[i], out[i], (lower, upper), damping[i], max_joint_step, scratch)
