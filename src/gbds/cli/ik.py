"""The handlers of ``gbds export`` (a run's learned inverse as one model file) and ``gbds ik`` (joint
angles for targets, from a run folder or a model file); see docs/ik.md."""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import math
import textwrap
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from gbds._io import atomic_writer
from gbds._typing import FloatArray
from gbds.cli.options import PORT, Once, add_scene_options, scene_options
from gbds.cli.values import floats, number, whole
from gbds.exceptions import GbdsWarning, InvalidInput, WriteError
from gbds.exploration.targets import load_targets
from gbds.ik.solution import IKSolution
from gbds.ik.solver import DEFAULT_STEPS, REFINE_MODES, LearnedIK
from gbds.robot.task_space import TaskSpace

__all__ = ["DEFAULT_ANGLE_TOL_DEG", "DEFAULT_REFINE", "DEFAULT_TOL", "REFINE_MODES", "cmd_export", "cmd_ik"]

_SOLVE = inspect.signature(LearnedIK.solve).parameters
#: The solver's own defaults (``LearnedIK.solve``), so the CLI never states them a second time.
DEFAULT_REFINE: str = _SOLVE["refine"].default
DEFAULT_TOL: float = _SOLVE["tol"].default
#: ``--angle-tol`` [deg]: the solver's angle tolerance, shown in degrees.
DEFAULT_ANGLE_TOL_DEG: float = round(math.degrees(_SOLVE["angle_tol"].default), 12)
#: Targets ``gbds ik`` solves at once: its memory stays bounded whatever the number of targets.
BATCH = 10_000
#: The help text of ``--max-steps``.
STEPS_HELP = (
    ", ".join(f"{DEFAULT_STEPS[m]} for {m}" for m in REFINE_MODES if DEFAULT_STEPS[m])
    + "; feedback counts its probes, one per joint, and gets n + 11 on arms of more than 9 joints"
)


def cmd_export(args: argparse.Namespace) -> int:
    """``gbds export RUN MODEL_FILE [--at N]``: write a run's learned inverse as one model file.

    Args:
        args: the parsed options (``run_dir``, ``model_file``, ``at``).

    Returns:
        The exit code.
    """
    ik = LearnedIK.from_run(args.run_dir, at=args.at)
    ik.save(args.model_file)
    print(
        f"wrote {args.model_file} ({ik.learner.n_prototypes} prototypes, "
        f"{len(ik.region.keys)} explored voxels)"
    )
    return 0


def load_source(source: Path) -> LearnedIK:
    """The learned inverse of a run folder (a directory) or of a model file.

    Args:
        source: the run folder or the model file.

    Returns:
        The solver (a run folder's last checkpoint).
    """
    if source.is_dir():
        return LearnedIK.from_run(source)
    if not source.exists():
        raise InvalidInput(f"no run folder or model file at {source}")
    return LearnedIK.from_file(source)


def _input_names(space: TaskSpace) -> str:
    """The values of one target as ``--target`` takes them, those of the task space's target files:
    ``x,y,z`` (the task axes), or for a task space with orientation ``x,y,z,rx,ry,rz`` (the world rotation
    vector)."""
    return ",".join(space.target_columns)


def targets_of(args: argparse.Namespace, ik: LearnedIK) -> FloatArray:
    """The targets of ``--target`` or ``--targets`` (exactly one of them).

    Args:
        args: the parsed options (``target``: a list of floats or None; ``targets``: a path or None).
        ik: the solver (its robot's task space and home pose).

    Returns:
        The targets (N, k): task vectors (for a task space with orientation from x, y, z [m] and the world
        rotation vector rx, ry, rz [rad], :meth:`~gbds.robot.task_space.TaskSpace.targets`).
    """
    robot = ik.robot
    space = robot.task_space
    names = _input_names(space)
    if (args.target is None) == (args.targets is None):
        how = "not both" if args.target is not None else "one is needed"
        raise InvalidInput(f"give either --target {names} or --targets FILE ({how})")
    if args.target is not None:
        need = len(space.target_columns)
        if len(args.target) != need:
            raise InvalidInput(
                f"--target must have {need} values ({names}) {space.target_units}, got {len(args.target)}"
            )
        return space.targets(np.asarray([args.target], dtype=np.float64), "--target")
    return load_targets(args.targets, robot)


