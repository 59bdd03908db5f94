"""Task spaces: which coordinates of the end-effector's pose a robot learns, as one vector x (k,).

Three kinds, named by ``task_axes``:

- **position**: distinct letters of ``"xyz"``, the world position's coordinates [m] (k = 1..3);
- **pose** (``"pose"``, k = 6): the position [m], then the orientation as the rotation vector
  r = log3(R R_ref^T) of the end-effector's rotation R relative to a reference rotation R_ref (the home
  posture's), in the world frame, scaled by the orientation scale s [m/rad]: x = (p, s r);
- **axis** (``"xyz+x"``, ``"xyz+y"``, ``"xyz+z"``, k = 6, 5 degrees of freedom): the position [m], then
  the direction of one axis of the end-effector frame in the world (a unit vector, the grasp approach),
  scaled by s: x = (p, s R e_axis). A unit vector has no singularity anywhere on the sphere; the chord
  between two of them, s 2 sin(theta / 2), is the task-space distance of an angle theta.

Scaling by s makes an angle a length, so that the learner's radius d [m] and the explorers' step widths
apply to orientation as to position: one radian weighs as much as s metres.

The rotation vector of a pose is singular at theta = pi from R_ref (the vector jumps from pi to -pi):
targets and exploration beyond that are not continuous in x. :func:`log3` is the one implementation of
the logarithm behind every task vector, and :func:`task_vector` of x from (p, R) (numba, so that the
compiled loop computes the same bits as :meth:`Robot.fk <gbds.robot.model.Robot.fk>`): both are in
:mod:`gbds.robot.task_kernels`, with the kinds of task space, and re-exported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from gbds._typing import FloatArray, IntArray
from gbds._validation import as_matrix
from gbds.exceptions import InvalidInput, ShapeError
from gbds.robot.task_kernels import (
    KIND_AXIS,
    KIND_POSE,
    KIND_POSITION,
    log3,
    task_vector,
    task_vectors,
)

__all__ = [
    "AXIS_INDEX",
    "DEFAULT_ORIENTATION_SCALE",
    "KIND_AXIS",
    "KIND_POSE",
    "KIND_POSITION",
    "TaskSpace",
    "checked_orientation_scale",
    "log3",
    "parse_task_axes",
    "task_vector",
    "task_vectors",
]

#: The task axes' letters -> coordinates of a world position (and axes of a frame).
AXIS_INDEX = {"x": 0, "y": 1, "z": 2}
#: s [m/rad]: how many metres of task space one radian of orientation weighs (docs/orientation.md).
DEFAULT_ORIENTATION_SCALE = 0.3
_KIND_NAMES = {KIND_POSITION: "position", KIND_POSE: "pose", KIND_AXIS: "axis"}


def parse_task_axes(task_axes: object) -> tuple[int, str, int]:
    """Check a ``task_axes`` name and say what it learns.

    Args:
        task_axes: distinct letters of ``"xyz"``, ``"pose"``, or ``"xyz+x"``/``"xyz+y"``/``"xyz+z"``.

    Returns:
        (kind, position axes, tool axis): KIND_POSITION/KIND_POSE/KIND_AXIS, the letters of the position
        coordinates learned, and the index of the end-effector axis of an axis task (-1 otherwise).

    Raises:
        InvalidInput: naming the valid choices.
    """
    valid = "task_axes must be distinct letters of 'xyz', 'pose', or 'xyz+x', 'xyz+y', 'xyz+z'"
    if not isinstance(task_axes, str) or not task_axes:
        raise InvalidInput(f"{valid}, got {task_axes!r}")
    if task_axes == "pose":
        return KIND_POSE, "xyz", -1
    if task_axes.startswith("xyz+") and task_axes[4:] in AXIS_INDEX:
        return KIND_AXIS, "xyz", AXIS_INDEX[task_axes[4:]]
    if any(a not in AXIS_INDEX for a in task_axes) or len(set(task_axes)) != len(task_axes):
        raise InvalidInput(f"{valid}, got {task_axes!r}")
    return KIND_POSITION, task_axes, -1


def checked_orientation_scale(scale: object) -> float:
    """Check an orientation scale s.

    Args:
        scale: s [m/rad], the length one radian of orientation weighs.

    Returns:
        s as a float.

    Raises:
        InvalidInput: for anything but a finite number > 0.
    """
    if isinstance(scale, bool) or not isinstance(scale, int | float | np.integer | np.floating):
        raise InvalidInput(f"orientation_scale must be a number [m/rad], got {scale!r}")
    if not (math.isfinite(scale) and scale > 0):
        raise InvalidInput(f"orientation_scale must be finite and > 0 [m/rad], got {scale!r}")
    return float(scale)


def _skew(v: FloatArray) -> FloatArray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True, eq=False)
class TaskSpace:
    """What a robot learns of its end-effector's pose, and the conversions between poses and x (k,).

    Attributes:
        task_axes: the name, as :func:`parse_task_axes` takes it.
        scale: s [m/rad], the length one radian of orientation weighs (unused by position tasks).
        reference: R_ref (3, 3), the rotation that a pose task's rotation vectors are relative to.
    """

    task_axes: str
    scale: float = DEFAULT_ORIENTATION_SCALE
    reference: FloatArray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        kind, position_axes, tool_axis = parse_task_axes(self.task_axes)
        scale = checked_orientation_scale(self.scale)
        ref = np.array(self.reference, dtype=np.float64)
        if ref.shape != (3, 3) or not np.allclose(ref @ ref.T, np.eye(3), atol=1e-9):
            raise InvalidInput(f"the reference rotation must be a rotation matrix (3, 3), got {ref!r}")
        index = np.array([AXIS_INDEX[a] for a in position_axes], dtype=np.int64)
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "reference", ref)
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "tool_axis", tool_axis)
        object.__setattr__(self, "position_index", index)
        object.__setattr__(
            self, "kernel_arguments", (kind, index, tool_axis, np.ascontiguousarray(ref.T), scale)
        )

    kind: int = field(init=False)
    tool_axis: int = field(init=False)
    #: The world position coordinates learned (int64 indices), the first entries of x.
    position_index: IntArray = field(init=False)
    #: (kind, position_index, tool_axis, R_ref^T, s): :func:`task_vector`'s arguments after (p, R).
    kernel_arguments: tuple[int, IntArray, int, FloatArray, float] = field(init=False)

    @property
    def k(self) -> int:
        """The task dimension: the length of x."""
        return len(self.position_index) + (3 if self.kind != KIND_POSITION else 0)

    @property
    def has_orientation(self) -> bool:
        """Whether x holds more than a position."""
        return self.kind != KIND_POSITION

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """The names of x's coordinates: ``x y z``, then ``ox oy oz`` (pose: s log3(R R_ref^T) [m], not
        the world rotation vector ``rx ry rz`` [rad] of pose target files) or ``ax ay az`` (axis)."""
        names = tuple("xyz"[i] for i in self.position_index)
        if self.kind == KIND_POSE:
            return names + ("ox", "oy", "oz")
        if self.kind == KIND_AXIS:
            return names + ("ax", "ay", "az")
        return names

    def vector(self, placement: pin.SE3) -> FloatArray:
        """The task vector of one end-effector placement.

        Args:
            placement: the end-effector's placement in the world.

        Returns:
            x (k,).
        """
        return self.vectors(placement.translation[None], placement.rotation[None])[0]

    def vectors(self, positions: ArrayLike, rotations: ArrayLike) -> FloatArray:
        """Task vectors of many end-effector poses.

        Args:
            positions: (N, 3) [m].
            rotations: (N, 3, 3) rotation matrices.

        Returns:
            x (N, k).
        """
        P = np.ascontiguousarray(as_matrix(positions, 3, "positions"))
        Rs = np.ascontiguousarray(np.asarray(rotations, dtype=np.float64))
        if Rs.shape != (P.shape[0], 3, 3):
            raise ShapeError(f"rotations must have shape ({P.shape[0]}, 3, 3), got {Rs.shape}")
        out = np.empty((P.shape[0], self.k))
        task_vectors(P, Rs, *self.kernel_arguments, out)
        return out

    def from_rotation_vectors(self, positions: ArrayLike, rotation_vectors: ArrayLike) -> FloatArray:
        """Task vectors of poses given as world positions and world rotation vectors log3(R), the pose
        target files' columns (x, y, z [m], rx, ry, rz [rad]).

        Args:
            positions: (N, 3) [m].
            rotation_vectors: (N, 3) [rad].

        Returns:
            x (N, k).
        """
        rv = as_matrix(rotation_vectors, 3, "rotation vectors")
        return self.vectors(positions, np.array([pin.exp3(r) for r in rv]).reshape(-1, 3, 3))

    def rotations(self, X: ArrayLike) -> FloatArray:
        """The end-effector rotations that task vectors of a pose task stand for.

        Args:
            X: task vectors (N, k) of a pose task.

        Returns:
            R (N, 3, 3) = exp3(r / s) R_ref.
        """
        if self.kind != KIND_POSE:
            raise InvalidInput(f"task axes {self.task_axes!r} do not hold a full orientation")
        X = as_matrix(X, self.k, "task vectors")
        return np.array([pin.exp3(x[3:] / self.scale) @ self.reference for x in X]).reshape(-1, 3, 3)

    def directions(self, X: ArrayLike) -> FloatArray:
        """The unit tool axes (N, 3) that task vectors stand for.

        Args:
            X: task vectors (N, k) of an axis or a pose task.

        Returns:
            An axis task's last three coordinates normalised; a pose task's rotations' z columns.
        """
        X = as_matrix(X, self.k, "task vectors")
        if self.kind == KIND_POSE:
            return self.rotations(X)[:, :, 2]
        if self.kind != KIND_AXIS:
            raise InvalidInput(f"task axes {self.task_axes!r} hold no orientation")
        a = X[:, 3:6]
        return a / np.linalg.norm(a, axis=1, keepdims=True)

    def angle_errors(self, reached: ArrayLike, targets: ArrayLike) -> FloatArray:
        """The angles [rad] between reached and target orientations.

        Args:
            reached: task vectors (N, k).
            targets: task vectors (N, k).

        Returns:
            (N,): the angle of R_reached R_target^T (pose), or between the two tool axes (axis).
        """
        if self.kind == KIND_POSITION:
            raise InvalidInput(f"task axes {self.task_axes!r} hold no orientation")
        if self.kind == KIND_AXIS:
            a, b = self.directions(reached), self.directions(targets)
            # atan2 of |a x b| and a . b is accurate at small angles, where acos(a . b) is not.
            return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))
        Ra, Rb = self.rotations(reached), self.rotations(targets)
        return np.array([np.linalg.norm(pin.log3(ra @ rb.T)) for ra, rb in zip(Ra, Rb, strict=True)])

    def position_errors(self, reached: ArrayLike, targets: ArrayLike) -> FloatArray:
        """Distances between the position coordinates of task vectors.

        Args:
            reached: task vectors (N, k).
            targets: task vectors (N, k).

        Returns:
            (N,) [m].
        """
        n = len(self.position_index)
        reached, targets = as_matrix(reached, self.k, "reached"), as_matrix(targets, self.k, "targets")
        return np.linalg.norm(reached[:, :n] - targets[:, :n], axis=1)

    def errors(self, reached: FloatArray, targets: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """The position and the angle errors of reached task vectors against their targets.

        Args:
            reached: task vectors reached, FK(q) (N, k).
            targets: the targets x* (N, k).

        Returns:
            The position errors (N,) [m] (a position task's |x - x*| over its task axes) and the angle
            errors (N,) [rad] (None for a position task).
        """
        if not self.has_orientation:
            return np.asarray(np.linalg.norm(reached - targets, axis=1)), None
        return self.position_errors(reached, targets), self.angle_errors(reached, targets)

    def jacobian(self, placement: pin.SE3, J6: FloatArray) -> FloatArray:
        """The task Jacobian dx/dq (k, n) from the frame's LOCAL_WORLD_ALIGNED Jacobian (6, n).

        Args:
            placement: the end-effector's placement at q.
            J6: (v; omega) rows of the frame Jacobian in LOCAL_WORLD_ALIGNED (6, n).

        Returns:
            dx/dq (k, n).
        """
        Jv, Jw = J6[:3], J6[3:]
        if self.kind == KIND_POSITION:
            return np.asarray(Jv[self.position_index])
        R = placement.rotation
        if self.kind == KIND_AXIS:
            # d(R e)/dt = omega x (R e) = -[R e]x omega.
            Jo = -_skew(R[:, self.tool_axis]) @ Jw
        else:
            # M = R R_ref^T moves as dM = [omega]x M = M [M^T omega]x, so d log3(M) = Jlog3(M) M^T omega.
            M = R @ self.reference.T
            Jo = pin.Jlog3(M) @ M.T @ Jw
        return np.vstack([Jv, self.scale * Jo])

    def describe(self) -> str:
        """The task space in one line, for summaries.

        Returns:
            ``pose (pose, s = 0.3 m/rad)``, ``xyz+z (axis, s = 0.3 m/rad)``, or the position axes (``xyz``).
        """
        if self.kind == KIND_POSITION:
            return self.task_axes
        return f"{self.task_axes} ({_KIND_NAMES[self.kind]}, s = {self.scale:g} m/rad)"
