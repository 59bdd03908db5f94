"""The handlers of the ``gbds`` sub-commands: each takes the parsed options and calls the library once."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gbds.cli.options import option_terms, print_json, robot_from_args, robot_spec, scene_options
from gbds.cli.parameters import typed_options
from gbds.cli.resuming import resume_run
from gbds.cli.summary import announce_compile, announce_size, drive, duration, live_view, print_summary
from gbds.exceptions import AmbiguousEndEffector, GbdsWarning, InvalidInput
from gbds.exploration.registry import DEFAULT_EXPLORER

if TYPE_CHECKING:  # imported where used: a command's first line comes before the heavy imports
    from gbds.runs.ahead import BlockAhead
    from gbds.runs.config import RunConfig

__all__ = [
    "cmd_evaluate",
    "cmd_explore",
    "cmd_fk",
    "cmd_info",
    "cmd_plot",
    "cmd_replay",
    "cmd_reproduce",
    "cmd_robots",
    "cmd_warmup",
    "cmd_workspace",
]

#: The mesh formats ``workspace --mesh`` writes (trimesh's exporters).
MESH_FORMATS = (".ply", ".stl", ".glb", ".obj")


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
    """``gbds info``: print a robot's joints, limits, end-effector, home posture (``--home``: the one given,
    and its issues) and, with ``--frames``, its frames.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    from gbds.robot.home import home_issues

    try:
        robot = robot_from_args(args)
    except AmbiguousEndEffector as exc:
        if not args.frames:
            raise
        return _print_frames_only(args, exc)
    info = robot.info()
    info["home_issues"] = home_issues(robot)
    if args.frames:
        info["frames"] = robot.frame_names()
    if args.json:
        print_json(info)
        return 0
    print(f"robot: {info['robot']} ({info['source']})")
    print(f"end-effector: {info['end_effector']}  task axes: {info['task_space']}")
    print(f"{'joint':<24} {'type':<11} {'lower':>9} {'upper':>9} {'home':>9}")
    for j, h in zip(info["joints"], info["home"], strict=True):
        print(f"{j['name']:<24} {j['type']:<11} {j['lower']:>9.4f} {j['upper']:>9.4f} {h:>9.4f}")
    pos = ", ".join(f"{v:.4f}" for v in info["home_position"])
    # a task vector with orientation mixes metres and scaled radians: name its coordinates instead
    what = f"({', '.join(info['task_coordinates'])})" if "orientation_scale" in info else "[m]"
    print(f"end-effector at {'the given ' if args.home is not None else ''}home {what}: ({pos})")
    if info["locked"]:
        values = ", ".join(f"{name}={value:.4g}" for name, value in info["locked"].items())
        print(f"locked ({len(info['locked'])}, --lock NAME=VALUE): {values}")
    if args.home is not None:  # without --home, loading has warned of the description's home already
        for issue in info["home_issues"]:
            print(f"home: {issue}")
    if args.frames:
        print(f"frames ({len(info['frames'])}):")
        for name in info["frames"]:
            print(f"  {name}")
    return 0


def _print_frames_only(args: argparse.Namespace, exc: AmbiguousEndEffector) -> int:
    """``gbds info --frames`` of a robot whose end-effector is not chosen: its frames, to choose from."""
    if args.json:
        print_json({"robot": args.robot, "end_effector": None, "note": str(exc), "frames": list(exc.frames)})
        return 0
    print(f"robot: {args.robot}")
    print(f"end-effector: not chosen ({exc}; give --end-effector FRAME)")
    print(f"frames ({len(exc.frames)}):")
    for name in exc.frames:
        print(f"  {name}")
    return 0