def _numbers(values: Any, digits: int = 4) -> str:
    return ", ".join(f"{v:.{digits}f}" for v in np.asarray(values, dtype=np.float64))


def summary_of(s: IKSolution, tol: float, angle_tol: float | None = None) -> dict[str, Any]:
    """How many targets were reached, the median error and how many lie outside the explored region.

    Args:
        s: the batch solution (N answers).
        tol: the tolerance [m].
        angle_tol: the angle tolerance [rad] (task spaces with orientation).

    Returns:
        ``targets``, ``reached``, ``tol_m``, ``median_error_m``, for a task space with orientation
        ``angle_tol_deg``, ``median_angle_error_deg`` and ``max_angle_error_deg``, then ``outside`` and,
        with collision checks, ``collision_free`` (how many answers are).
    """
    summary: dict[str, Any] = {
        "targets": len(s.error),
        "reached": int(np.count_nonzero(s.reached)),
        "tol_m": tol,
        "median_error_m": float(np.median(s.error)),
    }
    if s.angle_error is not None:
        summary["angle_tol_deg"] = math.degrees(angle_tol if angle_tol is not None else math.nan)
        summary["median_angle_error_deg"] = math.degrees(float(np.median(s.angle_error)))
        summary["max_angle_error_deg"] = math.degrees(float(np.max(s.angle_error)))
    summary["outside"] = int(np.count_nonzero(~s.explored))
    if s.collision_free is not None:
        summary["collision_free"] = int(np.count_nonzero(s.collision_free))
    return summary


def summary_line(summary: dict[str, Any]) -> str:
    """The terminal's summary line.

    Args:
        summary: what :func:`summary_of` returns.

    Returns:
        "N targets: R reached within TOL mm, median error E mm; U outside the explored region" (with
        orientation: "within TOL mm and A deg, median error E mm and F deg").
    """
    free = f"; {summary['collision_free']} collision-free" if "collision_free" in summary else ""
    within, median = f"{summary['tol_m'] * 1e3:g} mm", f"{summary['median_error_m'] * 1e3:.4g} mm"
    if "angle_tol_deg" in summary:
        within += f" and {summary['angle_tol_deg']:g} deg"
        median += f" and {summary['median_angle_error_deg']:.4g} deg"
    return (
        f"{summary['targets']} targets: {summary['reached']} reached within {within}, median error {median}; "
        f"{summary['outside']} outside the explored region{free}"
    )


def rows_of(X: FloatArray, s: IKSolution) -> Iterator[dict[str, Any]]:
    """One JSON-ready row per target, made as they are read (a million targets never all at once).

    Args:
        X: the targets (N, k) [m].
        s: their batch solution.

    Yields:
        Per target: ``target`` and ``position`` (task vectors), ``q``, ``reached``, ``error_m`` (the
        position error), for a task space with orientation ``angle_error_deg``, ``explored``, ``steps``.
    """
    for i in range(len(X)):
        row: dict[str, Any] = {
            "target": X[i].tolist(),
            "q": s.q[i].tolist(),
            "position": s.position[i].tolist(),
            "reached": bool(s.reached[i]),
            "error_m": float(s.error[i]),
        }
        if s.angle_error is not None:
            row["angle_error_deg"] = math.degrees(float(s.angle_error[i]))
        row.update(explored=bool(s.explored[i]), steps=int(s.steps[i]))
        yield row


