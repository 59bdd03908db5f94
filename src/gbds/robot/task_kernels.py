"""The task spaces' kernels: x (k,) from an end-effector pose (p, R), the rotation vector log3, and the
path of targets between two task vectors.

The one implementation behind every task vector of a :class:`~gbds.robot.task_space.TaskSpace`: numba,
so that the compiled loop (:mod:`gbds.runs._block`, on :mod:`gbds.robot.exact_chain`'s rotations)
computes the same bits as :meth:`Robot.fk <gbds.robot.model.Robot.fk>` (on Pinocchio's placement). The
kernels switch on the space's kind (its ``kind``, one of the ``KIND_*`` integers here); the Python side
asks the space itself (:mod:`gbds.robot.task_spaces`).

Paths: a position task's targets from x_a to x_b are the straight line, (1 - f) x_a + f x_b; a pose
task's move the position so and the orientation along the geodesic, M(f) = exp3(f log3(M_b M_a^T)) M_a
with M = exp3(r / s) (slerp); an axis task's tool axis moves along the great circle between the two axes
(:func:`path_into`, shared by Goal Babbling and the compiled loop).
"""

from __future__ import annotations

import math

import numpy as np

from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray, IntArray
from gbds.robot.exact_chain import ExactChain, exact_position, exact_rotation

__all__ = [
    "KIND_AXIS",
    "KIND_POSE",
    "KIND_POSITION",
    "STRAIGHT_PATH",
    "exact_task",
    "exact_task_vector",
    "exp3",
    "log3",
    "matmul3",
    "path_into",
    "task_path",
    "task_vector",
    "task_vectors",
]

#: The kinds of task space, as the kernels take them.
KIND_POSITION, KIND_POSE, KIND_AXIS = 0, 1, 2
#: :func:`path_into`'s (kind, s [m/rad]) for targets without a task space: straight lines.
STRAIGHT_PATH = (KIND_POSITION, 1.0)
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


@inlined
def _coordinates(p: FloatArray, axes: IntArray, out: FloatArray) -> None:
    """out = the position coordinates p[axes] of a position task (k,) [m]."""
    for j in range(axes.shape[0]):
        out[j] = p[axes[j]]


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
        _coordinates(p, axes, out)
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


@helper
def _matmul_t(A: FloatArray, B: FloatArray, out: FloatArray) -> None:
    """out = A B^T (3, 3)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]


@helper
def _turn(start: FloatArray, end: FloatArray, kind: int, scale: float, Ma: FloatArray, w: FloatArray) -> None:
    """The orientation path's start Ma and its whole turn w [rad] (see the module): a pose's M_a (3, 3) and
    log3(M_b M_a^T); an axis task's unit axis a (Ma's first column) and the great circle's turn."""
    if kind == KIND_POSE:
        Mb = np.empty((3, 3))
        D = np.empty((3, 3))
        exp3(start[3] / scale, start[4] / scale, start[5] / scale, Ma)
        exp3(end[3] / scale, end[4] / scale, end[5] / scale, Mb)
        _matmul_t(Mb, Ma, D)
        log3(D, w, 0, 1.0)
        return
    na = math.sqrt(start[3] ** 2 + start[4] ** 2 + start[5] ** 2)
    nb = math.sqrt(end[3] ** 2 + end[4] ** 2 + end[5] ** 2)
    a0, a1, a2 = start[3] / na, start[4] / na, start[5] / na
    b0, b1, b2 = end[3] / nb, end[4] / nb, end[5] / nb
    # The great circle: a turns about n = a x b / |a x b| by the angle between a and b.
    n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    sin_t = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    theta = math.atan2(sin_t, a0 * b0 + a1 * b1 + a2 * b2)
    if sin_t < 1e-12:
        # Parallel (theta = 0: no turn) or opposite: any axis normal to a is a shortest way.
        n0, n1, n2 = (-a1, a0, 0.0) if abs(a2) < 0.9 else (0.0, -a2, a1)
        sin_t = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    w[0], w[1], w[2] = theta * n0 / sin_t, theta * n1 / sin_t, theta * n2 / sin_t
    Ma[0, 0], Ma[1, 0], Ma[2, 0] = a0, a1, a2


