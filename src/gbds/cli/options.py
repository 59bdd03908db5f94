"""Options shared by the commands: the robot, the collision checks, options given once, deprecated
spellings, messages in option terms, JSON output. The run parameters are in :mod:`gbds.cli.parameters`,
the value types (numbers and lists as users type them) in :mod:`gbds.cli.values`.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np

from gbds.cli.values import floats, locks, names, number, whole
from gbds.exceptions import InvalidInput
from gbds.robot.collision_backends import COLLISION_BACKENDS
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec
from gbds.robot.task_space import DEFAULT_ORIENTATION_SCALE
from gbds.robot.task_spaces import task_space
from gbds.runs.collisions import COLLISIONS
from gbds.runs.config import flat_names
from gbds.runs.sections import DEFAULT_COLLISIONS

__all__ = [
    "DeprecatedAlias",
    "Once",
    "add_collision_options",
    "add_robot_options",
    "add_scene_options",
    "in_option_terms",
    "option_terms",
    "print_json",
    "robot_from_args",
    "robot_spec",
    "scene_options",
    "typed_robot",
]

#: A port on 127.0.0.1: the viewers' ``--port`` and ``--view-port``.
PORT = whole(1, 65535)


class _Checked(argparse.Action):
    """An option that stores its value as argparse's ``store`` does, after a check of its own."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        """Store ``values`` after the option's check.

        Args:
            parser: the parser.
            namespace: where the parsed options go.
            values: the option's value.
            option_string: the option as typed.
        """
        self._check(namespace, option_string)
        setattr(namespace, self.dest, self._stored(namespace, values))

    def _check(self, namespace: argparse.Namespace, option_string: str | None) -> None:
        """Refuse the value (raise ``argparse.ArgumentError``) or say something of it, before it is stored."""
        raise NotImplementedError

    def _stored(self, namespace: argparse.Namespace, values: Any) -> Any:
        """What the option holds after this use: the value as given (a mapping option merges it)."""
        return values


class Once(_Checked):
    """A vector option (``--home``, ``--planar-base``): given twice, it is refused instead of replaced."""

    def _check(self, namespace: argparse.Namespace, option_string: str | None) -> None:
        if getattr(namespace, self.dest, None) is not None:
            raise argparse.ArgumentError(self, "must be given once, not twice")


class Merged(_Checked):
    """A mapping option (``--lock A=1 --lock B=2``): each use adds its entries; a key given twice is
    refused."""

    def _check(self, namespace: argparse.Namespace, option_string: str | None) -> None:
        """Nothing to check before the value: :meth:`_stored` checks its keys."""

    def _stored(self, namespace: argparse.Namespace, values: Any) -> Any:
        held = dict(getattr(namespace, self.dest, None) or {})
        twice = sorted(set(held) & set(values))
        if twice:
            raise argparse.ArgumentError(self, f"must give each joint once, got {', '.join(twice)} twice")
        return {**held, **values}


class DeprecatedAlias(_Checked):
    """An old spelling of an option: stores into the new option's destination and says so on stderr.

    Renamed options keep working under the old spelling for one release.
    """

    def __init__(self, option_strings: Sequence[str], dest: str, new: str, **kwargs: Any) -> None:
        self.new = new
        super().__init__(option_strings, dest, help=argparse.SUPPRESS, **kwargs)

    def _check(self, namespace: argparse.Namespace, option_string: str | None) -> None:
        print(
            f"gbds: warning: {option_string} is deprecated here and goes in the next release; use {self.new}",
            file=sys.stderr,
        )


def add_robot_options(p: argparse.ArgumentParser, optional: bool = False) -> None:
    """Options that choose what of a robot is learned (shared by every command taking ROBOT).

    Every option defaults to None, so that what the user typed can be told from a default
    (:func:`typed_robot`).

    Args:
        p: the command's parser.
        optional: ROBOT may be left out (``explore --resume`` reads it from the run).
    """
    p.add_argument(
        "robot",
        nargs="?" if optional else None,
        help="'coman', a .urdf/.urdf.xacro path, or an example-robot-data name"
        + (" (with --resume it may be left out: the run's)" if optional else ""),
    )
    p.add_argument(
        "--trust-xacro",
        action="store_true",
        help="let the xacro file run Python, read the environment and any file, as xacro would (default: "
        "a robot file is data: arithmetic, math and its own properties; docs/robustness.md)",
    )
    p.add_argument("--end-effector", help="frame whose position is learned")
    p.add_argument(
        "--joints", type=names, action="extend", help="comma-separated learned joints (the others are locked)"
    )
    p.add_argument(
        "--task-axes",
        help="what is learned of the end-effector's pose: letters of xyz (its world position's coordinates, "
        "e.g. xz), pose (position and orientation: a rotation vector relative to the home rotation, "
        "times --orientation-scale), or xyz+x, xyz+y, xyz+z (position and the direction of that "
        "end-effector axis, 5 degrees of freedom) (default xyz)",
    )
    p.add_argument(
        "--orientation-scale",
        type=number(positive=True),
        metavar="S",
        help="with --task-axes pose or xyz+AXIS: the length [m/rad] one radian of orientation weighs in the "
        f"task space (default {DEFAULT_ORIENTATION_SCALE:g})",
    )
    p.add_argument(
        "--planar-base",
        type=floats,
        action=Once,
        metavar="XMIN,XMAX,YMIN,YMAX",
        help="add prismatic base joints base_x, base_y with these ranges [m]",
    )
    p.add_argument(
        "--home",
        type=floats,
        action=Once,
        metavar="Q1,...,Qn",
        help="home posture q_home [m, rad] (default: the description's)",
    )
    p.add_argument(
        "--lock",
        type=locks,
        action=Merged,
        metavar="NAME=VALUE,...",
        help="values [m, rad] of joints not learned (default: the description's home, else 0); "
        "gbds info lists them",
    )


def add_collision_options(p: argparse.ArgumentParser, what: str, default: str | None = None) -> None:
    """``--collisions``, ``--obstacles`` and ``--collision-backend``: the mode, file and backend of
    RunConfig's collision section (docs/collisions.md).

    Args:
        p: the command's parser.
        what: what the command does with the checks, for the help.
        default: ``--collisions``' default (None: unset, so that ``explore --resume`` sees what was typed).
    """
    p.add_argument(
        "--collisions",
        choices=COLLISIONS,
        default=default,
        help=f"{what}: none (the paper's), self, or all: also the --obstacles file's obstacles and floor "
        f"(default {DEFAULT_COLLISIONS['mode']})",
    )
    _add_obstacles_option(p, "collisions all: the obstacles file (obstacles and floor, JSON)")
    p.add_argument(
        "--collision-backend",
        choices=COLLISION_BACKENDS.names(),
        help="the collision checks' backend: geometric (conservative shapes, compiled) or coal (the URDF's "
        f"exact geometry) (default {DEFAULT_COLLISIONS['backend']})",
    )


def add_scene_options(p: argparse.ArgumentParser) -> None:
    """What a viewer's scene shows besides the robot (replay, ik --view): read by :func:`scene_options`.

    Args:
        p: the command's parser.
    """
    p.add_argument(
        "--collision-geometry",
        action="store_true",
        help="draw the robot's collision geometry (what the collision checks see) instead of its visuals",
    )
    _add_obstacles_option(p, "an obstacles file (docs/collisions.md) drawn in the scene")


def _add_obstacles_option(p: argparse.ArgumentParser, help_text: str) -> None:
    """``--obstacles``, the one obstacles file option of every command that takes one."""
    p.add_argument("--obstacles", help=help_text)


def typed_robot(args: argparse.Namespace) -> dict[str, Any]:
    """The robot options the user typed, as robot spec keys (``spec`` for ROBOT).

    Args:
        args: the parsed options of :func:`add_robot_options`.

    Returns:
        Only the keys of options given on the command line.
    """
    typed: dict[str, Any] = {}
    for key, value in (
        ("spec", args.robot),
        ("end_effector", args.end_effector),
        ("joints", args.joints),
        ("task_axes", args.task_axes),
        ("orientation_scale", args.orientation_scale),
        ("home", args.home),
        ("locked", args.lock),
    ):
        if value is not None:
            typed[key] = value
    if args.planar_base is not None:
        if len(args.planar_base) != 4:
            raise InvalidInput(
                f"--planar-base takes four numbers: XMIN,XMAX,YMIN,YMAX, got {len(args.planar_base)}"
            )
        typed["planar_base"] = [args.planar_base[:2], args.planar_base[2:]]
    return typed


def robot_spec(args: argparse.Namespace) -> dict[str, Any]:
    """The robot options as ``load_robot`` keyword arguments (JSON-ready, as a run's config holds them).

    Args:
        args: the parsed options of :func:`add_robot_options`.

    Returns:
        The robot spec.
    """
    typed = typed_robot(args)
    if "spec" not in typed:
        raise InvalidInput("give the robot: 'coman', a .urdf/.urdf.xacro path, or an example-robot-data name")
    # the keys in the order config.json has always held them
    spec: dict[str, Any] = {"spec": typed.pop("spec"), "task_axes": typed.pop("task_axes", "xyz")}
    scale = typed.pop("orientation_scale", None)
    with option_terms():  # refused as load_robot refuses them
        record = task_space(spec["task_axes"]).record()
    if "orientation_scale" in record:
        # recorded even when not typed, so that the run keeps its scale whatever the default becomes
        spec["orientation_scale"] = record["orientation_scale"] if scale is None else scale
    elif scale is not None:
        raise InvalidInput(
            f"--orientation-scale weighs orientation, which task axes {spec['task_axes']!r} do not hold "
            "(give --task-axes pose or xyz+x, xyz+y, xyz+z)"
        )
    return {**spec, **typed}


def robot_from_args(args: argparse.Namespace) -> Robot:
    """The robot the options describe.

    Args:
        args: the parsed options of :func:`add_robot_options`.

    Returns:
        The loaded robot.
    """
    with option_terms():
        return load_robot_spec(robot_spec(args), trust_xacro=bool(getattr(args, "trust_xacro", False)))


#: The names that messages of the library below use for what ``gbds`` options set: run parameters and
#: robot options.
_FIELDS = set(flat_names()) - {"robot"} | {
    "end_effector",
    "joints",
    "task_axes",
    "orientation_scale",
    "home",
    "locked",
}


def in_option_terms(message: str) -> str:
    """A message about a run parameter or robot option, in the terms of its option.

    Args:
        message: e.g. "noise_weights[0] must be >= 0, got -1.0".

    Returns:
        e.g. "--noise-weights: value 1 must be >= 0, got -1.0" (other messages as they are).
    """
    # "NAME must ...", "NAME[i] must ...", "NAME count 7 must ...": not "targets file not found" (of which?)
    found = re.match(r"(\w+)(?:\[(\d+)\])? ((?:\w+ \S+ )?must .*)", message, re.DOTALL)
    if not found or found.group(1) not in _FIELDS:
        return message
    name, index, rest = found.groups()
    option = f"--{name.replace('_', '-')}"
    return f"{option}: value {int(index) + 1} {rest}" if index is not None else f"{option} {rest}"


@contextmanager
def option_terms() -> Iterator[None]:
    """Within the block, an :class:`~gbds.exceptions.InvalidInput` about a run parameter or a robot
    option names the option (:func:`in_option_terms`).

    Yields:
        Nothing.
    """
    try:
        yield
    except InvalidInput as exc:
        translated = in_option_terms(str(exc))
        if translated == str(exc):
            raise
        raise InvalidInput(translated) from None


def print_json(obj: Any) -> None:
    """Print ``obj`` as indented JSON (numpy arrays and scalars as lists and numbers).

    Args:
        obj: what to print.
    """
    print(json.dumps(obj, indent=2, default=_json_default))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)


def scene_options(args: argparse.Namespace) -> dict[str, Any]:
    """The viewer's ``geometry`` and ``obstacles`` from ``--collision-geometry`` and ``--obstacles``.

    Args:
        args: the parsed options.

    Returns:
        The keyword arguments of ``replay`` and ``show_solutions`` (an obstacles file read and checked).
    """
    from gbds.robot.obstacles import load_obstacles

    obstacles = None if args.obstacles is None else load_obstacles(args.obstacles)
    return {"geometry": "collision" if args.collision_geometry else "visual", "obstacles": obstacles}
