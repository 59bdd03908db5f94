"""The robot spec: ``load_robot``'s keyword arguments as JSON holds them (a run's ``config.json``).

One place decodes a spec into a robot, for the loop, the report, the viewer and the experiments alike.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from gbds.exceptions import InvalidInput
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot

__all__ = ["load_robot_spec"]


def load_robot_spec(spec: Mapping[str, Any]) -> Robot:
    """The robot a spec describes.

    Args:
        spec: ``load_robot``'s keyword arguments, e.g. ``{"spec": "coman"}``; ``planar_base`` as nested
            lists ``[[x_lower, x_upper], [y_lower, y_upper]]`` [m].

    Returns:
        The loaded robot.
    """
    if not isinstance(spec, Mapping):
        raise InvalidInput(f"a robot spec must be an object of load_robot's arguments, got {spec!r}")
    kwargs = dict(spec)
    if kwargs.get("planar_base") is not None:
        kwargs["planar_base"] = tuple(tuple(r) for r in kwargs["planar_base"])
    return load_robot(**kwargs)
