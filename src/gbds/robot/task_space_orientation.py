"""What the task spaces with an orientation share: x = (p, o), the world position p [m] and three
coordinates o of the end-effector's orientation, scaled by s [m/rad] (k = 6).

Their target files and ``--target`` give a pose as six values, x, y, z [m] then rx, ry, rz [rad]: the
world position and the world orientation as the rotation vector r = log3(R) (``pinocchio.log3``),
turned into task vectors by the space (for an ``xyz+x|y|z`` task only that tool axis of R counts). A
rotation vector longer than pi is refused: log3 never writes one, and the likeliest cause is an angle in
degrees. A model file keeps the space's s and R_ref, so that a robot of another task space is refused.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray
from gbds._validation import as_matrix
from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError
from gbds.robot.task_space import TaskSpace

__all__ = ["OrientationSpace"]

#: How far a model file's R_ref may differ from the robot's, entry by entry: the float64 rounding of FK
#: at q_home, far below any change of the home posture or of the robot.
_REFERENCE_ATOL = 1e-12


class OrientationSpace(TaskSpace):
    """The shared part of a task space x = (p, s o) (k = 6); a kind defines o (:meth:`angle_errors`, the
    Jacobian's orientation rows, the frames)."""

    uses_rotation = True
    target_units = "[m], then [rad]"

    @classmethod
    def layout(cls, task_axes: str) -> tuple[str, int]:
        """The whole position, and no tool axis (a kind with one says which).

        Args:
            task_axes: a name of the kind.

        Returns:
            ("xyz", -1).
        """
        return "xyz", -1

    @property
    def k(self) -> int:
        """6: the position, then the orientation's three coordinates."""
        return 6

    @property
    def target_columns(self) -> tuple[str, ...]:
        """x, y, z [m], rx, ry, rz [rad]: the world position and rotation vector log3(R)."""
        return ("x", "y", "z", "rx", "ry", "rz")

    @property
    def evaluation_set(self) -> str:
        """``poses81``: 27 positions around home, each in three orientations."""
        return "poses81"

    def errors(self, reached: FloatArray, targets: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The position errors and the angle errors.

        Args:
            reached: task vectors reached, FK(q) (N, k).
            targets: the targets x* (N, k).

        Returns:
            The distances of the positions (N,) [m] and the angles between the orientations (N,) [rad].
        """
        return self.position_errors(reached, targets), self.angle_errors(reached, targets)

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

    def targets(self, values: FloatArray, source: str) -> FloatArray:
        """Task vectors of a pose target file's rows.

        Args:
            values: the file's numbers (N, 6): x, y, z [m], rx, ry, rz [rad] (world rotation vectors).
            source: the file, for the messages.

        Returns:
            x* (N, k).

        Raises:
            ShapeError: a column count other than 6.
            NonFiniteError: a NaN or inf.
            InvalidInput: a rotation vector longer than pi (an angle in degrees, most likely).
        """
        names = ", ".join(self.target_columns)
        if values.ndim != 2 or values.shape[1] != 6:
            cols = values.shape[1] if values.ndim == 2 else values.shape
            raise ShapeError(
                f"{source} has {cols} columns; the robot's task axes {self.task_axes} take pose targets "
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
        return self.from_rotation_vectors(values[:, :3], values[:, 3:])

    def describe(self) -> str:
        """The name, the kind and s.

        Returns:
            ``pose (pose, s = 0.3 m/rad)``, ``xyz+z (axis, s = 0.3 m/rad)``.
        """
        return f"{self.task_axes} ({self.name}, s = {self.scale:g} m/rad)"

    def record(self) -> dict[str, Any]:
        """The orientation scale, so that a run keeps its s whatever the default becomes.

        Returns:
            ``{"orientation_scale": s}``.
        """
        return {"orientation_scale": self.scale}

    def model_entries(self) -> dict[str, NDArray[Any]]:
        """s and R_ref.

        Returns:
            ``orientation_scale`` () and ``task_reference`` (3, 3).
        """
        return {
            "orientation_scale": np.array(self.scale),
            "task_reference": np.array(self.reference, dtype=np.float64),
        }

    def difference(self, entries: Mapping[str, NDArray[Any]]) -> str | None:
        """Whether a model file's s or R_ref (to 1e-12) is not this space's.

        Args:
            entries: the file's ``orientation_scale`` and ``task_reference``.

        Returns:
            The one that differs, with the values, or None.
        """
        scale, reference = float(entries["orientation_scale"]), entries["task_reference"]
        if scale != self.scale:
            return (
                f"its orientation scale differs (the file's: {scale:g} m/rad; the robot's: "
                f"{self.scale:g} m/rad)"
            )
        if not np.allclose(reference, self.reference, rtol=0.0, atol=_REFERENCE_ATOL):
            worst = float(np.abs(reference - self.reference).max())
            return (
                "its reference rotation R_ref (the end-effector's at q_home) differs from the robot's by "
                f"up to {worst:.3g}"
            )
        return None
