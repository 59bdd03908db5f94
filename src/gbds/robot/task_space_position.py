"""The position task space: distinct letters of ``"xyz"``, the coordinates of the end-effector's world
position [m] that x holds (k = 1..3), in the name's order."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin

from gbds._typing import FloatArray
from gbds.robot.task_kernels import KIND_POSITION
from gbds.robot.task_space import TaskSpace

__all__ = ["PositionSpace"]


class PositionSpace(TaskSpace):
    """x = the end-effector's world position's coordinates named by ``task_axes`` [m]."""

    name = "position"
    kind = KIND_POSITION
    uses_rotation = False
    pattern = re.compile(r"(?!.*(.).*\1)[xyz]+")  # no letter twice
    syntax = "distinct letters of 'xyz'"

    @classmethod
    def layout(cls, task_axes: str) -> tuple[str, int]:
        """The letters themselves, and no tool axis.

        Args:
            task_axes: the letters.

        Returns:
            (task_axes, -1).
        """
        return task_axes, -1

    @property
    def k(self) -> int:
        """The number of letters."""
        return len(self.position_index)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """The letters, one a coordinate."""
        return tuple(self.position_axes)

    def errors(self, reached: FloatArray, targets: FloatArray) -> tuple[FloatArray, None]:
        """|x - x*| over the task axes, and no angle.

        Args:
            reached: task vectors reached, FK(q) (N, k).
            targets: the targets x* (N, k).

        Returns:
            The distances (N,) [m] and None.
        """
        return np.asarray(np.linalg.norm(reached - targets, axis=1)), None

    def jacobian(self, placement: pin.SE3, J6: FloatArray) -> FloatArray:
        """The linear rows of the task axes.

        Args:
            placement: the end-effector's placement at q (unused).
            J6: (v; omega) rows of the frame Jacobian in LOCAL_WORLD_ALIGNED (6, n).

        Returns:
            dx/dq (k, n).
        """
        return np.asarray(J6[:3][self.position_index])

    def describe(self) -> str:
        """The task axes alone (``xyz``).

        Returns:
            The name.
        """
        return self.task_axes
