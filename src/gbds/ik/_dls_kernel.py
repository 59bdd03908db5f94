"""The damped-least-squares kernel behind :func:`gbds.ik.dls.dls_batch`: every target of a batch, every
step, in one numba call, on the robot's compiled chain (:mod:`gbds.robot.chain`)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, inlined
from gbds._typing import FloatArray
from gbds.robot.chain import chain_position_jacobian

__all__ = ["dls_kernel"]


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


@entry
def dls_kernel(
    X: FloatArray,
    Q0: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    axes: NDArray[np.int64],
    chain: tuple[NDArray[np.int64], NDArray[np.int64], FloatArray, FloatArray, FloatArray],
    tol: float,
    max_steps: int,
    damping: float,
    Q: FloatArray,
    errors: FloatArray,
    steps: NDArray[np.int64],
) -> None:
    """Damped least squares on the task position, from Q0[i] towards X[i], for each row i.

    Each step: e = x - FK(q), dq = J^T (J J^T + damping I)^-1 e (J: the task rows of the positional
    Jacobian), q <- clip(q + dq) to the limits. A row stops when |e| <= tol or after ``max_steps`` steps,
    and keeps the closest posture it saw.

    Args:
        X: targets (N, k) [m].
        Q0: start postures (N, n) [m, rad].
        lower: the joint limits' lower ends (n,).
        upper: their upper ends (n,).
        axes: the task axes' coordinates of a world position (k,).
        chain: the robot's compiled chain (cols, kinds, G, P, tip).
        tol: the error [m] at which a row stops.
        max_steps: the most steps per row.
        damping: the damping lambda^2 [m^2] added to J J^T's diagonal, > 0.
        Q: written with the closest posture of each row (N, n).
        errors: written with its error |FK(q) - x| (N,) [m].
        steps: written with the steps each row took (N,).
    """
    cols, kinds, G, P, tip = chain
    n_rows, n = Q0.shape
    k = axes.shape[0]
    R = np.empty((kinds.shape[0], 3, 3))
    pos = np.empty(3)
    jac = np.empty((3, n))
    q = np.empty(n)
    A = np.empty((k, k))
    e = np.empty(k)
    y = np.empty(k)
    for i in range(n_rows):
        for c in range(n):
            q[c] = min(max(Q0[i, c], lower[c]), upper[c])
        best = np.inf
        taken = 0
        for step in range(max_steps + 1):
            chain_position_jacobian(q, cols, kinds, G, P, tip, R, pos, jac)
            err2 = 0.0
            for a in range(k):
                e[a] = X[i, a] - pos[axes[a]]
                err2 += e[a] * e[a]
            err = math.sqrt(err2)
            if err < best:
                best = err
                Q[i, :] = q
            taken = step
            if err <= tol or step == max_steps:
                break
            for a in range(k):
                for b in range(k):
                    acc = damping if a == b else 0.0
                    for c in range(n):
                        acc += jac[axes[a], c] * jac[axes[b], c]
                    A[a, b] = acc
            _solve_spd(A, e, y)
            for c in range(n):
                dq = 0.0
                for a in range(k):
                    dq += jac[axes[a], c] * y[a]
                q[c] = min(max(q[c] + dq, lower[c]), upper[c])
        errors[i] = best
        steps[i] = taken
