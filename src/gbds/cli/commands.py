"""The handlers of the ``gbds`` sub-commands: each takes the parsed options and calls the library once."""

from __future__ import annotations

import argparse
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

from gbds.cli.options import parse_counts, print_json, robot_from_args, robot_spec
from gbds.exceptions import InvalidInput

__all__ = [
    "cmd_evaluate",
    "cmd_explore",
    "cmd_info",
    "cmd_plot",
    "cmd_replay",
    "cmd_reproduce",
    "cmd_robots",
    "cmd_workspace",
]


def cmd_robots(args: argparse.Namespace) -> int:
    """``gbds robots``: list the built-in and example-robot-data robots.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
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
    """``gbds info``: print a robot's joints, limits, end-effector and home posture.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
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
    from gbds.runs.config import RunConfig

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
    """``gbds explore``: explore and learn into a run folder (or resume one), then print a summary.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    from gbds.runs.config import build
    from gbds.runs.run import explore, open_run, resume

    progress = _Progress(not args.quiet)
    if args.resume:
        if args.out is None:
            raise InvalidInput("--resume needs --out RUN_DIR, the run to continue")
        config, _ = open_run(args.out)
    else:
        config = _explore_config(args)
    built = build(config)
    view = None
    if args.view:
        from gbds.viewer.live import LiveView

        view = LiveView(
            built.robot, targets=built.training_targets, total=config.samples, port=args.view_port
        )
    try:
        if args.resume:
            result = resume(args.out, components=built, observer=view, progress=progress)
        else:
            result = explore(
                config,
                out=args.out or _default_out(args),
                robot=built.robot,
                explorer=built.explorer,
                learner=built.learner,
                eval_targets=built.eval_sets,
                observer=view,
                progress=progress,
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
    """``gbds evaluate``: print the reaching errors of a run's learner, its discovered volume, coverage.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    from gbds.analysis.report import evaluate_run

    report = evaluate_run(
        args.run_dir,
        targets=args.targets,
        at=args.at,
        alpha_radius=args.alpha_radius,
        cell=args.cell,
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
    """``gbds replay``: serve a run's animation in meshcat, or write it as one HTML file.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    from gbds.viewer.replay import replay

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
    """``gbds plot``: write a run's PNG figures.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    from gbds.analysis.plots import plot_run

    for path in plot_run(args.run_dir, args.out):
        print(path)
    return 0


def cmd_workspace(args: argparse.Namespace) -> int:
    """``gbds workspace``: measure a robot's reachable workspace by motor babbling.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    import time

    from gbds.analysis.alpha_shape import alpha_volume, hull_volume
    from gbds.analysis.ground_truth import motor_babbling
    from gbds.voxels import voxel_volume

    robot = robot_from_args(args)
    t0 = time.perf_counter()
    points = motor_babbling(robot, args.samples, rng=args.seed)
    shape = alpha_volume(points, args.alpha_radius)
    report = {
        "robot": robot.name,
        "n_points": len(points),
        "alpha_radius_m": args.alpha_radius,
        "cell_m": args.cell,
        "alpha_volume_m3": shape.volume,
        "voxel_volume_m3": voxel_volume(points, args.cell),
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
    """``gbds reproduce``: run the paper's experiments and write the tables beside the paper's.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    from dataclasses import replace

    from gbds.experiments.protocol import ExperimentProtocol
    from gbds.experiments.reproduction import reproduce
    from gbds.experiments.sweep import executor_for

    protocol = ExperimentProtocol.quick() if args.quick else ExperimentProtocol()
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