def cmd_fk(args: argparse.Namespace) -> int:
    """``gbds fk``: the task vector of every posture of a file, one Pinocchio FK each, in one process.

    Args:
        args: the parsed options (the robot's, ``postures``, ``out``, ``json``).

    Returns:
        The exit code.
    """
    import warnings

    import numpy as np

    from gbds._io import atomic_write_bytes
    from gbds.exploration.targets import load_postures

    robot = robot_from_args(args)
    Q = load_postures(args.postures, robot.joint_names)
    outside = np.flatnonzero(((robot.lower > Q) | (robot.upper < Q)).any(axis=1))
    if outside.size:
        warnings.warn(
            f"{outside.size} of {len(Q)} postures of {args.postures} lie outside the joint limits (the "
            f"first on row {outside[0] + 1}); their FK is of the postures as given",
            GbdsWarning,
            stacklevel=2,
        )
    if args.out is not None:
        _check_writable(args.out, "--out", (".csv",))
    X = np.array([robot.fk(q) for q in Q])
    names = list(robot.task_space.coordinate_names)
    text = "\n".join([",".join(names), *(",".join(repr(float(v)) for v in x) for x in X)]) + "\n"
    if args.out is not None:
        atomic_write_bytes(args.out, text.encode())
    if args.json:
        print_json({"robot": robot.name, "end_effector": robot.end_effector, "coordinates": names, "rows": X})
    elif args.out is not None:
        print(f"wrote {args.out} ({len(X)} postures)")
    else:
        sys.stdout.write(text)
    return 0


def _explore_config(args: argparse.Namespace) -> Any:
    """The config of a new run: the robot options, and every run parameter typed (RunConfig's defaults
    for the others); a value RunConfig refuses is named by its option."""
    from gbds.runs.config import RunConfig

    with option_terms():
        return RunConfig(robot=robot_spec(args), **typed_options(args))


def _default_out(args: argparse.Namespace) -> Path:
    import time

    from gbds.runs.sections import EXPLORER

    stem = Path(str(args.robot)).name.split(".")[0]
    method = args.method or EXPLORER.default
    return Path("runs") / f"{stem}-{method}-seed{args.seed or 0}-{time.strftime('%Y%m%d-%H%M%S')}"


