"""The ``gbds`` parser: one sub-command per task, each a thin call into the library
(:mod:`gbds.cli.commands`); errors of the :class:`~gbds.exceptions.GbdsError` family, and the parser's
own, become one line ``gbds: error: ...``; a :class:`~gbds.exceptions.GbdsWarning` one line
``gbds: warning: ...``."""

from __future__ import annotations

import argparse
import re
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn, TextIO, TypeAlias

from gbds.cli import commands, ik, options
from gbds.cli.options import PORT, DeprecatedAlias, Once, add_robot_options
from gbds.cli.parameters import add_choice_options, add_parameter_options, run_default
from gbds.cli.values import counts, floats, names, number, whole
from gbds.exceptions import GbdsError, GbdsWarning
from gbds.experiments.protocol import DEFAULT_OUT, EXPERIMENTS
from gbds.exploration.registry import DEFAULT_EXPLORER
from gbds.runs.ahead import AHEAD, AHEAD_MODES
from gbds.runs.sections import DEFAULT_COLLISIONS

__all__ = ["Parser", "build_parser", "main"]

Handler = Callable[[argparse.Namespace], int]
Subcommands: TypeAlias = "argparse._SubParsersAction[Any]"  # generic for type checkers only
#: The alpha radius R [m] and coverage cell edge [m] of ``evaluate`` and ``workspace`` (the paper's R is
#: 0.01 m; docs/protocol.md says why 0.05 m suits our sample densities).
ALPHA_RADIUS, CELL = 0.05, 0.1
#: A value that starts like a negative number ("-1,1,1", "-1.5", "-.5", "-1e-3").
NEGATIVE = re.compile(r"-\.?\d")


class Parser(argparse.ArgumentParser):
    """argparse's parser whose errors are one line ``gbds: error: --samples must be ...`` (exit 2).

    An error about one option's value names the option first and comes without the usage; others (a
    positional argument, a missing one, an unknown option) keep argparse's usage line above it.
    """

    def error(self, message: str) -> NoReturn:
        """Print the error as one line and exit with code 2.

        Args:
            message: argparse's message, e.g. "argument --samples: must be a whole number >= 1, got 1.5".

        Returns:
            Never: it raises ``SystemExit(2)``.
        """
        about = re.fullmatch(r"argument (\S+): (.*)", message, re.DOTALL)
        if about is None or not about.group(1).startswith("-"):
            self.print_usage(sys.stderr)
        if about is not None:
            name, what = about.groups()
            message = f"{name} {what}" if what.startswith("must ") else f"{name}: {what}"
        self.exit(2, f"gbds: error: {' '.join(message.split())}\n")


def _add_robots(sub: Subcommands) -> None:
    p = sub.add_parser("robots", help="list the built-in and example-robot-data robots")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=commands.cmd_robots)


