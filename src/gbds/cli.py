"""The ``gbds`` command line: argument parsing only; every command is a thin call into the library."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from gbds.exceptions import GbdsError, InvalidInput

__all__ = ["main"]

Handler = Callable[[argparse.Namespace], int]


def _floats(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _names(text: str) -> list[str]:
    return [v.strip() for v in text.split(",") if v.strip()]


def add_robot_options(p: argparse.ArgumentParser) -> None:
    """Options that choose what of a robot is learned (shared by every command taking ROBOT)."""
    p.add_argument("robot", help="'coman', a .urdf/.urdf.xacro path, or an example-robot-data name")
    p.add_argument("--end-effector", help="frame whose position is learned")
    p.add_argument("--joints", type=_names, help="comma-separated learned joints (the others are locked)")
    p.add_argument("--task-axes", default="xyz", help="learned end-effector coordinates (default xyz)")
    p.add_argument(
        "--planar-base",
        type=_floats,
        metavar="XMIN,XMAX,YMIN,YMAX",
        help="add prismatic base joints base_x, base_y with these ranges [m]",
    )


def robot_from_args(args: argparse.Namespace) -> Any:
    from gbds.robot import load_robot

    base = None
    if args.planar_base is not None:
        if len(args.planar_base) != 4:
            raise InvalidInput("--planar-base takes four numbers: XMIN,XMAX,YMIN,YMAX")
        x0, x1, y0, y1 = args.planar_base
        base = ((x0, x1), (y0, y1))
    return load_robot(
        args.robot,
        end_effector=args.end_effector,
        joints=args.joints,
        planar_base=base,
        task_axes=args.task_axes,
    )


def print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, default=_json_default))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)


def cmd_robots(args: argparse.Namespace) -> int:
    from gbds.descriptions import builtin_robots, example_robots

    if args.json:
        print_json({"builtin": sorted(builtin_robots()), "example_robot_data": sorted(example_robots())})
        return 0
    print("built-in:")
    for name, path in builtin_robots().items():
        print(f"  {name:<28} {path}")
    erd = example_robots()
    print(f"example-robot-data ({len(erd)}):")
    for name, path in erd.items():
        print(f"  {name:<28} {path.parent.parent.name}/urdf/{path.name}")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    info = robot.info()
    if args.json:
        print_json(info)
        return 0
    print(f"robot: {info['robot']} ({info['source']})")
    print(f"end-effector: {info['end_effector']}  task axes: {info['task_axes']}")
    print(f"{'joint':<24} {'type':<11} {'lower':>9} {'upper':>9} {'home':>9}")
    for j, h in zip(info["joints"], info["home"], strict=True):
        print(f"{j['name']:<24} {j['type']:<11} {j['lower']:>9.4f} {j['upper']:>9.4f} {h:>9.4f}")
    pos = ", ".join(f"{v:.4f}" for v in info["home_position"])
    print(f"end-effector at home [m]: ({pos})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gbds", description="Goal Babbling with Direction Sampling on any URDF robot (Pinocchio)."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("robots", help="list the built-in and example-robot-data robots")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_robots)

    p = sub.add_parser("info", help="joints, limits, end-effector and home posture of a robot")
    add_robot_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gbds`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler = args.func
    try:
        return handler(args)
    except GbdsError as exc:
        message = " ".join(str(exc).split())  # one line, whatever a library below put in the message
        print(f"gbds: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gbds: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader (head, less) went away: not an error of ours, and no traceback for it.
        sys.stdout = None  # type: ignore[assignment]
        return 141


if __name__ == "__main__":
    sys.exit(main())
