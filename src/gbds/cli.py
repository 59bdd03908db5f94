"""The ``gbds`` command line: argument parsing only; every command is a thin call into the library."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import fields
from pathlib import Path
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


def robot_spec(args: argparse.Namespace) -> dict[str, Any]:
    """The robot options as ``load_robot`` keyword arguments (JSON-ready, as a run's config holds them)."""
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


def robot_from_args(args: argparse.Namespace) -> Any:
    from gbds.robot.spec import load_robot_spec

    return load_robot_spec(robot_spec(args))


def print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, default=_json_default))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)


def cmd_robots(args: argparse.Namespace) -> int:
    from gbds.robot.descriptions import builtin_robots, example_robots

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


def _explore_config(args: argparse.Namespace) -> Any:
    from gbds.runs.loop import RunConfig, parse_counts

    robot = robot_spec(args)
    if args.home is not None:
        robot["home"] = args.home
    # every RunConfig field has a flag of the same name; robot, method and the lists are set below
    options = {
        f.name: getattr(args, f.name)
        for f in fields(RunConfig)
        if f.name not in ("robot", "method", "keep", "eval_targets") and getattr(args, f.name) is not None
    }
    if args.keep:
        options["keep"] = parse_counts(args.keep)
    if args.eval_targets:
        options["eval_targets"] = args.eval_targets
    return RunConfig(robot=robot, method=args.method, **options)


def _default_out(args: argparse.Namespace) -> Path:
    import time

    stem = Path(str(args.robot)).name.split(".")[0]
    return Path("runs") / f"{stem}-{args.method}-seed{args.seed or 0}-{time.strftime('%Y%m%d-%H%M%S')}"


