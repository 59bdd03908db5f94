"""Pose targets: files of positions and rotation vectors, the named pose sets, and paths between poses
that interpolate the orientation on SO(3).

A pose target file has six columns, x, y, z [m] then rx, ry, rz [rad]: the target's world position and
its world orientation as the rotation vector r = log3(R) (``pinocchio.log3``). The robot's task space
turns them into task vectors (:meth:`~gbds.robot.task_space.TaskSpace.from_rotation_vectors`; for an
``xyz+x|y|z`` task only that tool axis of R counts). A rotation vector longer than pi is refused: log3
never writes one, and the likeliest cause is an angle in degrees.

The named pose sets are placed around the end-effector's home pose (p_home, R_home) = FK(q_home):

- ``poses81``: the 27 positions of ``cube27`` (3 x 3 x 3, 10 cm apart around p_home), each with three
  orientations 20 deg apart: R_home pitched by -20, 0, +20 deg about the world's lateral axis y,
  R = R_y(a) R_home (with +x the robot's forward direction, the hand tilts forward and back). A pose task
  sees the rotation parts (0, s a, 0); an axis task sees three distinct tool axes unless its axis is
  the world y at home (refused: the set would repeat its targets).
- ``reachableN`` (``reachable45``, ``reachable27``, any N from 1 to 100000): the task vectors FK(q) of N
  postures drawn uniformly within 0.3 of q_home on every joint (0.3 rad on revolute joints, 0.3 m on
  prismatic ones, a planar base's included), clipped to the joint limits, from a fixed seed: reachable
  by construction, on any task space; the first N of a larger set are the smaller set.

Paths: a pose task's targets from x_a to x_b move the position linearly and the orientation along the
geodesic, M(f) = exp3(f log3(M_b M_a^T)) M_a with M = exp3(r / s) (slerp); an axis task's tool axis
moves along the great circle between the two axes. The interpolation is one numba helper
(:func:`pose_path_into`), shared by Goal Babbling and the compiled loop.
"""

from __future__ import annotations

import math
import re

import numpy as np
from numpy.typing import ArrayLike

from gbds._numba import entry, helper
from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError
from gbds.robot.model import Robot
from gbds.robot.task_kernels import KIND_AXIS, KIND_POSE, KIND_POSITION, exp3, log3
from gbds.robot.task_space import TaskSpace

__all__ = [
    "POSE_SETS",
    "REACHABLE_RADIUS",
    "REACHABLE_SEED",
    "is_pose_set",
    "pose_path_into",
    "pose_path_unchecked",
    "pose_set",
    "pose_targets",
    "poses81",
    "reachable",
]

#: The named pose sets by example (any ``reachableN`` is one).
POSE_SETS = ("poses81", "reachable45", "reachable27")
#: How far from q_home a ``reachableN`` posture is drawn on each joint [rad] or [m].
REACHABLE_RADIUS = 0.3
#: The seed of the ``reachableN`` postures.
REACHABLE_SEED = 17
_REACHABLE = re.compile(r"reachable([1-9][0-9]{0,5})")
_MAX_REACHABLE = 100_000
#: poses81's orientations: R_home rotated by these angles [rad] about the world's y axis.
_PITCHES = np.radians([-20.0, 0.0, 20.0])


def is_pose_set(name: str) -> bool:
    """Whether ``name`` is a named pose set.

    Args:
        name: a target set's name.

    Returns:
        True for ``poses81`` and ``reachableN``, 1 <= N <= 100000.
    """
    if name == "poses81":
        return True
    m = _REACHABLE.fullmatch(name)
    return m is not None and int(m.group(1)) <= _MAX_REACHABLE


def pose_set(name: str, robot: Robot) -> FloatArray:
    """A named pose set of a robot (see the module's list).

    Args:
        name: ``poses81`` or ``reachableN`` (:func:`is_pose_set`).
        robot: the robot: its home pose, task space and FK.

    Returns:
        The targets x* (N, k) in the robot's task space.
    """
    if name == "poses81":
        if not robot.task_space.has_orientation:
            raise InvalidInput(
                f"poses81 is a set of poses; the task axes {robot.task_axes!r} hold no orientation "
                "(cube27 is its positions)"
            )
        home = robot.placement(robot.home)
        return poses81(home.translation, home.rotation, robot.task_space)
    m = _REACHABLE.fullmatch(name)
    if m is None or int(m.group(1)) > _MAX_REACHABLE:
        raise InvalidInput(f"{name!r} is not a named pose set (poses81, reachableN with N <= 100000)")
    return reachable(robot, int(m.group(1)))


def poses81(position: ArrayLike, rotation: ArrayLike, task_space: TaskSpace) -> FloatArray:
    """The ``poses81`` set around a home pose: 27 positions x 3 orientations (see the module).

    Args:
        position: p_home (3,) [m].
        rotation: R_home (3, 3).
        task_space: the task space the targets are written in (with orientation).

    Returns:
        x* (81, k): position by position in ``cube27``'s order, the pitches -20, 0, +20 deg in turn.
    """
    p = np.asarray(position, dtype=np.float64)
    R = np.asarray(rotation, dtype=np.float64)
    axes = np.arange(-1, 2) * 0.1
    P = np.stack(np.meshgrid(axes, axes, axes, indexing="ij"), axis=-1).reshape(-1, 3) + p
    Rs = np.array([_pitch(a) @ R for a in _PITCHES])
    X = task_space.vectors(np.repeat(P, 3, axis=0), np.tile(Rs, (len(P), 1, 1)))
    if task_space.kind == KIND_AXIS and np.allclose(X[0, 3:], X[1, 3:], atol=1e-9):
        raise InvalidInput(
            f"poses81 pitches the hand about the world's y axis, and the tool axis of {task_space.task_axes} "
            "is that axis at home: its three orientations would be one (write a pose targets file)"
        )
    return X


