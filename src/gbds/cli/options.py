"""Options shared by the commands: the robot, the run parameters (their defaults read from
:class:`~gbds.runs.config.RunConfig`), list and count types, JSON output, deprecated spellings."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import fields
from typing import Any

import numpy as np

from gbds.exceptions import InvalidInput
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec
from gbds.runs.config import RunConfig

__all__ = [
    "DeprecatedAlias",
    "add_parameter_options",
    "add_robot_options",
    "count",
    "floats",
    "names",
    "parse_counts",
    "print_json",
    "robot_from_args",
    "robot_spec",
]

#: The help of each RunConfig field that ``gbds explore`` sets by an option of the same name (dashes for
#: underscores); the default shown is the field's own.
PARAMETER_HELP = {
    "radius": "learner radius d [m]",
    "learning_rate": "learning rate eta",
    "sigma": "noise amplitude sigma",
    "sigma_delta": "noise drift sigma_delta",
    "noise_scale": "target offset [m] that counts as one noise unit",
    "eff_max": "clip of w_eff",
    "prismatic_scale": "radians one metre of prismatic travel counts as",
    "steps": "Goal Babbling: path steps L",
    "p_home": "Goal Babbling: probability of a return home per path",
    "step_width": "Direction Sampling: step width eps [m]",
    "home_period": "Direction Sampling: home posture every N samples",
    "cell": "active: occupancy cell edge [m]",
    "p_random": "active: probability of a uniform direction",
    "max_tries": "active: directions towards one goal before it is given up",
    "transit_step": "active: target step through visited cells [m]",
    "eval_every": "evaluate every N samples",
    "checkpoint_every": "resume point every N samples",
}


def floats(text: str) -> list[float]:
    """An option's comma-separated numbers.

    Args:
        text: what the user typed, e.g. ``"0.1,0.1,0.5"``.

    Returns:
        The numbers.
    """
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def names(text: str) -> list[str]:
    """An option's comma-separated names.

    Args:
        text: what the user typed, e.g. ``"grid45,front1"``.

    Returns:
        The names, stripped, empty ones dropped.
    """
    return [v.strip() for v in text.split(",") if v.strip()]


def count(text: str) -> int:
    """A sample count as typed: ``1e5`` or ``100000``.

    Args:
        text: what the user typed.

    Returns:
        The count.
    """
    try:
        return int(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of samples, got {text!r}") from None


def parse_counts(values: Sequence[str | int | float]) -> list[int]:
    """Sample counts such as ``1e4`` or ``60000`` as ints.

    Args:
        values: the counts as typed.

    Returns:
        The counts.
    """
    try:
        return [int(float(v)) for v in values]
    except ValueError:
        raise InvalidInput(f"sample counts must be numbers, got {list(values)}") from None


class DeprecatedAlias(argparse.Action):
    """An old spelling of an option: stores into the new option's destination and says so on stderr.

    Renamed options keep working under the old spelling for one release.
    """

    def __init__(self, option_strings: Sequence[str], dest: str, new: str, **kwargs: Any) -> None:
        self.new = new
        super().__init__(option_strings, dest, help=argparse.SUPPRESS, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        """Store ``values`` and warn that ``option_string`` is deprecated.

        Args:
            parser: the parser.
            namespace: where the parsed options go.
            values: the option's value.
            option_string: the old spelling the user typed.
        """
        print(
            f"gbds: warning: {option_string} is deprecated here and goes in the next release; use {self.new}",
            file=sys.stderr,
        )
        setattr(namespace, self.dest, values)


def add_robot_options(p: argparse.ArgumentParser) -> None:
    """Options that choose what of a robot is learned (shared by every command taking ROBOT).

    Args:
        p: the command's parser.
    """
    p.add_argument("robot", help="'coman', a .urdf/.urdf.xacro path, or an example-robot-data name")
    p.add_argument("--end-effector", help="frame whose position is learned")
    p.add_argument("--joints", type=names, help="comma-separated learned joints (the others are locked)")
    p.add_argument("--task-axes", default="xyz", help="learned end-effector coordinates (default xyz)")
    p.add_argument(
        "--planar-base",
        type=floats,
        metavar="XMIN,XMAX,YMIN,YMAX",
        help="add prismatic base joints base_x, base_y with these ranges [m]",
    )


def add_parameter_options(group: argparse._ArgumentGroup) -> None:
    """One option per run parameter of :data:`PARAMETER_HELP`, its default shown from RunConfig.

    Args:
        group: the argument group to add them to (unset options keep RunConfig's defaults).
    """
    by_name = {f.name: f for f in fields(RunConfig)}
    for name, text in PARAMETER_HELP.items():
        default = by_name[name].default
        kind = by_name[name].type
        convert = count if name.endswith("_every") else (int if kind == "int" else float)
        group.add_argument(f"--{name.replace('_', '-')}", type=convert, help=f"{text} ({default:g})")


def robot_spec(args: argparse.Namespace) -> dict[str, Any]:
    """The robot options as ``load_robot`` keyword arguments (JSON-ready, as a run's config holds them).

    Args:
        args: the parsed options of :func:`add_robot_options`.

    Returns:
        The robot spec.
    """
    spec: dict[str, Any] = {"spec": args.robot, "task_axes": args.task_axes}
    if args.end_effector:
        spec["end_effector"] = args.end_effector
    if args.joints:
        spec["joints"] = args.joints
    if args.planar_base is not None:
        if len(args.planar_base) != 4:
            raise InvalidInput("--planar-base takes four numbers: XMIN,XMAX,YMIN,YMAX")
        spec["planar_base"] = [args.planar_base[:2], args.planar_base[2:]]
    return spec


def robot_from_args(args: argparse.Namespace) -> Robot:
    """The robot the options describe.

    Args:
        args: the parsed options of :func:`add_robot_options`.

    Returns:
        The loaded robot.
    """
    return load_robot_spec(robot_spec(args))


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
