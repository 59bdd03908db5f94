"""The task vector's kernels: x (k,) from an end-effector pose (p, R), and the rotation vector log3.

The one implementation behind every task vector of :class:`~gbds.robot.task_space.TaskSpace`: numba, so
that the compiled loop (:mod:`gbds.runs._block`, on :mod:`gbds.robot.exact_chain`'s rotations) computes
the same bits as :meth:`Robot.fk <gbds.robot.model.Robot.fk>` (on Pinocchio's placement).
"""

from __future__ import annotations

import math

import numpy as np

from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray, IntArray

__all__ = [
    "KIND_AXIS",
    "KIND_POSE",
    "KIND_POSITION",
    "exp3",
    "log3",
    "matmul3",
    "task_vector",
    "task_vectors",
]

#: The kinds of task space, as the kernels take them.
KIND_POSITION, KIND_POSE, KIND_AXIS = 0, 1, 2
#: Below this angle [rad] log3 uses theta / sin(theta) ~ 1 + theta^2 / 6 (exact to float64 there).
_SMALL_ANGLE = 1e-4
#: Within this of pi [rad] the axis is read from R's symmetric part: the antisymmetric part 2 sin(theta) a
#: loses digits as theta nears pi (an error of eps / sin(theta)), the symmetric part does not (measured:
#: exp3 of the vector gives R back to 1e-15 at every angle, where 1e-3 from pi left 1e-13).
_NEAR_PI = 0.5


@inlined
def matmul3(A: FloatArray, B: FloatArray, out: FloatArray) -> None:
    """out = A B for 3x3 matrices, each entry summed left to right (out must not be A or B).

    Args:
        A: the left factor (3, 3).
        B: the right factor (3, 3).
        out: written with the product (3, 3).
    """
    for a in range(3):
        for b in range(3):
            out[a, b] = A[a, 0] * B[0, b] + A[a, 1] * B[1, b] + A[a, 2] * B[2, b]


@helper
def log3(R: FloatArray, out: FloatArray, o: int, scale: float) -> None:
    """Write scale * log3(R), R's rotation vector [rad] times ``scale``, into out[o:o + 3].

    Args:
        R: a rotation matrix (3, 3).
        out: the array written.
        o: where in ``out`` the three coordinates go.
        scale: the factor [m/rad] (1.0 for the rotation vector itself).
    """
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    w0 = R[2, 1] - R[1, 2]
    w1 = R[0, 2] - R[2, 0]
    w2 = R[1, 0] - R[0, 1]
    # atan2 of sin and cos is accurate at every angle, where acos(c) loses half the digits near 0 and pi.
    theta = math.atan2(0.5 * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2), c)
    if theta < _SMALL_ANGLE:
        f = 0.5 * (1.0 + theta * theta / 6.0)
    elif theta < math.pi - _NEAR_PI:
        f = 0.5 * theta / math.sin(theta)
    else:
        # Near pi the antisymmetric part w = 2 sin(theta) a vanishes: R = c I + sin(theta) [a]x
        # + (1 - c) a a^T gives the largest |a_i| from the diagonal, the others from R_ij + R_ji =
        # 2 (1 - c) a_i a_j (accurate where square roots of the small diagonal terms are not), and w the sign.
        d = 1.0 - c
        if R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
            a0 = math.sqrt(max(0.0, (R[0, 0] - c) / d))
            a0 = a0 if w0 >= 0.0 else -a0
            a1 = (R[0, 1] + R[1, 0]) / (2.0 * d * a0)
            a2 = (R[0, 2] + R[2, 0]) / (2.0 * d * a0)
        elif R[1, 1] >= R[2, 2]:
            a1 = math.sqrt(max(0.0, (R[1, 1] - c) / d))
            a1 = a1 if w1 >= 0.0 else -a1
            a0 = (R[0, 1] + R[1, 0]) / (2.0 * d * a1)
            a2 = (R[1, 2] + R[2, 1]) / (2.0 * d * a1)
        else:
            a2 = math.sqrt(max(0.0, (R[2, 2] - c) / d))
            a2 = a2 if w2 >= 0.0 else -a2
            a0 = (R[0, 2] + R[2, 0]) / (2.0 * d * a2)
            a1 = (R[1, 2] + R[2, 1]) / (2.0 * d * a2)
        n = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        g = scale * theta / n
        out[o] = g * a0
        out[o + 1] = g * a1
        out[o + 2] = g * a2
        return
    g = scale * f
    out[o] = g * w0
    out[o + 1] = g * w1
    out[o + 2] = g * w2


