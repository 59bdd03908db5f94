"""The task spaces by kind: what a robot's ``task_axes`` name is read as.

A name belongs to the one registered kind whose :meth:`~gbds.robot.task_space.TaskSpace.accepts` takes
it (``"xyz"`` a position, ``"pose"`` a pose, ``"xyz+z"`` an axis). A new kind is one module with its
class (a :class:`~gbds.robot.task_space.TaskSpace`) and one :meth:`~gbds._registry.Registry.register`
line here, or an entry point of the group ``gbds.task_spaces`` in a lab's package.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from gbds._registry import Registry
from gbds.exceptions import InvalidInput
from gbds.robot.task_space import DEFAULT_ORIENTATION_SCALE, TaskSpace
from gbds.robot.task_space_axis import AxisSpace
from gbds.robot.task_space_pose import PoseSpace
from gbds.robot.task_space_position import PositionSpace

__all__ = ["TASK_SPACES", "task_space", "task_space_class"]

#: The kinds of task space by name.
TASK_SPACES: Registry[TaskSpace] = Registry("task space", group="gbds.task_spaces")
TASK_SPACES.register("position", PositionSpace)
TASK_SPACES.register("pose", PoseSpace)
TASK_SPACES.register("axis", AxisSpace)


def task_space_class(task_axes: object) -> type[TaskSpace]:
    """The kind of task space a ``task_axes`` name is.

    Args:
        task_axes: the name (``"xyz"``, ``"pose"``, ``"xyz+z"``, or a registered kind's).

    Returns:
        Its class.

    Raises:
        InvalidInput: for a name no kind accepts, naming every kind's syntax.
    """
    kinds = [TASK_SPACES[name] for name in TASK_SPACES.names()]
    if isinstance(task_axes, str):
        found = [kind for kind in kinds if kind.accepts(task_axes)]
        if len(found) > 1:
            names = ", ".join(kind.name for kind in found)
            raise InvalidInput(f"task_axes {task_axes!r} is a name of several task spaces: {names}")
        if found:
            return found[0]
    *first, last = (kind.syntax for kind in sorted(kinds, key=_order))
    raise InvalidInput(f"task_axes must be {', '.join(first)}, or {last}, got {task_axes!r}")


def _order(kind: type[TaskSpace]) -> tuple[int, str]:
    """The kinds in the order the refusal names them: the built-in ones first, as they are registered."""
    built_in = (PositionSpace, PoseSpace, AxisSpace)
    return (built_in.index(kind), "") if kind in built_in else (len(built_in), kind.name)


def task_space(
    task_axes: object, scale: float = DEFAULT_ORIENTATION_SCALE, reference: ArrayLike | None = None
) -> TaskSpace:
    """The task space a ``task_axes`` name stands for.

    Args:
        task_axes: the name (:func:`task_space_class`).
        scale: s [m/rad], the length one radian of orientation weighs (unused by position tasks).
        reference: R_ref (3, 3), the rotation that orientations are relative to (default: the identity).

    Returns:
        The space, of its kind's class.
    """
    return task_space_class(task_axes)(str(task_axes), scale, reference)