def cmd_explore(args: argparse.Namespace) -> int:
    """``gbds explore``: explore and learn into a run folder (or resume one), then print a summary.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    if args.resume:
        return resume_run(args)
    from gbds.runs.ahead import start_ahead

    config = _explore_config(args)
    ahead = start_ahead(config, args.compile_ahead, args.trust_xacro)
    with ahead if ahead is not None else contextlib.nullcontext():  # the child never outlives the run
        return _explore_new(args, config, ahead)


def _explore_new(args: argparse.Namespace, config: RunConfig, ahead: BlockAhead | None) -> int:
    """A new run of ``gbds explore``: announced, built, run and summed up (``ahead``: the block's
    compilation in a second process, :mod:`gbds.runs.ahead`, or None)."""
    from gbds.robot.spec import load_robot_spec
    from gbds.runs.config import build, bytes_per_sample, estimate_bytes
    from gbds.runs.run import explore
    from gbds.runs.sizes import bytes_per_prototype, kept_checkpoints

    note = announce_compile(config, args.quiet, ahead is not None)
    with option_terms():
        robot = load_robot_spec(config.robot, trust_xacro=args.trust_xacro)
        # the probe first: its exact_position is in the cache when the child's block calls it
        if ahead is not None:
            robot.exact_chain  # noqa: B018
        built = build(config, robot=robot)
    out = args.out or _default_out(args)
    per_sample = bytes_per_sample(built.robot.n_joints, built.robot.n_task)
    per_prototype = bytes_per_prototype(built.robot.n_joints, built.robot.n_task)
    kept = (kept_checkpoints(config), per_prototype)
    announce_size(config.samples, estimate_bytes(config, built.robot), per_sample, out, kept)
    result = drive(
        args,
        live_view(args, built.robot, built.training_targets, config.samples),
        lambda observer, progress: explore(
            config,
            out=out,
            robot=built.robot,
            explorer=built.explorer,
            learner=built.learner,
            eval_targets=built.eval_sets,
            observer=observer,
            checker=built.checker,
            progress=progress,
        ),
        config.samples,
        note,
        ahead,
    )
    sizes = {name: len(targets) for name, targets in built.eval_sets.items()}
    return print_summary(args, result.summary(), per_sample, sizes)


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
    if "mean_angle_error_deg" in report:
        print(
            f"orientation: mean {report['mean_angle_error_deg']:.2f} deg, "
            f"median {report['median_angle_error_deg']:.2f} deg, max {report['max_angle_error_deg']:.2f} deg"
        )
    for key in ("alpha_volume_m3", "voxel_volume_m3", "coverage", "colliding_answers"):
        if key in report:
            print(f"{key}: {report[key]:.4g}")
    return 0


def _ground_truth_mesh(path: Path) -> Any:
    """The mesh of ``replay --ground-truth``, or an error naming the file."""
    import trimesh

    if not path.is_file():
        raise InvalidInput(f"--ground-truth: no file {path}")
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception:  # trimesh's readers raise many kinds on a bad file; each means "not a mesh"
        mesh = None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InvalidInput(f"--ground-truth: {path} is not a triangle mesh (.ply, .stl, .glb, .obj)")
    return mesh


def cmd_replay(args: argparse.Namespace) -> int:
    """``gbds replay``: serve a run's animation in meshcat, or write it as one HTML file.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    from gbds.viewer.replay import replay

    ground_truth = None if args.ground_truth is None else _ground_truth_mesh(args.ground_truth)
    cap = {} if args.max_points is None else {"max_points": args.max_points}  # else replay's own default
    path = replay(
        args.run_dir,
        html=args.html,
        every=args.every,
        ground_truth=ground_truth,
        show_targets=not args.no_targets,
        port=args.port,
        **cap,
        **scene_options(args),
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


def _check_writable(path: Path, option: str, formats: tuple[str, ...]) -> None:
    """Refuse an output file of an unknown format or in a folder that does not exist."""
    if path.suffix.lower() not in formats:
        raise InvalidInput(f"{option}: {path} must end in {', '.join(formats)}")
    if not path.parent.is_dir():
        raise InvalidInput(f"{option}: the folder {path.parent} does not exist")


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

    if args.mesh is not None:  # before minutes of motor babbling
        _check_writable(args.mesh, "--mesh", MESH_FORMATS)
    from gbds.runs.collisions import build_checker
    from gbds.runs.config import RunConfig

    robot = robot_from_args(args)
    with option_terms():  # the run's checks of the same names: obstacles with collisions all only
        section = RunConfig(
            collisions=args.collisions, obstacles=args.obstacles, collision_backend=args.collision_backend
        ).collisions
        checker = build_checker(args.collisions, robot, args.obstacles, backend=section["backend"])
    t0 = time.perf_counter()
    points = motor_babbling(robot, args.samples, rng=args.seed, checker=checker)
    shape = alpha_volume(points, args.alpha_radius)
    report = {
        "robot": robot.name,
        "collisions": args.collisions,
        "n_points": len(points),
        "alpha_radius_m": args.alpha_radius,
        "cell_m": args.cell,
        "alpha_volume_m3": shape.volume,
        "voxel_volume_m3": voxel_volume(points, args.cell),
        "hull_volume_m3": hull_volume(points),
        "seconds": round(time.perf_counter() - t0, 2),
    }
    if args.mesh is not None:
        try:
            shape.mesh().export(args.mesh)
        except OSError as exc:
            raise InvalidInput(f"--mesh: cannot write {args.mesh}: {exc.strerror or exc}") from None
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
        protocol = replace(protocol, runs=args.runs)
    if args.robot is not None:
        protocol = replace(protocol, robot=args.robot)
    if args.explorers is not None:
        protocol = replace(protocol, explorers=tuple(args.explorers))

    def log(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    with executor_for(args.scheduler, args.workers) as executor:
        summary = reproduce(args.what, out=args.out, protocol=protocol, executor=executor, log=log)
    for line in summary["failed"]:
        print(f"failed: {line}", file=sys.stderr)
    if summary["partial"]:
        print(
            f"partial results: {summary['results']} ({len(summary['failed'])} runs failed; complete results "
            f"already in {args.out} are left as they were) ({summary['seconds']:.0f} s)"
        )
    else:
        print(f"results: {summary['results']} ({summary['seconds']:.0f} s)")
    return 1 if summary["failed"] else 0


def cmd_warmup(args: argparse.Namespace) -> int:
    """``gbds warmup``: compile the kernels of exploration runs ahead of the first one, saying how long
    each explorer's took.

    Args:
        args: the parsed options.

    Returns:
        The exit code.
    """
    from gbds.runs.config import method_names
    from gbds.runs.warmup import first_run_seconds, warm_up

    methods = args.method or [DEFAULT_EXPLORER]
    if "all" in methods:
        methods = method_names()
    checks = args.collisions != "none"
    print(
        f"gbds: compiling the exploration kernels of {', '.join(methods)}"
        f"{' with collision checks' if checks else ''} "
        f"(about {first_run_seconds(checks)} s each on a first run, a second once cached)",
        file=sys.stderr,
    )
    with option_terms():
        for method, seconds in warm_up(methods, collisions=args.collisions).items():
            print(f"{method}: ready in {duration(seconds)}")
    return 0