@entry
def task_vector(
    p: FloatArray,
    R: FloatArray,
    kind: int,
    axes: IntArray,
    tool_axis: int,
    R_ref_T: FloatArray,
    scale: float,
    M: FloatArray,
    out: FloatArray,
) -> None:
    """The task vector x of one end-effector pose (p, R), into ``out`` (k,), in kernels and from Python
    (:meth:`Robot.fk <gbds.robot.model.Robot.fk>`).

    Args:
        p: the position (3,) [m].
        R: the rotation (3, 3).
        kind: KIND_POSITION, KIND_POSE or KIND_AXIS.
        axes: the position coordinates learned (k,) of a position task (int64 indices).
        tool_axis: the end-effector axis of an axis task.
        R_ref_T: the reference rotation, transposed (3, 3).
        scale: s [m/rad].
        M: scratch (3, 3).
        out: the task vector (k,).
    """
    if kind == KIND_POSITION:
        for j in range(axes.shape[0]):
            out[j] = p[axes[j]]
        return
    out[0] = p[0]
    out[1] = p[1]
    out[2] = p[2]
    if kind == KIND_AXIS:
        out[3] = scale * R[0, tool_axis]
        out[4] = scale * R[1, tool_axis]
        out[5] = scale * R[2, tool_axis]
        return
    matmul3(R, R_ref_T, M)
    log3(M, out, 3, scale)


@entry
def task_vectors(
    P: FloatArray,
    Rs: FloatArray,
    kind: int,
    axes: IntArray,
    tool_axis: int,
    R_ref_T: FloatArray,
    scale: float,
    out: FloatArray,
) -> None:
    """:func:`task_vector` for many poses.

    Args:
        P: positions (N, 3) [m].
        Rs: rotations (N, 3, 3).
        kind: see :func:`task_vector`.
        axes: see :func:`task_vector`.
        tool_axis: see :func:`task_vector`.
        R_ref_T: see :func:`task_vector`.
        scale: see :func:`task_vector`.
        out: the task vectors (N, k).
    """
    M = np.empty((3, 3))
    for i in range(P.shape[0]):
        task_vector(P[i], Rs[i], kind, axes, tool_axis, R_ref_T, scale, M, out[i])


@helper
def exp3(w0: float, w1: float, w2: float, R: FloatArray) -> None:
    """R = exp3(w), the rotation of the rotation vector w [rad] (Rodrigues' formula).

    Args:
        w0: w's first coordinate [rad].
        w1: its second [rad].
        w2: its third [rad].
        R: out: the rotation (3, 3).
    """
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    t = math.sqrt(t2)
    if t < _SMALL_ANGLE:
        a = 1.0 - t2 / 6.0
        b = 0.5 - t2 / 24.0
    else:
        a = math.sin(t) / t
        b = (1.0 - math.cos(t)) / t2
    # R = I + a [w]x + b [w]x^2, with [w]x^2 = w w^T - |w|^2 I.
    R[0, 0] = 1.0 + b * (w0 * w0 - t2)
    R[1, 1] = 1.0 + b * (w1 * w1 - t2)
    R[2, 2] = 1.0 + b * (w2 * w2 - t2)
    R[0, 1] = b * w0 * w1 - a * w2
    R[1, 0] = b * w0 * w1 + a * w2
    R[0, 2] = b * w0 * w2 + a * w1
    R[2, 0] = b * w0 * w2 - a * w1
    R[1, 2] = b * w1 * w2 - a * w0
    R[2, 1] = b * w1 * w2 + a * w0