def _print_rows(rows: Iterator[dict[str, Any]], angles: bool) -> None:
    """The terminal's table; for a task space with orientation the targets' positions and an angle column."""
    angle = f" {'angle [deg]':>11}" if angles else ""
    print(
        f"{'#':>4}  {'target [m]':<30} {'reached':<8} {'error [mm]':>11}{angle}  {'explored':<9} q [rad, m]"
    )
    for i, row in enumerate(rows, 1):
        target = f"({_numbers(row['target'][:3] if angles else row['target'])})"
        angle = f" {row['angle_error_deg']:>11.4f}" if angles else ""
        reached = "yes" if row["reached"] else "no"
        print(
            f"{i:>4}  {target:<30} {reached:<8} {row['error_m'] * 1e3:>11.4f}{angle}  "
            f"{'yes' if row['explored'] else 'no':<9} {_numbers(row['q'])}"
        )


def _print_json(head: dict[str, Any], rows: Iterator[dict[str, Any]], summary: dict[str, Any]) -> None:
    """``{**head, "rows": [...], "summary": ...}`` as :func:`print_json` prints it, a row at a time."""
    mark = "\u0000rows\u0000"  # no string of a head holds a NUL: the split is at the rows
    text = json.dumps({**head, "rows": mark, "summary": summary}, indent=2)
    before, after = text.split(json.dumps(mark))
    print(before + "[")
    for i, row in enumerate(rows):
        print(("," if i else "") + textwrap.indent(json.dumps(row, indent=2), "    "), end="\n")
    print("  ]" + after)


def solve_in_batches(ik: LearnedIK, X: FloatArray, **options: Any) -> IKSolution:
    """``ik.solve(X, **options)``, :data:`BATCH` targets at a time: the solver's memory stays bounded
    whatever the number of targets (its answers are the same: each target is solved on its own).

    Args:
        ik: the solver.
        X: the targets (N, k).
        options: :meth:`~gbds.ik.solver.LearnedIK.solve`'s options.

    Returns:
        The batch solution of all N targets.
    """
    parts = [ik.solve(X[i : i + BATCH], **options) for i in range(0, len(X), BATCH)]
    if len(parts) == 1:
        return parts[0]
    joined: dict[str, Any] = {
        f.name: None
        if getattr(parts[0], f.name) is None
        else np.concatenate([getattr(p, f.name) for p in parts])
        for f in dataclasses.fields(IKSolution)
    }
    return IKSolution(**joined)


def write_csv(path: Path, joint_names: tuple[str, ...], s: IKSolution) -> None:
    """The solutions as a CSV file, written atomically a row at a time: the joint names then
    ``reached,error_m,explored`` as header (with ``angle_error_deg`` after ``error_m`` for a task space with
    orientation), one row per target (q [rad, m], 1/0, [m], ([deg],) 1/0).

    Args:
        path: the file.
        joint_names: the robot's joint names (n).
        s: the batch solution.
    """
    angle = [] if s.angle_error is None else ["angle_error_deg"]
    angles = [None] * len(s.q) if s.angle_error is None else s.angle_error
    try:
        with atomic_writer(path) as fh:
            fh.write((",".join([*joint_names, "reached", "error_m", *angle, "explored"]) + "\n").encode())
            rows = zip(s.q, s.reached, s.error, angles, s.explored, strict=True)
            for q, reached, error, a, explored in rows:
                values = [repr(float(v)) for v in q]
                degrees = [] if a is None else [repr(math.degrees(float(a)))]
                line = [*values, str(int(reached)), repr(float(error)), *degrees, str(int(explored))]
                fh.write((",".join(line) + "\n").encode())
    except WriteError as exc:
        raise type(exc)(f"--out: {exc}") from None


