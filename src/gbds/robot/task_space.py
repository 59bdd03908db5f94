"""Task spaces: which coordinates of the end-effector's pose a robot learns, as one vector x (k,).

A task space is a :class:`TaskSpace`: one class per kind, found by the robot's ``task_axes`` name in the
registry :data:`~gbds.robot.task_spaces.TASK_SPACES`. The built-in kinds:

- **position** (:mod:`gbds.robot.task_space_position`): distinct letters of ``"xyz"``, the world
  position's coordinates [m] (k = 1..3);
- **pose** (:mod:`gbds.robot.task_space_pose`, ``"pose"``, k = 6): the position [m], then the orientation
  as the rotation vector r = log3(R R_ref^T) of the end-effector's rotation R relative to a reference
  rotation R_ref (the home posture's), in the world frame, scaled by the orientation scale s [m/rad]:
  x = (p, s r);
- **axis** (:mod:`gbds.robot.task_space_axis`, ``"xyz+x"``, ``"xyz+y"``, ``"xyz+z"``, k = 6, 5 degrees
  of freedom): the position [m], then the direction of one axis of the end-effector frame in the world (a
  unit vector, the grasp approach), scaled by s: x = (p, s R e_axis). A unit vector has no singularity
  anywhere on the sphere; the chord between two of them, s 2 sin(theta / 2), is the task-space distance
  of an angle theta.

Scaling by s makes an angle a length, so that the learner's radius d [m] and the explorers' step widths
apply to orientation as to position: one radian weighs as much as s metres.

The rotation vector of a pose is singular at theta = pi from R_ref (the vector jumps from pi to -pi):
targets and exploration beyond that are not continuous in x. The rest of gbds asks the space (its paths,
columns, errors, Jacobian, record, frames and target files); only the numba kernels of
:mod:`gbds.robot.task_kernels` (the task vector, the paths) and the damped least squares switch on its
``kind``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray, IntArray
from gbds._validation import as_matrix
from gbds.exceptions import InvalidInput, ShapeError
from gbds.robot.task_kernels import task_path, task_vectors

__all__ = ["AXIS_INDEX", "DEFAULT_ORIENTATION_SCALE", "TaskSpace", "checked_orientation_scale"]

#: The task axes' letters -> coordinates of a world position (and axes of a frame).
AXIS_INDEX = {"x": 0, "y": 1, "z": 2}
#: s [m/rad]: how many metres of task space one radian of orientation weighs (docs/orientation.md).
DEFAULT_ORIENTATION_SCALE = 0.3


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


class TaskSpace:
    """What a robot learns of its end-effector's pose, and everything the rest of gbds asks of it.

    A kind of task space derives from this class, sets the class attributes, and implements
    :meth:`layout`, :attr:`k`, :attr:`coordinate_names`, :meth:`errors` and
    :meth:`jacobian` (and, for one that holds an orientation, the frames and the target files:
    :class:`~gbds.robot.task_space_orientation.OrientationSpace` has them).

    Args:
        task_axes: the name (one the kind :meth:`accepts`).
        scale: s [m/rad], the length one radian of orientation weighs (unused by position tasks).
        reference: R_ref (3, 3), the rotation that orientations are relative to (default: the identity).
    """

    #: The kind's name, as :data:`~gbds.robot.task_spaces.TASK_SPACES` registers it.
    name: ClassVar[str]
    #: The kind's integer, as the kernels of :mod:`gbds.robot.task_kernels` switch on it.
    kind: ClassVar[int]
    #: Whether x depends on the end-effector's rotation (FK then computes it).
    uses_rotation: ClassVar[bool]
    #: The kind's names (``re.compile("pose")``): :meth:`accepts` a name it matches whole.
    pattern: ClassVar[re.Pattern[str]]
    #: The names in words, for the message that refuses one (``"'pose'"``).
    syntax: ClassVar[str]
    #: The units of a target's values as files and ``--target`` give them.
    target_units: ClassVar[str] = "[m]"

    def __init__(
        self, task_axes: str, scale: float = DEFAULT_ORIENTATION_SCALE, reference: ArrayLike | None = None
    ) -> None:
        if not (isinstance(task_axes, str) and self.accepts(task_axes)):
            raise InvalidInput(
                f"task_axes must be {self.syntax} for a {type(self).__name__}, got {task_axes!r}"
            )
        ref = np.eye(3) if reference is None else np.array(reference, dtype=np.float64)
        if ref.shape != (3, 3) or not np.allclose(ref @ ref.T, np.eye(3), atol=1e-9):
            raise InvalidInput(f"the reference rotation must be a rotation matrix (3, 3), got {ref!r}")
        self.task_axes = task_axes
        self.scale = checked_orientation_scale(scale)
        self.reference: FloatArray = ref
        position_axes, tool_axis = self.layout(task_axes)
        #: The world position coordinates learned (int64 indices), the first entries of x.
        self.position_index: IntArray = np.array([AXIS_INDEX[a] for a in position_axes], dtype=np.int64)
        #: The end-effector axis a target fixes the direction of (-1: none).
        self.tool_axis = tool_axis
        #: (kind, position_index, tool_axis, R_ref^T, s): the task vector kernel's arguments after (p, R).
        self.kernel_arguments: tuple[int, IntArray, int, FloatArray, float] = (
            self.kind,
            self.position_index,
            tool_axis,
            np.ascontiguousarray(ref.T),
            self.scale,
        )

    # -- what a kind defines -------------------------------------------------------------------------
    @classmethod
    def layout(cls, task_axes: str) -> tuple[str, int]:
        """What a name of this kind learns of the pose, as the kernels take it.

        Args:
            task_axes: a name this kind accepts.

        Returns:
            The letters of the position coordinates, x's first entries, and the end-effector axis whose
            direction x holds (-1: none).
        """
        raise NotImplementedError

    @property
    def k(self) -> int:
        """The task dimension: the length of x."""
        raise NotImplementedError

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """The names of x's coordinates, as files and summaries label them."""
        raise NotImplementedError

    def errors(self, reached: FloatArray, targets: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """The position and the angle errors of reached task vectors against their targets.

        Args:
            reached: task vectors reached, FK(q) (N, k).
            targets: the targets x* (N, k).

        Returns:
            The position errors (N,) [m] and the angle errors (N,) [rad] (None without orientation).
        """
        raise NotImplementedError

    def angle_errors(self, reached: ArrayLike, targets: ArrayLike) -> FloatArray:
        """The angles between reached and target orientations, for a space that holds one.

        Args:
            reached: the task vectors reached (N, k).
            targets: their targets (N, k).

        Returns:
            The angles (N,) [rad].
        """
        raise InvalidInput(f"task axes {self.task_axes!r} hold no orientation")

    def jacobian(self, placement: pin.SE3, J6: FloatArray) -> FloatArray:
        """The task Jacobian dx/dq (k, n) from the frame's LOCAL_WORLD_ALIGNED Jacobian (6, n).

        Args:
            placement: the end-effector's placement at q.
            J6: (v; omega) rows of the frame Jacobian in LOCAL_WORLD_ALIGNED (6, n).

        Returns:
            dx/dq (k, n).
        """
        raise NotImplementedError

    # -- what every kind shares ----------------------------------------------------------------------
    @classmethod
    def accepts(cls, task_axes: str) -> bool:
        """Whether a ``task_axes`` name is one of this kind's.

        Args:
            task_axes: the name.

        Returns:
            Whether the kind's :attr:`pattern` matches it whole.
        """
        return cls.pattern.fullmatch(task_axes) is not None

    @property
    def position_axes(self) -> str:
        """The letters of the position coordinates learned (``"xyz"`` for a pose): x's first entries."""
        return "".join("xyz"[i] for i in self.position_index)

    @property
    def path_arguments(self) -> tuple[int, float]:
        """(kind, s [m/rad]): what :func:`~gbds.robot.task_kernels.path_into` takes of the space."""
        return self.kind, self.scale

    @property
    def frame_axes(self) -> tuple[int, ...]:
        """The end-effector axes (0 x, 1 y, 2 z) a target fixes, drawn as its frame (none: no frame)."""
        return ()

    @property
    def target_columns(self) -> tuple[str, ...]:
        """The values of one target as target files and ``--target`` give them."""
        return self.coordinate_names

    @property
    def evaluation_set(self) -> str | None:
        """The named target set a run evaluates on when it names none (None: there is none)."""
        return "grid45" if self.k == 3 else None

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

    def path(self, start: FloatArray, end: FloatArray, steps: int) -> FloatArray:
        """Goal Babbling's L targets from x_start (excluded) to x_end (included)
        (:func:`~gbds.robot.task_kernels.path_into`).

        Args:
            start: x_start (k,), finite.
            end: x_end (k,), finite.
            steps: L >= 1.

        Returns:
            The targets (L, k).
        """
        out = np.empty((steps, self.k))
        start = np.ascontiguousarray(start, dtype=np.float64)
        task_path(start, np.ascontiguousarray(end, dtype=np.float64), steps, *self.path_arguments, out)
        return out

    def check(self, X: FloatArray, what: str) -> None:
        """Refuse task vectors that stand for no pose of this space (none does by default).

        Args:
            X: task vectors (N, k).
            what: what they are, for the message.
        """

    def targets(self, values: FloatArray, source: str) -> FloatArray:
        """The task vectors of a target file's rows (or of ``--target``'s values).

        Args:
            values: the numbers (N, c), c as :attr:`target_columns`.
            source: the file, for the messages.

        Returns:
            x* (N, k).

        Raises:
            ShapeError: a column count other than the space's.
        """
        if values.shape[1] != self.k:
            cols, axes = values.shape[1], self.task_axes
            raise ShapeError(f"{source} has {cols} columns; the robot's task axes {axes} need {self.k}")
        return values

    def describe(self) -> str:
        """The task space in one line, for summaries.

        Returns:
            The name and its kind (``xyz+z (axis, s = 0.3 m/rad)``).
        """
        return f"{self.task_axes} ({self.name})"

    def record(self) -> dict[str, Any]:
        """What a run's ``config.json`` and a model file record of the space besides its ``task_axes``
        (``load_robot``'s keyword arguments).

        Returns:
            The values (none by default).
        """
        return {}

    def model_entries(self) -> dict[str, NDArray[Any]]:
        """The arrays a model file keeps of the space, to refuse another robot's (none by default).

        Returns:
            The entries by name.
        """
        return {}

    def difference(self, entries: Mapping[str, NDArray[Any]]) -> str | None:
        """How a model file's :meth:`model_entries` differ from this space's.

        Args:
            entries: the file's entries (those of :meth:`model_entries` present and typed as they are).

        Returns:
            What differs, in words, or None.
        """
        return None

    def frame_directions(self, X: ArrayLike) -> FloatArray:
        """The world directions of the :attr:`frame_axes` at targets, as the viewer draws them.

        Args:
            X: task vectors (N, k).

        Returns:
            (N, len(frame_axes), 3) unit vectors.
        """
        raise InvalidInput(f"task axes {self.task_axes!r} hold no orientation")

    def frame_quaternions(self, X: ArrayLike) -> FloatArray:
        """The orientations that place a drawing of the :attr:`frame_axes` (along a node's own axes) on
        targets' frames.

        Args:
            X: task vectors (N, k).

        Returns:
            Quaternions (N, 4) (x, y, z, w).
        """
        raise InvalidInput(f"task axes {self.task_axes!r} hold no orientation")