def _pitch(angle: float) -> FloatArray:
    """R_y(angle), the rotation about the world's y axis [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def reachable(robot: Robot, count: int, seed: int = REACHABLE_SEED) -> FloatArray:
    """Targets reachable by construction: FK of postures near q_home (see the module's ``reachableN``).

    Args:
        robot: the robot.
        count: N >= 1.
        seed: the generator's seed.

    Returns:
        x* = FK(clip(q_home + u)), u ~ U(-0.3, 0.3) per joint, (N, k).
    """
    rng = np.random.default_rng(seed)
    offsets = rng.uniform(-REACHABLE_RADIUS, REACHABLE_RADIUS, size=(count, robot.n_joints))
    return robot.fk_batch(robot.clip(robot.home + offsets))


def pose_targets(values: FloatArray, task_space: TaskSpace, source: str) -> FloatArray:
    """Task vectors of a pose target file's rows.

    Args:
        values: the file's numbers (N, 6): x, y, z [m], rx, ry, rz [rad] (world rotation vectors).
        task_space: the robot's task space (with orientation).
        source: the file, for the messages.

    Returns:
        x* (N, k).

    Raises:
        ShapeError: a column count other than 6.
        NonFiniteError: a NaN or inf.
        InvalidInput: a rotation vector longer than pi (an angle in degrees, most likely).
    """
    names = ", ".join(task_space.coordinate_names[:3]) + ", rx, ry, rz"
    if values.ndim != 2 or values.shape[1] != 6:
        cols = values.shape[1] if values.ndim == 2 else values.shape
        raise ShapeError(
            f"{source} has {cols} columns; the robot's task axes {task_space.task_axes} take pose targets "
            f"of 6 columns: {names} (positions [m], then the world rotation vector log3(R) [rad])"
        )
    bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
    if bad.size:
        raise NonFiniteError(f"{source}: row {bad[0] + 1} (of {len(values)}) holds NaN or inf")
    angles = np.linalg.norm(values[:, 3:], axis=1)
    over = np.flatnonzero(angles > math.pi + 1e-9)
    if over.size:
        i = over[0]
        raise InvalidInput(
            f"{source}: row {i + 1}'s rotation vector (rx, ry, rz) has the angle {angles[i]:.6g} rad, "
            "beyond pi: rotation vectors are log3(R) in radians, never longer than pi (degrees given?)"
        )
    return task_space.from_rotation_vectors(values[:, :3], values[:, 3:])


@helper
def _matmul_t(A: FloatArray, B: FloatArray, out: FloatArray) -> None:
    """out = A B^T (3, 3)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]


@helper
def _matmul(A: FloatArray, B: FloatArray, out: FloatArray) -> None:
    """out = A B (3, 3)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@helper
def pose_path_into(
    start: FloatArray, end: FloatArray, steps: int, kind: int, scale: float, out: FloatArray
) -> None:
    """The L targets from x_start (excluded) to x_end (included) into out (L, k), k = 6: the position
    linear, (1 - f) p_a + f p_b; the orientation on SO(3) at f = i / L, i = 1..L (see the module).

    Args:
        start: x_start (6,).
        end: x_end (6,).
        steps: L >= 1.
        kind: KIND_POSE or KIND_AXIS.
        scale: s [m/rad].
        out: (L, 6), written.
    """
    Ma = np.empty((3, 3))
    Mb = np.empty((3, 3))
    D = np.empty((3, 3))
    E = np.empty((3, 3))
    w = np.empty(3)
    if kind == KIND_POSE:
        exp3(start[3] / scale, start[4] / scale, start[5] / scale, Ma)
        exp3(end[3] / scale, end[4] / scale, end[5] / scale, Mb)
        _matmul_t(Mb, Ma, D)
        log3(D, w, 0, 1.0)
    else:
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
    for r in range(steps):
        f = (r + 1) / steps
        for j in range(3):  # path_unchecked's arithmetic
            out[r, j] = (1 - f) * start[j] + f * end[j]
        if r == steps - 1:
            for j in range(3, 6):
                out[r, j] = end[j]  # the goal itself, not its rounding through exp3 and log3
            continue
        exp3(f * w[0], f * w[1], f * w[2], E)
        if kind == KIND_POSE:
            _matmul(E, Ma, D)
            log3(D, out[r], 3, scale)
        else:
            for i in range(3):
                out[r, 3 + i] = scale * (E[i, 0] * Ma[0, 0] + E[i, 1] * Ma[1, 0] + E[i, 2] * Ma[2, 0])


@entry
def _pose_path(
    start: FloatArray, end: FloatArray, steps: int, kind: int, scale: float, out: FloatArray
) -> None:
    pose_path_into(start, end, steps, kind, scale, out)


def pose_path_unchecked(start: FloatArray, end: FloatArray, steps: int, task_space: TaskSpace) -> FloatArray:
    """Goal Babbling's path between two task vectors of a task space with orientation (see the module).

    Args:
        start: x_start (k,), a finite float64 array (excluded).
        end: x_end (k,) (included).
        steps: L >= 1.
        task_space: the task space (KIND_POSE or KIND_AXIS).

    Returns:
        The targets (L, k).
    """
    if task_space.kind == KIND_POSITION:
        raise InvalidInput(f"task axes {task_space.task_axes!r} hold no orientation to interpolate")
    out = np.empty((steps, task_space.k))
    _pose_path(
        np.ascontiguousarray(start, dtype=np.float64),
        np.ascontiguousarray(end, dtype=np.float64),
        steps,
        task_space.kind,
        task_space.scale,
        out,
    )
    return out
