"""The robot spec: ``load_robot``'s keyword arguments as JSON holds them (a run's ``config.json``).

One place decodes a spec into a robot, for the loop, the report, the viewer and the experiments alike.
"""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Mapping
from typing import Any

from gbds.exceptions import InvalidInput
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot

__all__ = ["SPEC_KEYS", "load_robot_spec"]

#: ``load_robot``'s parameters that only the caller may give, never a file holding a spec.
CALLER_KEYS = ("trust_xacro",)
#: The keys a robot spec may hold: ``load_robot``'s parameters (but :data:`CALLER_KEYS`).
SPEC_KEYS = tuple(k for k in inspect.signature(load_robot).parameters if k not in CALLER_KEYS)


def load_robot_spec(spec: Mapping[str, Any], trust_xacro: bool = False) -> Robot:
    """The robot a spec describes.

    Args:
        spec: ``load_robot``'s keyword arguments, e.g. ``{"spec": "coman"}``; ``planar_base`` as nested
            lists ``[[x_lower, x_upper], [y_lower, y_upper]]`` [m].
        trust_xacro: let a xacro file run code and read any file (``load_robot``'s; a spec cannot hold it).

    Returns:
        The loaded robot.

    Raises:
        InvalidInput: for a spec that is not a mapping or holds a key ``load_robot`` does not take.
    """
    if not isinstance(spec, Mapping):
        raise InvalidInput(f"a robot spec must be an object of load_robot's arguments, got {spec!r}")
    for key in spec:
        if key not in SPEC_KEYS:
            close = difflib.get_close_matches(str(key), SPEC_KEYS, n=1)
            hint = f"did you mean {close[0]!r}?" if close else f"valid: {', '.join(SPEC_KEYS)}"
            raise InvalidInput(f"unknown robot spec key {key!r}; {hint}")
    return load_robot(**spec, trust_xacro=trust_xacro)