def cmd_ik(args: argparse.Namespace) -> int:
    """``gbds ik SOURCE (--target x,y,z[,rx,ry,rz] | --targets FILE)``: joint angles for targets, one row
    each and a summary; targets outside the explored region give one warning.

    Args:
        args: the parsed options (``source``, ``target``, ``targets``, ``refine``, ``tol``,
            ``angle_tol`` [deg], ``max_steps``, ``json``, ``out``, ``view``, ``html``, ``port``,
            ``no_frames``, ``collision_geometry``, ``obstacles``, ``path``).

    Returns:
        The exit code.
    """
    ik = load_source(args.source)
    X = targets_of(args, ik)
    angle_tol = math.radians(args.angle_tol)
    if args.path:
        if args.refine != "jacobian":
            raise InvalidInput("--path solves the targets in order with --refine jacobian")
        X = np.atleast_2d(X)
        s = ik.solve_path(X, tol=args.tol, max_steps=args.max_steps, angle_tol=angle_tol)
    else:
        s = solve_in_batches(
            ik, X, refine=args.refine, tol=args.tol, max_steps=args.max_steps, angle_tol=angle_tol
        )
    summary = summary_of(s, args.tol, angle_tol)
    if summary["outside"]:
        n = summary["outside"]
        warnings.warn(
            f"{n} target{'s lie' if n != 1 else ' lies'} outside the region the run explored; "
            f"{'their answers are' if n != 1 else 'its answer is'} extrapolated",
            GbdsWarning,
            stacklevel=2,
        )
    if args.out is not None:
        write_csv(args.out, ik.robot.joint_names, s)
    rows = rows_of(X, s)
    if args.json:
        head = {
            "source": str(ik.source),
            "refine": args.refine,
            "joint_names": list(ik.robot.joint_names),
            "coordinates": list(ik.robot.task_space.coordinate_names),
        }
        _print_json(head, rows, summary)
    else:
        _print_rows(rows, s.angle_error is not None)
        print(summary_line(summary))
        if args.out is not None:
            print(f"wrote {args.out}")
    if args.view or args.html is not None:
        from gbds.viewer.solutions import show_solutions  # meshcat only when asked for

        page = show_solutions(
            ik.robot,
            X,
            s,
            html=args.html,
            port=args.port,
            show_frames=not args.no_frames,
            **scene_options(args),
        )
        if page is not None and not args.json:
            print(f"wrote {page}")
    return 0


def add_ik_command(sub: argparse._SubParsersAction[Any]) -> None:
    """The ``gbds ik`` sub-command and its options.

    Args:
        sub: the parser's sub-commands.
    """
    p = sub.add_parser("ik", help="joint angles for targets from a run folder or a model file (docs/ik.md)")
    p.add_argument("source", type=Path, help="a run folder or a model file written by gbds export")
    p.add_argument(
        "--target",
        type=floats,
        action=Once,
        metavar="X,Y,Z",
        help="one target [m]; with orientation x,y,z,rx,ry,rz (the world rotation vector log3(R) [rad])",
    )
    p.add_argument(
        "--targets",
        help="targets: a CSV/.npy file (N, k) [m] (with orientation x,y,z,rx,ry,rz) or a named set",
    )
    p.add_argument(
        "--refine",
        choices=REFINE_MODES,
        default=DEFAULT_REFINE,
        help=f"refinement of the learned answer (default {DEFAULT_REFINE})",
    )
    p.add_argument(
        "--tol",
        type=number(positive=True),
        default=DEFAULT_TOL,
        help=f"reached within [m] ({DEFAULT_TOL:g})",
    )
    p.add_argument(
        "--angle-tol",
        type=number(positive=True),
        default=DEFAULT_ANGLE_TOL_DEG,
        help=f"and, with orientation, within [deg] ({DEFAULT_ANGLE_TOL_DEG:g})",
    )
    p.add_argument("--max-steps", type=whole(0), help=f"refinement steps at most (default {STEPS_HELP})")
    p.add_argument(
        "--path",
        action="store_true",
        help="the targets are a path: each refined from the previous answer first (needs --refine jacobian)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--out", type=Path, help="write the postures as CSV: joint names, reached, error_m, explored"
    )
    p.add_argument(
        "--view", action="store_true", help="move the robot through the answers in meshcat (Ctrl-C stops)"
    )
    p.add_argument("--html", type=Path, help="write that view as a standalone HTML file instead")
    p.add_argument("--port", type=PORT, help="port on 127.0.0.1 for --view")
    p.add_argument(
        "--no-frames",
        action="store_true",
        help="with orientation: no triads of the target and reached frames",
    )
    add_scene_options(p)
    p.set_defaults(func=cmd_ik)