def _add_info(sub: Subcommands) -> None:
    p = sub.add_parser("info", help="joints, limits, end-effector, home posture and frames of a robot")
    add_robot_options(p)
    p.add_argument("--frames", action="store_true", help="list the robot's frames (the valid end-effectors)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=commands.cmd_info)


def _add_fk(sub: Subcommands) -> None:
    p = sub.add_parser("fk", help="the end-effector's task vector for every posture of a file (batch FK)")
    add_robot_options(p)
    p.add_argument(
        "--postures",
        type=Path,
        required=True,
        help="a CSV (one posture per line, one column per learned joint [m, rad]; a header optional) or .npy",
    )
    p.add_argument("--out", type=Path, help="write the task vectors as a CSV file (default: print them)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=commands.cmd_fk)


def _add_explore(sub: Subcommands) -> None:
    p = sub.add_parser(
        "explore", help="explore and learn: Goal Babbling or Direction Sampling into a run folder"
    )
    add_robot_options(p, optional=True)
    # every option defaults to None: with --resume, what the user typed is checked against the run
    components = add_choice_options(p)
    p.add_argument(
        "--samples", type=whole(1), help=f"sample budget, e.g. 1e5 (default {run_default('samples'):g})"
    )
    p.add_argument("--seed", type=whole(0), help=f"the run's seed (default {run_default('seed')})")
    p.add_argument(
        "--eval-targets",
        type=names,
        action="extend",
        help="target sets of the learning curve (default: Goal Babbling's targets; for the other methods "
        "grid45 where the task space is 3-D, else none)",
    )
    p.add_argument(
        "--noise-weights", type=floats, action=Once, metavar="W1,...,Wn", help="per-joint noise weights w"
    )
    options.add_collision_options(p, "check each command and stop the robot before the first contact")
    p.add_argument("--out", type=Path, help="run folder (default runs/ROBOT-METHOD-seedS-TIME)")
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out from its last checkpoint (with --samples N: extend it to N)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--compile-ahead",
        choices=AHEAD_MODES,
        default=AHEAD,
        help="a first run compiles its block kernel in a second process: 'auto' when a core is free "
        f"(no other process running on it), 'on', 'off' (default {AHEAD})",
    )
    p.add_argument("--view", action="store_true", help="watch the exploration live in a browser (meshcat)")
    p.add_argument(
        "--view-port", type=PORT, help="the viewer's port on 127.0.0.1 (default: 7000 or the next free)"
    )
    group = p.add_argument_group("parameters (docs/protocol.md)")
    add_parameter_options(group, components)
    group.add_argument(
        "--keep", type=counts, action="extend", metavar="N1,N2", help="sample counts whose learner is kept"
    )
    p.set_defaults(func=commands.cmd_explore)


def _add_volume_options(p: argparse.ArgumentParser) -> None:
    """``--alpha-radius`` and ``--cell``, and their old spellings ``--radius`` and ``--voxel``."""
    length = number(positive=True)
    p.add_argument(
        "--alpha-radius", type=length, default=ALPHA_RADIUS, help=f"alpha radius R [m] ({ALPHA_RADIUS})"
    )
    p.add_argument(
        "--cell", type=length, default=CELL, help=f"voxel edge of volume and coverage [m] ({CELL})"
    )
    p.add_argument("--radius", type=length, dest="alpha_radius", action=DeprecatedAlias, new="--alpha-radius")
    p.add_argument("--voxel", type=length, dest="cell", action=DeprecatedAlias, new="--cell")


def _add_evaluate(sub: Subcommands) -> None:
    p = sub.add_parser("evaluate", help="reaching errors (noise off) of a run's learner on a target set")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--targets", help="a named set or a CSV/.npy file (default: the run's first eval set)")
    p.add_argument("--at", type=whole(1), help="the checkpoint to evaluate, in samples (default: last)")
    _add_volume_options(p)
    p.add_argument("--truth-samples", type=whole(1), default=1_000_000, help="ground truth size (1e6)")
    p.add_argument("--no-workspace", action="store_true", help="reaching errors only")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=commands.cmd_evaluate)


def _add_replay(sub: Subcommands) -> None:
    p = sub.add_parser(
        "replay", help="replay a saved run as a meshcat animation, or write it as one HTML file"
    )
    p.add_argument("run_dir", type=Path)
    p.add_argument(
        "--html", type=Path, help="write a standalone HTML file (works offline) instead of serving"
    )
    p.add_argument(
        "--every", type=whole(1), help="one animation frame every K samples (default: ~300 frames)"
    )
    p.add_argument("--port", type=PORT, help="port on 127.0.0.1 when serving")
    p.add_argument(
        "--max-points", type=whole(1), help="points of the cloud at most, every m-th sample (default 2e5)"
    )
    p.add_argument("--no-targets", action="store_true", help="do not draw the training targets")
    p.add_argument("--ground-truth", type=Path, help="a workspace mesh (.ply/.stl/.glb) drawn translucent")
    options.add_scene_options(p)
    p.set_defaults(func=commands.cmd_replay)


def _add_plot(sub: Subcommands) -> None:
    p = sub.add_parser("plot", help="PNG figures of a run: learning curve, workspace projections")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--out", type=Path, help="folder for the PNGs (default RUN_DIR/plots)")
    p.set_defaults(func=commands.cmd_plot)


def _add_workspace(sub: Subcommands) -> None:
    p = sub.add_parser(
        "workspace", help="the reachable workspace by motor babbling: alpha, voxel, hull volumes"
    )
    add_robot_options(p)
    p.add_argument("--samples", type=whole(1), default=3_000_000, help="configurations (3e6)")
    _add_volume_options(p)
    p.add_argument("--seed", type=whole(0), default=0)
    p.add_argument("--mesh", type=Path, help="write the alpha shape's boundary (.ply, .stl, .glb)")
    options.add_collision_options(
        p, "keep only the configurations free of collisions", DEFAULT_COLLISIONS["mode"]
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=commands.cmd_workspace)


def _add_reproduce(sub: Subcommands) -> None:
    p = sub.add_parser(
        "reproduce", help="the paper's experiments: Fig. 2a, Tables 1-3, with the paper beside"
    )
    p.add_argument("what", nargs="+", choices=[*EXPERIMENTS, "all"])
    p.add_argument("--runs", type=whole(1), help="runs (seeds) per row (5; quick: 2)")
    p.add_argument("--quick", action="store_true", help="small budgets: minutes instead of half an hour")
    p.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_OUT,
        help=f"folder of the tables, figures and runs/ (default ./{DEFAULT_OUT}; docs/results rewrites the "
        "committed tables)",
    )
    p.add_argument("--scheduler", help="a Dask scheduler address (tcp://host:port): run the sweep there")
    p.add_argument("--workers", type=whole(1), help="local worker processes (default: one per core)")
    p.add_argument("--robot", help="the exploration experiment's robot, a name or file (coman)")
    p.add_argument(
        "--explorers",
        nargs="+",
        help="the exploration experiment's explorers: METHOD or METHOD:FIELD=VALUE,... (docs/protocol.md)",
    )
    p.set_defaults(func=commands.cmd_reproduce)


