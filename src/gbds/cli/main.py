"""The ``gbds`` parser: one sub-command per task, each a thin call into the library
(:mod:`gbds.cli.commands`); errors of the :class:`~gbds.exceptions.GbdsError` family become one line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from gbds.cli import commands
from gbds.cli.options import (
    DeprecatedAlias,
    add_parameter_options,
    add_robot_options,
    count,
    floats,
    names,
)
from gbds.exceptions import GbdsError
from gbds.experiments.protocol import EXPERIMENTS
from gbds.runs.config import RunConfig, method_names

__all__ = ["build_parser", "main"]

Handler = Callable[[argparse.Namespace], int]
#: The alpha radius R [m] and coverage cell edge [m] of ``evaluate`` and ``workspace`` (the paper's R is
#: 0.01 m; docs/protocol.md says why 0.05 m suits our sample densities).
ALPHA_RADIUS, CELL = 0.05, 0.1


def _add_robots(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("robots", help="list the built-in and example-robot-data robots")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_robots)


def _add_info(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("info", help="joints, limits, end-effector and home posture of a robot")
    add_robot_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=commands.cmd_info)


def _add_explore(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "explore", help="explore and learn: Goal Babbling or Direction Sampling into a run folder"
    )
    add_robot_options(p)
    p.add_argument(
        "--method",
        choices=method_names(),
        default=RunConfig.method,
        help="gb: Goal Babbling, ds: Direction Sampling, active: Direction Sampling towards new space",
    )
    p.add_argument("--samples", type=count, help=f"sample budget (default {RunConfig.samples:g})")
    p.add_argument("--seed", type=int)
    p.add_argument("--targets", help="Goal Babbling's targets: a named set (grid45, ...) or a CSV/.npy file")
    p.add_argument("--eval-targets", type=names, help="target sets of the learning curve (default grid45)")
    p.add_argument("--noise-weights", type=floats, metavar="W1,...,Wn", help="per-joint noise weights w")
    p.add_argument("--home", type=floats, metavar="Q1,...,Qn", help="home posture q_home [m, rad]")
    p.add_argument("--out", type=Path, help="run folder (default runs/ROBOT-METHOD-seedS-TIME)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--view", action="store_true", help="watch the exploration live in a browser (meshcat)")
    p.add_argument(
        "--view-port", type=int, help="the viewer's port on 127.0.0.1 (default: 7000 or the next free)"
    )
    group = p.add_argument_group("parameters (docs/protocol.md)")
    add_parameter_options(group)
    group.add_argument("--keep", type=names, metavar="N1,N2", help="sample counts whose learner is kept")
    p.set_defaults(func=commands.cmd_explore)


def _add_volume_options(p: argparse.ArgumentParser) -> None:
    """``--alpha-radius`` and ``--cell``, and their old spellings ``--radius`` and ``--voxel``."""
    p.add_argument(
        "--alpha-radius", type=float, default=ALPHA_RADIUS, help=f"alpha radius R [m] ({ALPHA_RADIUS})"
    )
    p.add_argument("--cell", type=float, default=CELL, help=f"voxel edge of volume and coverage [m] ({CELL})")
    p.add_argument("--radius", type=float, dest="alpha_radius", action=DeprecatedAlias, new="--alpha-radius")
    p.add_argument("--voxel", type=float, dest="cell", action=DeprecatedAlias, new="--cell")


def _add_evaluate(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("evaluate", help="reaching errors (noise off) of a run's learner on a target set")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--targets", help="a named set or a CSV/.npy file (default: the run's first eval set)")
    p.add_argument("--at", type=count, help="the checkpoint to evaluate (default: last)")
    _add_volume_options(p)
    p.add_argument("--truth-samples", type=count, default=1_000_000, help="ground truth size")
    p.add_argument("--no-workspace", action="store_true", help="reaching errors only")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=commands.cmd_evaluate)


def _add_replay(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "replay", help="replay a saved run as a meshcat animation, or write it as one HTML file"
    )
    p.add_argument("run_dir", type=Path)
    p.add_argument(
        "--html", type=Path, help="write a standalone HTML file (works offline) instead of serving"
    )
    p.add_argument("--every", type=int, help="one animation frame every K samples (default: ~300 frames)")
    p.add_argument("--port", type=int, help="port on 127.0.0.1 when serving")
    p.add_argument("--no-targets", action="store_true", help="do not draw the training targets")
    p.add_argument("--ground-truth", type=Path, help="a workspace mesh (.ply/.stl/.glb) drawn translucent")
    p.set_defaults(func=commands.cmd_replay)


def _add_plot(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("plot", help="PNG figures of a run: learning curve, workspace projections")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--out", type=Path, help="folder for the PNGs (default RUN_DIR/plots)")
    p.set_defaults(func=commands.cmd_plot)


def _add_workspace(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "workspace", help="the reachable workspace by motor babbling: alpha, voxel, hull volumes"
    )
    add_robot_options(p)
    p.add_argument("--samples", type=count, default=3_000_000, help="configurations (3e6)")
    _add_volume_options(p)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--mesh", type=Path, help="write the alpha shape's boundary (.ply, .stl, .glb)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=commands.cmd_workspace)


def _add_reproduce(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "reproduce", help="the paper's experiments: Fig. 2a, Tables 1-3, with the paper beside"
    )
    p.add_argument("what", nargs="+", choices=[*EXPERIMENTS, "all"])
    p.add_argument("--runs", type=int, help="runs (seeds) per row (5; quick: 2)")
    p.add_argument("--quick", action="store_true", help="small budgets: minutes instead of half an hour")
    p.add_argument(
        "--out", type=Path, default=Path("docs/results"), help="tables, figures, runs/ (docs/results)"
    )
    p.add_argument("--scheduler", help="a Dask scheduler address (tcp://host:port): run the sweep there")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.set_defaults(func=commands.cmd_reproduce)


def build_parser() -> argparse.ArgumentParser:
    """The ``gbds`` parser with all its sub-commands.

    Returns:
        The parser; each sub-command sets ``func``, its handler.
    """
    parser = argparse.ArgumentParser(
        prog="gbds", description="Goal Babbling with Direction Sampling on any URDF robot (Pinocchio)."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (
        _add_robots,
        _add_info,
        _add_explore,
        _add_evaluate,
        _add_replay,
        _add_plot,
        _add_workspace,
        _add_reproduce,
    ):
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gbds`` console script.

    Args:
        argv: the arguments (default: the command line).

    Returns:
        The exit code: 0, 1 for failed sweep jobs, 2 for a :class:`~gbds.exceptions.GbdsError`, 130 on
        Ctrl-C, 141 when the reader of the output went away.
    """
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
