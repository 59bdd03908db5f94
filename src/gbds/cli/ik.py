"""The handlers of ``gbds export`` (a run's learned inverse as one model file) and ``gbds ik`` (joint
angles for targets, from a run folder or a model file); see docs/ik.md."""

from __future__ import annotations

import argparse
import inspect
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from gbds._io import atomic_write_bytes
from gbds._typing import FloatArray
from gbds.cli.options import print_json, scene_options
from gbds.exceptions import GbdsWarning, InvalidInput
from gbds.exploration.targets import load_targets
from gbds.ik.solver import DEFAULT_STEPS, REFINE_MODES, IKSolution, LearnedIK

__all__ = ["DEFAULT_REFINE", "DEFAULT_TOL", "REFINE_MODES", "cmd_export", "cmd_ik"]

_SOLVE = inspect.signature(LearnedIK.solve).parameters
#: The solver's own defaults (``LearnedIK.solve``), so the CLI never states them a second time.
DEFAULT_REFINE: str = _SOLVE["refine"].default
DEFAULT_TOL: float = _SOLVE["tol"].default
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


def targets_of(args: argparse.Namespace, ik: LearnedIK) -> FloatArray:
    """The targets of ``--target`` or ``--targets`` (exactly one of them).

    Args:
        args: the parsed options (``target``: a list of floats or None; ``targets``: a path or None).
        ik: the solver (its robot's task dimension and home position).

    Returns:
        The targets (N, k) [m].
    """
    robot = ik.robot
    if (args.target is None) == (args.targets is None):
        how = "not both" if args.target is not None else "one is needed"
        raise InvalidInput(f"give either --target {','.join(robot.task_axes)} or --targets FILE ({how})")
    if args.target is not None:
        if len(args.target) != robot.n_task:
            raise InvalidInput(
                f"--target must have {robot.n_task} values ({','.join(robot.task_axes)}) [m], "
                f"got {len(args.target)}"
            )
        return np.asarray([args.target], dtype=np.float64)
    return load_targets(args.targets, robot.home_position, robot.n_task, robot.task_axes)


def _numbers(values: Any, digits: int = 4) -> str:
    return ", ".join(f"{v:.{digits}f}" for v in np.asarray(values, dtype=np.float64))


def summary_of(s: IKSolution, tol: float) -> dict[str, Any]:
    """How many targets were reached, the median error and how many lie outside the explored region.

    Args:
        s: the batch solution (N answers).
        tol: the tolerance [m].

    Returns:
        ``targets``, ``reached``, ``tol_m``, ``median_error_m``, ``outside`` and, with collision checks,
        ``collision_free`` (how many answers are).
    """
    summary = {
        "targets": len(s.error),
        "reached": int(np.count_nonzero(s.reached)),
        "tol_m": tol,
        "median_error_m": float(np.median(s.error)),
        "outside": int(np.count_nonzero(~s.explored)),
    }
    if s.collision_free is not None:
        summary["collision_free"] = int(np.count_nonzero(s.collision_free))
    return summary


def summary_line(summary: dict[str, Any]) -> str:
    """The terminal's summary line.

    Args:
        summary: what :func:`summary_of` returns.

    Returns:
        "N targets: R reached within TOL mm, median error E mm; U outside the explored region".
    """
    free = f"; {summary['collision_free']} collision-free" if "collision_free" in summary else ""
    return (
        f"{summary['targets']} targets: {summary['reached']} reached within {summary['tol_m'] * 1e3:g} mm, "
        f"median error {summary['median_error_m'] * 1e3:.4g} mm; {summary['outside']} outside the "
        f"explored region{free}"
    )


def rows_of(X: FloatArray, s: IKSolution) -> list[dict[str, Any]]:
    """One JSON-ready row per target.

    Args:
        X: the targets (N, k) [m].
        s: their batch solution.

    Returns:
        Per target: ``target``, ``q``, ``position``, ``reached``, ``error_m``, ``explored``, ``steps``.
    """
    return [
        {
            "target": X[i].tolist(),
            "q": s.q[i].tolist(),
            "position": s.position[i].tolist(),
            "reached": bool(s.reached[i]),
            "error_m": float(s.error[i]),
            "explored": bool(s.explored[i]),
            "steps": int(s.steps[i]),
        }
        for i in range(len(X))
    ]


def _print_rows(rows: list[dict[str, Any]]) -> None:
    print(f"{'#':>4}  {'target [m]':<30} {'reached':<8} {'error [mm]':>11}  {'explored':<9} q [rad, m]")
    for i, row in enumerate(rows, 1):
        target = f"({_numbers(row['target'])})"
        print(
            f"{i:>4}  {target:<30} {'yes' if row['reached'] else 'no':<8} {row['error_m'] * 1e3:>11.4f}  "
            f"{'yes' if row['explored'] else 'no':<9} {_numbers(row['q'])}"
        )


def write_csv(path: Path, joint_names: tuple[str, ...], s: IKSolution) -> None:
    """The solutions as a CSV file, written atomically: the joint names then ``reached,error_m,explored``
    as header, one row per target (q [rad, m], 1/0, [m], 1/0).

    Args:
        path: the file.
        joint_names: the robot's joint names (n).
        s: the batch solution.
    """
    if path.is_dir():
        raise InvalidInput(f"--out {path} is a folder, not a file")
    lines = [",".join([*joint_names, "reached", "error_m", "explored"])]
    for q, reached, error, explored in zip(s.q, s.reached, s.error, s.explored, strict=True):
        values = [repr(float(v)) for v in q]
        lines.append(",".join([*values, str(int(reached)), repr(float(error)), str(int(explored))]))
    try:
        atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())
    except FileNotFoundError:
        raise InvalidInput(f"cannot write --out {path}: its folder does not exist") from None
    except PermissionError:
        raise InvalidInput(f"cannot write --out {path}: permission denied") from None


def cmd_ik(args: argparse.Namespace) -> int:
    """``gbds ik SOURCE (--target x,y,z | --targets FILE)``: joint angles for targets, one row each and a
    summary; targets outside the explored region give one warning.

    Args:
        args: the parsed options (``source``, ``target``, ``targets``, ``refine``, ``tol``,
            ``max_steps``, ``json``, ``out``, ``view``, ``html``, ``port``, ``collision_geometry``,
            ``obstacles``).

    Returns:
        The exit code.
    """
    ik = load_source(args.source)
    X = targets_of(args, ik)
    s = ik.solve(X, refine=args.refine, tol=args.tol, max_steps=args.max_steps)
    summary = summary_of(s, args.tol)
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
        print_json(
            {
                "source": str(ik.source),
                "refine": args.refine,
                "joint_names": list(ik.robot.joint_names),
                "rows": rows,
                "summary": summary,
            }
        )
    else:
        _print_rows(rows)
        print(summary_line(summary))
        if args.out is not None:
            print(f"wrote {args.out}")
    if args.view or args.html is not None:
        from gbds.viewer.solutions import show_solutions  # meshcat only when asked for

        page = show_solutions(ik.robot, X, s, html=args.html, port=args.port, **scene_options(args))
        if page is not None and not args.json:
            print(f"wrote {page}")
    return 0