class _Progress:
    """A tqdm bar on stderr, advanced per block of samples."""

    def __init__(self, enabled: bool) -> None:
        self.bar: Any = None
        self.enabled = enabled

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=0, unit="sample", unit_scale=True, file=sys.stderr)
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def cmd_explore(args: argparse.Namespace) -> int:
    from gbds.runs.loop import explore, resume, robot_from_config, start_run

    progress = _Progress(not args.quiet)
    if args.resume:
        if args.out is None:
            raise InvalidInput("--resume needs --out RUN_DIR, the run to continue")
        config, _ = start_run(args.out)
    else:
        config = _explore_config(args)
    robot = robot_from_config(config)
    view = None
    if args.view:
        from gbds.viewer.meshcat_view import LiveView

        targets = None
        if config.method == "gb":
            from gbds.exploration.targets import load_targets

            targets = load_targets(config.targets, robot.home_position, robot.n_task)
        view = LiveView(robot, targets=targets, total=config.samples, port=args.view_port)
    try:
        if args.resume:
            result = resume(args.out, observer=view, progress=progress)
        else:
            result = explore(
                config, out=args.out or _default_out(args), robot=robot, observer=view, progress=progress
            )
    finally:
        progress.close()
        if view is not None:
            view.close()
    summary = result.summary()
    if args.json:
        print_json(summary)
        return 0
    print(
        f"{summary['samples']} samples in {summary['seconds']:.1f} s ({summary['samples_per_second']:.0f}/s)"
    )
    print(f"prototypes: {summary['n_prototypes']}")
    if "mean_error_m" in summary:
        print(
            f"reaching error: mean {summary['mean_error_m'] * 1000:.1f} mm, "
            f"median {summary['median_error_m'] * 1000:.1f} mm, max {summary['max_error_m'] * 1000:.1f} mm"
        )
    print(f"run folder: {summary['run_dir']}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from gbds.analysis.report import evaluate_run

    report = evaluate_run(
        args.run_dir,
        targets=args.targets,
        at=args.at,
        radius=args.radius,
        voxel=args.voxel,
        truth_samples=args.truth_samples,
        workspace=not args.no_workspace,
    )
    if args.json:
        print_json(report)
        return 0
    print(
        f"{report['targets']} ({report['n_targets']} targets) after {report['samples']} samples: "
        f"mean {report['mean_error_m'] * 1000:.1f} mm, median {report['median_error_m'] * 1000:.1f} mm, "
        f"max {report['max_error_m'] * 1000:.1f} mm"
    )
    for key in ("alpha_volume_m3", "voxel_volume_m3", "coverage"):
        if key in report:
            print(f"{key}: {report[key]:.4g}")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from gbds.viewer.meshcat_view import replay

    ground_truth = None
    if args.ground_truth is not None:
        import trimesh

        try:
            ground_truth = trimesh.load(args.ground_truth, force="mesh")
        except (OSError, ValueError) as exc:
            raise InvalidInput(f"cannot read the ground-truth mesh {args.ground_truth}: {exc}") from None
    path = replay(
        args.run_dir,
        html=args.html,
        every=args.every,
        ground_truth=ground_truth,
        show_targets=not args.no_targets,
        port=args.port,
    )
    if path is not None:
        print(f"wrote {path}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from gbds.analysis.plots import plot_run

    for path in plot_run(args.run_dir, args.out):
        print(path)
    return 0


def cmd_workspace(args: argparse.Namespace) -> int:
    import time

    from gbds.analysis.alpha_shape import alpha_volume, hull_volume, motor_babbling
    from gbds.voxels import voxel_volume

    robot = robot_from_args(args)
    t0 = time.perf_counter()
    points = motor_babbling(robot, args.samples, rng=args.seed)
    shape = alpha_volume(points, args.radius)
    report = {
        "robot": robot.name,
        "n_points": len(points),
        "radius_m": args.radius,
        "voxel_m": args.voxel,
        "alpha_volume_m3": shape.volume,
        "voxel_volume_m3": voxel_volume(points, args.voxel),
        "hull_volume_m3": hull_volume(points),
        "seconds": round(time.perf_counter() - t0, 2),
    }
    if args.mesh is not None:
        shape.mesh().export(args.mesh)
        report["mesh"] = str(args.mesh)
    if args.json:
        print_json(report)
        return 0
    for key, value in report.items():
        print(f"{key}: {value:.4g}" if isinstance(value, float) else f"{key}: {value}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from gbds.experiments.protocol import Protocol, reproduce
    from gbds.experiments.sweep import executor_for

    protocol = Protocol.quick() if args.quick else Protocol()
    if args.runs is not None:
        if args.runs < 1:
            raise InvalidInput("--runs must be >= 1")
        protocol = replace(protocol, runs=args.runs)

    def log(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    with executor_for(args.scheduler, args.workers) as executor:
        summary = reproduce(args.what, out=args.out, protocol=protocol, executor=executor, log=log)
    print(f"results: {args.out / 'results.md'} ({summary['seconds']:.0f} s)")
    for line in summary["failed"]:
        print(f"failed: {line}", file=sys.stderr)
    return 1 if summary["failed"] else 0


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

    p = sub.add_parser(
        "explore", help="explore and learn: Goal Babbling or Direction Sampling into a run folder"
    )
    add_robot_options(p)
    p.add_argument(
        "--method",
        choices=["gb", "ds", "active"],
        default="ds",
        help="gb: Goal Babbling, ds: Direction Sampling, active: Direction Sampling towards new space",
    )
    p.add_argument("--samples", type=lambda v: int(float(v)), help="sample budget (default 1e5)")
    p.add_argument("--seed", type=int)
    p.add_argument("--targets", help="Goal Babbling's targets: a named set (grid45, ...) or a CSV/.npy file")
    p.add_argument("--eval-targets", type=_names, help="target sets of the learning curve (default grid45)")
    p.add_argument("--noise-weights", type=_floats, metavar="W1,...,Wn", help="per-joint noise weights w")
    p.add_argument("--home", type=_floats, metavar="Q1,...,Qn", help="home posture q_home [m, rad]")
    p.add_argument("--out", type=Path, help="run folder (default runs/ROBOT-METHOD-seedS-TIME)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--view", action="store_true", help="watch the exploration live in a browser (meshcat)")
    p.add_argument(
        "--view-port", type=int, help="the viewer's port on 127.0.0.1 (default: 7000 or the next free)"
    )
    group = p.add_argument_group("parameters (docs/protocol.md)")
    group.add_argument("--radius", type=float, help="learner radius d [m] (0.03)")
    group.add_argument("--learning-rate", type=float, help="learning rate eta (1.0)")
    group.add_argument("--sigma", type=float, help="noise amplitude sigma (0.05)")
    group.add_argument("--sigma-delta", type=float, help="noise drift sigma_delta (0.02)")
    group.add_argument(
        "--noise-scale", type=float, help="target offset [m] that counts as one noise unit (0.3)"
    )
    group.add_argument("--eff-max", type=float, help="clip of w_eff (1.0)")
    group.add_argument(
        "--prismatic-scale", type=float, help="radians one metre of prismatic travel counts as (1)"
    )
    group.add_argument("--steps", type=int, help="Goal Babbling: path steps L (5)")
    group.add_argument(
        "--p-home", type=float, help="Goal Babbling: probability of a return home per path (0.1)"
    )
    group.add_argument("--step-width", type=float, help="Direction Sampling: step width eps [m] (0.05)")
    group.add_argument(
        "--home-period", type=int, help="Direction Sampling: home posture every N samples (100)"
    )
    group.add_argument("--cell", type=float, help="active: occupancy cell edge [m] (0.1)")
    group.add_argument("--p-random", type=float, help="active: probability of a uniform direction (0.05)")
    group.add_argument(
        "--max-tries", type=int, help="active: directions towards one goal before it is given up (2)"
    )
    group.add_argument(
        "--transit-step", type=float, help="active: target step through visited cells [m] (0.4)"
    )
    group.add_argument("--eval-every", type=lambda v: int(float(v)), help="evaluate every N samples (1e4)")
    group.add_argument("--checkpoint-every", type=lambda v: int(float(v)), help="resume point every N (1e4)")
    group.add_argument("--keep", type=_names, metavar="N1,N2", help="sample counts whose learner is kept")
    p.set_defaults(func=cmd_explore)

    p = sub.add_parser("evaluate", help="reaching errors (noise off) of a run's learner on a target set")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--targets", help="a named set or a CSV/.npy file (default: the run's first eval set)")
    p.add_argument("--at", type=lambda v: int(float(v)), help="the checkpoint to evaluate (default: last)")
    p.add_argument("--radius", type=float, default=0.05, help="alpha radius R of the discovered volume [m]")
    p.add_argument("--voxel", type=float, default=0.1, help="voxel edge of volume and coverage [m]")
    p.add_argument(
        "--truth-samples", type=lambda v: int(float(v)), default=1_000_000, help="ground truth size"
    )
    p.add_argument("--no-workspace", action="store_true", help="reaching errors only")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_evaluate)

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
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("plot", help="PNG figures of a run: learning curve, workspace projections")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--out", type=Path, help="folder for the PNGs (default RUN_DIR/plots)")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser(
        "workspace", help="the reachable workspace by motor babbling: alpha, voxel, hull volumes"
    )
    add_robot_options(p)
    p.add_argument("--samples", type=lambda v: int(float(v)), default=3_000_000, help="configurations (3e6)")
    p.add_argument("--radius", type=float, default=0.05, help="alpha radius R [m] (the paper: 0.01)")
    p.add_argument("--voxel", type=float, default=0.1, help="voxel edge [m]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--mesh", type=Path, help="write the alpha shape's boundary (.ply, .stl, .glb)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_workspace)

    p = sub.add_parser(
        "reproduce", help="the paper's experiments: Fig. 2a, Tables 1-3, with the paper beside"
    )
    p.add_argument("what", nargs="+", choices=["fig2a", "table1", "table2", "table3", "active", "all"])
    p.add_argument("--runs", type=int, help="runs (seeds) per row (5; quick: 2)")
    p.add_argument("--quick", action="store_true", help="small budgets: minutes instead of half an hour")
    p.add_argument(
        "--out", type=Path, default=Path("docs/results"), help="tables, figures, runs/ (docs/results)"
    )
    p.add_argument("--scheduler", help="a Dask scheduler address (tcp://host:port): run the sweep there")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.set_defaults(func=cmd_reproduce)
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
