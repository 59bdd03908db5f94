""":func:`~gbds.robot.loading.load_robot`'s arguments as users type them, checked before any file is read.

Each argument is brought to one canonical type (one joint name as a str is a list of one, a single
package folder is a list of one, planar base ranges from JSON lists are tuples) or refused with an
:class:`~gbds.exceptions.InvalidInput` naming it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from gbds.exceptions import InvalidInput
from gbds.robot.task_space import DEFAULT_ORIENTATION_SCALE, checked_orientation_scale
from gbds.robot.task_spaces import task_space_class

__all__ = ["LoadArguments", "PlanarBase", "checked_arguments", "planar_base_ranges"]

PlanarBase = tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class LoadArguments:
    """``load_robot``'s arguments, checked (the home posture is checked once the joints are known).

    Attributes:
        spec: the robot: a name or a path.
        end_effector: the end-effector frame, or None for the default.
        joints: the learned joints, or None for the default.
        locked: values [m, rad] of locked joints, by name.
        planar_base: ((x_lower, x_upper), (y_lower, y_upper)) [m], or None.
        task_axes: what is learned of the end-effector's pose, e.g. ``"xyz"`` or ``"pose"``.
        orientation_scale: s [m/rad], finite and > 0.
        xacro_args: xacro arguments, or None.
        package_dirs: the folders ``package://`` paths resolve against, or None for the description's.
        name: the robot's name, or None for the description's.
    """

    spec: str | Path
    end_effector: str | None
    joints: tuple[str, ...] | None
    locked: dict[str, float]
    planar_base: PlanarBase | None
    task_axes: str
    orientation_scale: float
    xacro_args: dict[str, str] | None
    package_dirs: tuple[Path, ...] | None
    name: str | None


def checked_arguments(
    spec: object,
    end_effector: object = None,
    joints: object = None,
    locked: object = None,
    planar_base: object = None,
    task_axes: object = "xyz",
    xacro_args: object = None,
    package_dirs: object = None,
    name: object = None,
    orientation_scale: object = DEFAULT_ORIENTATION_SCALE,
) -> LoadArguments:
    """Check ``load_robot``'s arguments.

    Args:
        spec: a robot name or a path.
        end_effector: a frame name, or None.
        joints: a joint name, several, or None.
        locked: {joint name: value [m, rad]}, or None.
        planar_base: two (lower, upper) pairs [m], or None.
        task_axes: distinct letters of ``"xyz"``, ``"pose"``, or ``"xyz+x"``/``"xyz+y"``/``"xyz+z"``.
        xacro_args: {name: value}, or None.
        package_dirs: a folder, several, or None.
        name: the robot's name, or None.
        orientation_scale: s [m/rad], a finite number > 0 (used by task spaces with orientation).

    Returns:
        The arguments in their canonical types.
    """
    if not isinstance(spec, str | os.PathLike) or not str(spec).strip():
        raise InvalidInput(f"the robot must be a name or a .urdf/.urdf.xacro path, got {spec!r}")
    task_space_class(task_axes)
    scale = checked_orientation_scale(orientation_scale)
    return LoadArguments(
        spec=spec if isinstance(spec, Path) else str(spec),
        end_effector=_optional_name(end_effector, "end_effector"),
        joints=_joint_names(joints),
        locked=_locked(locked),
        planar_base=planar_base_ranges(planar_base),
        task_axes=str(task_axes),
        orientation_scale=scale,
        xacro_args=_xacro_args(xacro_args),
        package_dirs=_folders(package_dirs),
        name=_optional_name(name, "name"),
    )


def _optional_name(value: object, what: str) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise InvalidInput(f"{what} must be a non-empty string, got {value!r}")
    return value


def _joint_names(joints: object) -> tuple[str, ...] | None:
    """None, one name (a str), or an iterable of names."""
    if joints is None:
        return None
    if isinstance(joints, str):
        joints = [joints]
    if not isinstance(joints, Iterable) or isinstance(joints, Mapping):
        raise InvalidInput(f"joints must be a joint name or a list of joint names, got {joints!r}")
    names = tuple(joints)
    bad = [j for j in names if not isinstance(j, str) or not j.strip()]
    if bad:
        raise InvalidInput(f"joints must be joint names (strings), got {bad[0]!r} in {list(names)!r}")
    if not names:
        raise InvalidInput("joints is empty: name at least one joint, or leave it out for the default chain")
    return names


def _locked(locked: object) -> dict[str, float]:
    if locked is None:
        return {}
    if not isinstance(locked, Mapping):
        raise InvalidInput(f"locked must map joint names to values [m, rad], got {locked!r}")
    out = {}
    for joint, value in locked.items():
        if not isinstance(joint, str):
            raise InvalidInput(f"locked must map joint names to values, got the key {joint!r}")
        number = _number(value)
        if number is None:
            raise InvalidInput(
                f"locked value of joint {joint!r} must be a finite number [m, rad], got {value!r}"
            )
        out[joint] = number
    return out


def _number(value: object) -> float | None:
    """value as a finite float, or None (bools and strings are not numbers here)."""
    if isinstance(value, bool | str | bytes):
        return None
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def planar_base_ranges(planar_base: object) -> PlanarBase | None:
    """The planar base's ranges, checked.

    Args:
        planar_base: two (lower, upper) pairs [m] (tuples, lists), or None.

    Returns:
        ((x_lower, x_upper), (y_lower, y_upper)) as tuples of floats, or None; each lower < upper.
    """
    if planar_base is None:
        return None
    message = f"planar_base must be ((x_lower, x_upper), (y_lower, y_upper)) in metres, got {planar_base!r}"
    if not isinstance(planar_base, Iterable) or isinstance(planar_base, str | Mapping):
        raise InvalidInput(message)
    pairs = []
    for pair in planar_base:
        if not isinstance(pair, Iterable) or isinstance(pair, str | Mapping):
            raise InvalidInput(message)
        numbers = [_number(v) for v in pair]
        if len(numbers) != 2 or None in numbers:
            raise InvalidInput(message)
        pairs.append((float(numbers[0]), float(numbers[1])))  # type: ignore[arg-type]
    if len(pairs) != 2:
        raise InvalidInput(message)
    if not all(lo < hi for lo, hi in pairs):
        raise InvalidInput(
            f"planar base ranges must be (lower, upper) with lower < upper, got {planar_base!r}"
        )
    return (pairs[0], pairs[1])


def _xacro_args(xacro_args: object) -> dict[str, str] | None:
    if xacro_args is None:
        return None
    if not isinstance(xacro_args, Mapping):
        raise InvalidInput(f"xacro_args must map argument names to values, got {xacro_args!r}")
    if not all(isinstance(k, str) for k in xacro_args):
        raise InvalidInput(f"xacro_args' names must be strings, got {list(xacro_args)!r}")
    return {k: v if isinstance(v, str) else str(v) for k, v in xacro_args.items()} or None


def _folders(package_dirs: object) -> tuple[Path, ...] | None:
    """None, one folder (a str or path), or an iterable of them."""
    if package_dirs is None:
        return None
    if isinstance(package_dirs, str | os.PathLike):
        package_dirs = [package_dirs]
    if not isinstance(package_dirs, Iterable) or isinstance(package_dirs, Mapping):
        raise InvalidInput(f"package_dirs must be a folder or a list of folders, got {package_dirs!r}")
    folders = list(package_dirs)
    bad = [d for d in folders if not isinstance(d, str | os.PathLike)]
    if bad:
        raise InvalidInput(f"package_dirs must be folders (paths), got {bad[0]!r}")
    return tuple(Path(d).expanduser() for d in folders)
