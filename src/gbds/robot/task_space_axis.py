"""The axis task spaces (``"xyz+x"``, ``"xyz+y"``, ``"xyz+z"``, 5 degrees of freedom): x = (p, s R e),
the world position p [m] and the direction in the world of one axis e of the end-effector frame (a unit
vector, the grasp approach), scaled by s [m/rad]. Rotations about that axis are free."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_matrix
from gbds.exceptions import InvalidInput
from gbds.robot.task_kernels import KIND_AXIS
from gbds.robot.task_space import AXIS_INDEX
from gbds.robot.task_space_orientation import OrientationSpace

__all__ = ["AxisSpace"]


def _skew(v: FloatArray) -> FloatArray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class AxisSpace(OrientationSpace):
    """x = (p, s R e_axis): the position and one tool axis' direction."""

    name = "axis"
    kind = KIND_AXIS
    pattern = re.compile(r"xyz\+[xyz]")
    syntax = "'xyz+x', 'xyz+y', 'xyz+z'"

    @classmethod
    def layout(cls, task_axes: str) -> tuple[str, int]:
        """The whole position, and the axis after the ``+``.

        Args:
            task_axes: ``"xyz+x"``, ``"xyz+y"`` or ``"xyz+z"``.

        Returns:
            ("xyz", the axis' index).
        """
        return "xyz", AXIS_INDEX[task_axes[4:]]

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """``x y z ax ay az``."""
        return ("x", "y", "z", "ax", "ay", "az")

    @property
    def frame_axes(self) -> tuple[int, ...]:
        """The tool axis alone: a target fixes only its direction."""
        return (self.tool_axis,)

    def directions(self, X: ArrayLike) -> FloatArray:
        """The unit tool axes that task vectors stand for.

        Args:
            X: task vectors (N, k).

        Returns:
            (N, 3): the last three coordinates normalised.
        """
        a = as_matrix(X, self.k, "task vectors")[:, 3:6]
        return a / np.linalg.norm(a, axis=1, keepdims=True)

    def angle_errors(self, reached: ArrayLike, targets: ArrayLike) -> FloatArray:
        """The angles between the reached and the target tool axes.

        Args:
            reached: the tool axes reached, in task vectors (N, 6).
            targets: the target axes, in task vectors (N, 6).

        Returns:
            atan2(|a x b|, a . b) (N,) [rad].
        """
        a, b = self.directions(reached), self.directions(targets)
        # atan2 of |a x b| and a . b is accurate at small angles, where acos(a . b) is not.
        return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))

    def jacobian(self, placement: pin.SE3, J6: FloatArray) -> FloatArray:
        """dx/dq (k, n): J_v, then -s [R e]x J_omega.

        Args:
            placement: where the end-effector is at q (its tool axis R e).
            J6: the frame's Jacobian (v; omega), LOCAL_WORLD_ALIGNED (6, n).

        Returns:
            dx/dq (6, n).
        """
        Jv, Jw = J6[:3], J6[3:]
        # d(R e)/dt = omega x (R e) = -[R e]x omega.
        return np.vstack([Jv, self.scale * (-_skew(placement.rotation[:, self.tool_axis]) @ Jw)])

    def check(self, X: FloatArray, what: str) -> None:
        """Refuse a task vector without a tool axis (ax, ay, az all zero: no direction).

        Args:
            X: task vectors (N, k).
            what: what they are, for the message (``"X"``).
        """
        axisless = np.flatnonzero(~X[:, 3:].any(axis=1))
        if axisless.size:
            raise InvalidInput(
                f"{what} row {axisless[0]} has no tool axis: its coordinates ax, ay, az are all zero"
            )

    def frame_directions(self, X: ArrayLike) -> FloatArray:
        """The targets' tool axes.

        Args:
            X: task vectors (N, k).

        Returns:
            (N, 1, 3).
        """
        return self.directions(X)[:, None, :]

    def frame_quaternions(self, X: ArrayLike) -> FloatArray:
        """The shortest rotations from a node's tool axis to the targets'.

        Args:
            X: task vectors (N, k).

        Returns:
            (N, 4) (x, y, z, w).
        """
        axis = np.eye(3)[self.tool_axis]
        turns = [pin.Quaternion.FromTwoVectors(axis, d).coeffs() for d in self.directions(X)]
        return np.array(turns).reshape(-1, 4)
