"""A task space of your own, in one file: ``"approach"``, the gripper's position and approach direction.

A grasp fixes the direction the gripper closes along, the end-effector frame's z axis, and leaves the
turn about it free: x = (p, s n), the world position p [m] and the approach direction n = R e_z scaled
by s [m/rad] (k = 6, 5 degrees of freedom). The space reuses the axis kind's kernels (its task vector,
its paths on the great circle, its damped least squares) and gives the task its own name, coordinate
names and description; everything else a run, a model file, the viewer or ``gbds ik`` asks of it comes
from the classes it derives from.
"""

from __future__ import annotations

import re

from gbds.robot.task_space_axis import AxisSpace


class Approach(AxisSpace):
    """x = (p, s n): the end-effector's world position [m] and its approach direction n = R e_z, times s."""

    name = "approach"
    pattern = re.compile("approach")  # the one name it takes
    syntax = "'approach'"

    @classmethod
    def layout(cls, task_axes: str) -> tuple[str, int]:
        """The whole position, then the direction of the end-effector's z axis (index 2)."""
        return "xyz", 2

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """``x y z nx ny nz``: the position, then the approach direction."""
        return ("x", "y", "z", "nx", "ny", "nz")