def _add_export(sub: Subcommands) -> None:
    p = sub.add_parser("export", help="write a run's learned inverse as one portable model file (.npz)")
    p.add_argument("run_dir", type=Path)
    p.add_argument("model_file", type=Path)
    p.add_argument("--at", type=whole(0), help="the checkpoint to export, in samples (default: last)")
    p.set_defaults(func=ik.cmd_export)


def _add_warmup(sub: Subcommands) -> None:
    p = sub.add_parser(
        "warmup", help="compile the exploration kernels now (a first run on a machine does it otherwise)"
    )
    p.add_argument(
        "--method",
        type=names,
        action="extend",
        metavar="M1,M2",
        help=f"the explorers whose kernels to compile (default {DEFAULT_EXPLORER}; 'all': every one)",
    )
    p.add_argument(
        "--collisions",
        choices=("none", "self"),
        default="none",
        help="self: also the default collision backend's kernels and the loop bound to them, which a "
        "first run with --collisions self or all compiles (default none)",
    )
    p.set_defaults(func=commands.cmd_warmup)


def build_parser() -> argparse.ArgumentParser:
    """The ``gbds`` parser with all its sub-commands.

    Returns:
        The parser; each sub-command sets ``func``, its handler.
    """
    parser = Parser(
        prog="gbds", description="Goal Babbling with Direction Sampling on any URDF robot (Pinocchio)."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (
        _add_robots,
        _add_info,
        _add_fk,
        _add_explore,
        _add_evaluate,
        _add_replay,
        _add_plot,
        _add_workspace,
        _add_reproduce,
        _add_export,
        _add_warmup,
        ik.add_ik_command,
    ):
        add(sub)
    return parser


def _options_with_a_value(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string, in every sub-command, that takes one value."""
    found: set[str] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                found |= _options_with_a_value(child)
        elif action.option_strings and action.nargs is None:
            found.update(action.option_strings)
    return found


def join_negative_values(parser: argparse.ArgumentParser, argv: Sequence[str]) -> list[str]:
    """``--opt VALUE`` as ``--opt=VALUE`` where VALUE starts like a negative number.

    argparse takes a token that starts with "-" for an option unless the whole token is one negative
    number ("-1", "-0.5"), so ``--noise-weights -1,1,1`` or ``--sigma -1e-3`` would fail with "expected
    one argument"; joined to their option they parse as users type them.

    Args:
        parser: the parser (its options that take a value).
        argv: the arguments as typed.

    Returns:
        The arguments to parse.
    """
    takes_value = _options_with_a_value(parser)
    out: list[str] = []
    i = 0
    while i < len(argv):
        token = argv[i]
        if token == "--":
            return [*out, *argv[i:]]
        if token in takes_value and i + 1 < len(argv) and NEGATIVE.match(argv[i + 1]):
            out.append(f"{token}={argv[i + 1]}")
            i += 2
        else:
            out.append(token)
            i += 1
    return out


@contextmanager
def one_line_warnings() -> Iterator[None]:
    """Within the block, a :class:`~gbds.exceptions.GbdsWarning` prints as ``gbds: warning: ...`` on stderr
    (one line, without the file and line of the ``warnings.warn`` call); other warnings as Python prints them.

    Yields:
        Nothing; the warning filters and ``warnings.showwarning`` are restored afterwards.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("default", GbdsWarning)
        python_way = warnings.showwarning

        def show(
            message: Warning | str,
            category: type[Warning],
            filename: str,
            lineno: int,
            file: TextIO | None = None,
            line: str | None = None,
        ) -> None:
            if issubclass(category, GbdsWarning):
                print(f"gbds: warning: {' '.join(str(message).split())}", file=sys.stderr)
            else:
                python_way(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield


def _exit_code(exc: SystemExit) -> int:
    """The exit code argparse asked for (0 after ``--help``, 2 after an error)."""
    return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gbds`` console script.

    Args:
        argv: the arguments (default: the command line).

    Returns:
        The exit code: 0, 1 for failed sweep jobs, 2 for a :class:`~gbds.exceptions.GbdsError` or an
        option the parser refuses, 130 on Ctrl-C, 141 when the reader of the output went away.
    """
    parser = build_parser()
    with one_line_warnings():
        try:
            args = parser.parse_args(join_negative_values(parser, sys.argv[1:] if argv is None else argv))
        except SystemExit as exc:
            return _exit_code(exc)
        handler: Handler = args.func
        return _run(handler, args)


def _run(handler: Handler, args: Any) -> int:
    """The handler's exit code, with errors, Ctrl-C and a closed pipe as one line each."""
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