@helper
def path_into(
    start: FloatArray, end: FloatArray, steps: int, kind: int, scale: float, out: FloatArray
) -> None:
    """The L targets from x_start (excluded) to x_end (included) into out (L, k), at f = i / L, i = 1..L:
    the position linear, (1 - f) x_a + f x_b (all of x for a position task); an orientation on SO(3) (see
    the module).

    Args:
        start: x_start (k,).
        end: x_end (k,).
        steps: L >= 1.
        kind: the task space's kind.
        scale: s [m/rad].
        out: (L, k), written.
    """
    n = start.shape[0] if kind == KIND_POSITION else 3
    for r in range(steps):
        f = (r + 1) / steps
        for j in range(n):
            out[r, j] = (1 - f) * start[j] + f * end[j]
    if kind == KIND_POSITION:
        return
    Ma = np.empty((3, 3))
    D = np.empty((3, 3))
    E = np.empty((3, 3))
    w = np.empty(3)
    _turn(start, end, kind, scale, Ma, w)
    for r in range(steps - 1):
        f = (r + 1) / steps
        exp3(f * w[0], f * w[1], f * w[2], E)
        if kind == KIND_POSE:
            matmul3(E, Ma, D)
            log3(D, out[r], 3, scale)
        else:
            for i in range(3):
                out[r, 3 + i] = scale * (E[i, 0] * Ma[0, 0] + E[i, 1] * Ma[1, 0] + E[i, 2] * Ma[2, 0])
    for j in range(3, 6):
        out[steps - 1, j] = end[j]  # the goal itself, not its rounding through exp3 and log3


@entry
def task_path(
    start: FloatArray, end: FloatArray, steps: int, kind: int, scale: float, out: FloatArray
) -> None:
    """:func:`path_into` from Python (:meth:`TaskSpace.path <gbds.robot.task_space.TaskSpace.path>`).

    Args:
        start: see :func:`path_into`.
        end: see :func:`path_into`.
        steps: see :func:`path_into`.
        kind: see :func:`path_into`.
        scale: see :func:`path_into`.
        out: see :func:`path_into`.
    """
    path_into(start, end, steps, kind, scale, out)


#: The task as :func:`exact_task_vector` takes it (:func:`exact_task`): (kind, the position coordinates
#: learned) for a position task space, :func:`task_vector`'s five arguments after (p, R) for the others.
ExactTask = tuple[int, IntArray] | tuple[int, IntArray, int, FloatArray, float]


def exact_task(arguments: tuple[int, IntArray, int, FloatArray, float]) -> ExactTask:
    """The task of a task space as :func:`exact_task_vector` takes it: its length tells numba's types
    whether the kernel needs the end-effector's rotation, so that a position task space's kernel compiles
    none of the rotation's code (docs/performance.md, "Cold start").

    Args:
        arguments: ``TaskSpace.kernel_arguments``.

    Returns:
        (kind, the position coordinates learned (k,)) for a position task space, else ``arguments``.
    """
    return arguments[:2] if arguments[0] == KIND_POSITION else arguments


@helper
def _exact_task_of(
    pos: FloatArray, scratch: FloatArray, tip_rotation: FloatArray, task: ExactTask, x: FloatArray
) -> None:
    """x from the position (and the rotation, for a task space with orientation), after
    :func:`exact_position`; numba reads len(task) from its type and prunes the other branch."""
    if len(task) == 2:
        _coordinates(pos, task[1], x)
        return
    rot, M = scratch[12:15], scratch[15:18]
    exact_rotation(scratch[:11], tip_rotation, rot)
    task_vector(pos, rot, task[0], task[1], task[2], task[3], task[4], M, x)  # type: ignore[misc]


@inlined
def exact_task_vector(
    q: FloatArray,
    chain: ExactChain,
    tip_rotation: FloatArray,
    task: ExactTask,
    scratch: FloatArray,
    x: FloatArray,
) -> None:
    """x = FK(q) (k,) on the exact chain, for kernels: bit for bit :meth:`Robot.fk
    <gbds.robot.model.Robot.fk>`'s (the end-effector's rotation computed only for a kind that reads it).

    Args:
        q: the configuration (n,) [m, rad].
        chain: the exact chain.
        tip_rotation: the end-effector frame's rotation in its joint's frame (3, 3).
        task: the task (:func:`exact_task`).
        scratch: (18, 3): the chain's (11, 3), then the position, the rotation and M (3, 3).
        x: written with the task vector (k,).
    """
    exact_position(q, chain, scratch[:11], scratch[11])
    _exact_task_of(scratch[11], scratch, tip_rotation, task, x)
