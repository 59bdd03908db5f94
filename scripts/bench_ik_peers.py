"""The learned inverse against the IK solvers a lab would pick instead, side by side in one process.

Run: ``pip install -e '.[bench]'``, then ``python scripts/bench_ik_peers.py [--robots panda,ur10]
[--samples 1000000] [--positions 2000] [--poses 1000] [--lines 20] [--solvers gbds,ik_LM] [--markdown FILE]``.

For each robot (example-robot-data's panda and ur10) and each task (position ``xyz``, ``pose``) it
explores with Direction Sampling (``--samples``; the run folders are kept in ``--runs-dir`` and reused),
builds :class:`gbds.ik.solver.LearnedIK` from the run and draws reachable targets: FK of uniform postures,
kept where the position lies in an explored voxel. Every solver answers every target by one call, timed
in CPU time (``time.process_time_ns``, numba and BLAS on one thread), and the median per call is
reported. A target counts as reached within 1 mm (poses: and 1 degree), measured by Pinocchio.

Lines: ``--lines`` straight lines of 200 points 1 mm apart through the explored region (poses: the orientation
of the line's first point held), each point solved cold (from the solver's own start) and warm (the first
point from the home posture, where the peers' cold starts begin too, then each from the previous point's
answer: a path starts where the robot is); their figure is the largest joint step between consecutive answers
[rad] per line, the median over the lines, and the points left unreached.

The peers, each configured as its documentation advises:

- Robotics Toolbox's C++ ``ik_LM`` / ``ik_GN`` / ``ik_NR`` (``roboticstoolbox-python``) on the ETS of
  base to end-effector, their defaults (30 iterations a search, up to 100 searches, later searches from
  random postures, joint limits enforced) but ``tol``: it bounds E = 1/2 e^T W e, half the squared
  error, so 1 mm (and 1 mrad) is ``tol = 5e-7``; a position task masks the orientation rows;
  ``ik_GN``/``ik_NR`` use the damped pseudo-inverse (``pinv=True``), which the docs advise for redundant
  or masked problems. Cold starts from the home posture.
- TRAC-IK (``pytracik``), poses only (its bindings take no tolerances per axis): the Speed mode with the
  default 5 ms timeout and epsilon 1e-5. It reads panda's joint limits as 0 when the URDF has
  ``<safety_controller>``: the URDF given to it (and to rtb) has those, and every visual, collision and
  simulator element, removed (kinematics only). Cold starts from the home posture.
- pink (``pin-pink`` with ``daqp``) on the robot's own Pinocchio model: a FrameTask (orientation cost 0
  for a position task), configuration limits, the daqp backend, Tikhonov damping 1e-6 (in place of the
  PostureTask its examples use for redundant arms: a posture task towards the start holds the answer
  short of 1 mm), steps of dt = 1 s until within 0.1 mm (and 1 mrad) or 100 steps.
- gbds ``LearnedIK.solve(x, refine="jacobian")`` at its defaults (0.1 mm, 0.1 deg: stricter than the
  success threshold; 100 steps a start, the map's answer at the nearest prototype, home, the next
  nearest prototypes' answers, then up to 50 random postures within 5000 steps in all); warm
  ``solve(x, q0=previous)``, the other starts the fallback (what ``solve_path`` does along a path); with
  ``--restarts R`` also ``solve(x, refine="jacobian", restarts=R)``.

The peers are never imported by gbds: only this script needs them.
"""

from __future__ import annotations

import argparse
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

import gbds
from bench_ik import reachable_targets
from gbds._typing import FloatArray
from gbds.ik.solver import LearnedIK
from gbds.robot.model import Robot

#: A solver: (target task vector, its placement, start posture or None for the solver's own) -> posture.
Solve = Callable[[FloatArray, pin.SE3, FloatArray | None], FloatArray]

SUCCESS_POSITION = 1e-3
SUCCESS_ANGLE = np.radians(1.0)
#: rtb's tol bounds E = 1/2 |e|^2: 1 mm (and 1 mrad) of error.
RTB_TOL = 0.5 * SUCCESS_POSITION**2
LINE_POINTS = 200
BASES = {"panda": "panda_link0", "ur10": "base_link"}


def learned_ik(robot_name: str, task_axes: str, runs_dir: Path, samples: int) -> LearnedIK:
    """The learned inverse of a Direction Sampling run (explored once, then reused)."""
    out = runs_dir / f"{robot_name}-{task_axes}-ds-{samples}"
    if not (out / "config.json").exists():
        robot = {"spec": robot_name, "task_axes": task_axes}
        gbds.explore(gbds.RunConfig(robot=robot, method="ds", samples=samples, eval_every=samples), out=out)
    return LearnedIK.from_run(out)


def lines(ik: LearnedIK, count: int, rng: np.random.Generator) -> list[FloatArray]:
    """Straight lines of 200 points 1 mm apart in position, every point in the explored region (a pose
    line holds its first point's orientation)."""
    out: list[FloatArray] = []
    tries = 0
    while len(out) < count and tries < 200 * count:
        tries += 1
        start = reachable_targets(ik, 1, rng)[0]
        d = np.zeros_like(start)
        d[:3] = rng.normal(size=3)
        d /= np.linalg.norm(d)
        line = start + np.arange(LINE_POINTS)[:, None] * 1e-3 * d
        if ik.explored(line).all():
            out.append(line)
    return out


def placements(robot: Robot, X: FloatArray) -> list[pin.SE3]:
    """The end-effector placements the task vectors ask for (a position task: the rotation is unused)."""
    space = robot.task_space
    out = []
    for x in X:
        R = np.eye(3)
        if space.uses_rotation:
            R = pin.exp3(x[3:6] / space.scale) @ space.reference
        out.append(pin.SE3(R, x[:3].copy()))
    return out


def kinematic_urdf(robot: Robot, folder: Path) -> Path:
    """The robot's URDF with only its kinematics: no visual, collision, simulator or safety-controller
    elements (pytracik reads a joint's limits as 0 beside a <safety_controller>; rtb resolves no mesh)."""
    root = ET.fromstring(robot.urdf)
    for parent in root.iter():
        for child in list(parent):
            if child.tag in ("visual", "collision", "gazebo", "transmission", "safety_controller"):
                parent.remove(child)
    path = folder / f"{robot.name}-kinematics.urdf"
    path.write_text(ET.tostring(root, encoding="unicode"))
    return path


def gbds_solver(ik: LearnedIK, restarts: int | None = None) -> Solve:
    def solve(x: FloatArray, T: pin.SE3, q0: FloatArray | None) -> FloatArray:
        return np.asarray(ik.solve(x, refine="jacobian", q0=q0, restarts=restarts).q)

    return solve


def rtb_solvers(robot: Robot, urdf: Path) -> dict[str, Solve]:
    import roboticstoolbox as rtb
    from roboticstoolbox.models.URDF.URDFRobot import URDF_read

    links, name, _ = URDF_read(str(urdf))
    ets = rtb.Robot(links, name=name).ets(start=BASES[robot.name], end=robot.end_effector)
    mask = np.ones(6) if robot.task_space.uses_rotation else np.array([1.0, 1, 1, 0, 0, 0])

    def make(method: str, **options: Any) -> Solve:
        call = getattr(ets, method)

        def solve(x: FloatArray, T: pin.SE3, q0: FloatArray | None) -> FloatArray:
            start = robot.home if q0 is None else q0
            return np.asarray(call(T.homogeneous, q0=start, tol=RTB_TOL, mask=mask, **options).q)

        return solve

    return {
        "rtb ik_LM": make("ik_LM"),
        "rtb ik_GN": make("ik_GN", pinv=True),
        "rtb ik_NR": make("ik_NR", pinv=True),
    }


def tracik_solver(robot: Robot, urdf: Path) -> Solve:
    import pytracik

    solver = pytracik.TRAC_IK(
        BASES[robot.name], robot.end_effector, urdf.read_text(), 0.005, 1e-5, pytracik.Speed
    )
    pytracik.set_joint_limits(solver, list(robot.lower), list(robot.upper))

    def solve(x: FloatArray, T: pin.SE3, q0: FloatArray | None) -> FloatArray:
        start = robot.home if q0 is None else q0
        quat = pin.Quaternion(T.rotation).coeffs()
        found = pytracik.ik(solver, start, *T.translation, *quat)
        return start.copy() if found[0] < 0 else np.asarray(found[1:])

    return solve


def pink_solver(robot: Robot) -> Solve:
    import pink
    from pink.limits import ConfigurationLimit
    from pink.tasks import FrameTask

    if robot.model.nq != robot.n_joints:
        raise SystemExit(f"pink here needs a model of 1-DOF joints, {robot.name} has nq {robot.model.nq}")
    pose = robot.task_space.uses_rotation
    frame = robot.model.frames[robot.frame_id].name
    task = FrameTask(frame, position_cost=1.0, orientation_cost=1.0 if pose else 0.0)
    limits = [ConfigurationLimit(robot.model)]

    def solve(x: FloatArray, T: pin.SE3, q0: FloatArray | None) -> FloatArray:
        start = robot.home if q0 is None else q0
        configuration = pink.Configuration(robot.model, robot.data, start.copy())
        task.set_target(T)
        for _ in range(100):
            error = task.compute_error(configuration)
            if np.linalg.norm(error[:3]) <= 1e-4 and (not pose or np.linalg.norm(error[3:]) <= 1e-3):
                break
            v = pink.solve_ik(
                configuration, [task], 1.0, solver="daqp", damping=1e-6, limits=limits, safety_break=False
            )
            configuration.integrate_inplace(v, 1.0)
        return np.asarray(robot.clip(configuration.q))

    return solve


def errors(robot: Robot, Q: FloatArray, X: FloatArray) -> NDArray[np.bool_]:
    """Whether each answer reaches its target within 1 mm (and 1 degree)."""
    position, angle = robot.task_space.errors(robot.fk_batch(Q), X)
    ok = position <= SUCCESS_POSITION
    return ok if angle is None else ok & (angle <= SUCCESS_ANGLE)


def run_targets(
    robot: Robot, solve: Solve, X: FloatArray, Ts: list[pin.SE3]
) -> tuple[FloatArray, FloatArray]:
    """Every target by one cold call: the answers (N, n) and the CPU time of each call [ns]."""
    for i in range(min(5, len(X))):
        solve(X[i], Ts[i], None)  # compile and warm caches outside the timing
    Q = np.empty((len(X), robot.n_joints))
    times = np.empty(len(X))
    for i in range(len(X)):
        t0 = time.process_time_ns()
        Q[i] = solve(X[i], Ts[i], None)
        times[i] = time.process_time_ns() - t0
    return Q, times


def run_lines(robot: Robot, solve: Solve, paths: list[FloatArray], warm: bool) -> tuple[float, int, float]:
    """Each line's points in order, cold or warm (the first point from the home posture, the others from
    the previous answer): the median over the lines of the largest joint step [rad], the points left
    unreached, and the median joint motion per line [rad]."""
    largest, motion, failures = [float("nan")], [float("nan")], 0
    if paths:
        largest, motion = [], []
    for line in paths:
        Ts = placements(robot, line)
        Q = np.empty((len(line), robot.n_joints))
        q: FloatArray | None = robot.home if warm else None
        for i in range(len(line)):
            q = solve(line[i], Ts[i], q if warm else None)
            Q[i] = q
        steps = np.abs(np.diff(Q, axis=0))
        largest.append(float(steps.max()))
        motion.append(float(steps.sum()))
        failures += int((~errors(robot, Q, line)).sum())
    return float(np.median(largest)), failures, float(np.median(motion))


def bench(name: str, task_axes: str, args: argparse.Namespace) -> list[dict[str, Any]]:
    rng = np.random.default_rng(args.seed)
    ik = learned_ik(name, task_axes, args.runs_dir, args.samples)
    robot = ik.robot
    pose = robot.task_space.uses_rotation
    X = reachable_targets(ik, args.poses if pose else args.positions, rng)
    Ts = placements(robot, X)
    paths = lines(ik, args.lines, rng)
    urdf = kinematic_urdf(robot, args.runs_dir)
    solvers: dict[str, Solve] = {"gbds jacobian": gbds_solver(ik)}
    if args.restarts:
        solvers[f"gbds, {args.restarts} restarts"] = gbds_solver(ik, args.restarts)
    solvers.update(rtb_solvers(robot, urdf))
    if pose:
        solvers["TRAC-IK 5 ms"] = tracik_solver(robot, urdf)
    solvers["pink"] = pink_solver(robot)
    if args.solvers:  # those named (a part of the label each: "gbds,ik_LM")
        solvers = {k: v for k, v in solvers.items() if any(w in k for w in args.solvers.split(","))}
    rows = []
    for label, solve in solvers.items():
        Q, times = run_targets(robot, solve, X, Ts)
        cold = run_lines(robot, solve, paths, warm=False)
        warm = run_lines(robot, solve, paths, warm=True)
        rows.append(
            {
                "robot": name,
                "task": task_axes,
                "solver": label,
                "success": float(errors(robot, Q, X).mean()),
                "median_us": float(np.median(times)) / 1e3,
                "p99_us": float(np.percentile(times, 99)) / 1e3,
                "cold_jump": cold[0],
                "cold_failures": cold[1],
                "cold_motion": cold[2],
                "warm_jump": warm[0],
                "warm_failures": warm[1],
                "warm_motion": warm[2],
                "targets": len(X),
                "lines": len(paths),
            }
        )
        print(row_text(rows[-1]), flush=True)
    return rows


def row_text(r: dict[str, Any]) -> str:
    return (
        f"{r['robot']:<6} {r['task']:<5} {r['solver']:<14} {r['success']:>8.2%} {r['median_us']:>8.1f} "
        f"{r['p99_us']:>9.1f} | cold {r['cold_jump']:.4f} {r['cold_failures']:>4} {r['cold_motion']:.3f}"
        f" | warm {r['warm_jump']:.4f} {r['warm_failures']:>4} {r['warm_motion']:.3f}"
    )


def markdown(rows: list[dict[str, Any]]) -> str:
    head = (
        "| robot | task | solver | within 1 mm (1 deg) | median / p99 CPU per call | lines, cold: median "
        "largest joint step / unreached points / median motion | lines, warm: the same |\n"
        "|---|---|---|---|---|---|---|\n"
    )
    body = "".join(
        f"| {r['robot']} | {r['task']} ({r['targets']}) | {r['solver']} | {r['success']:.2%} | "
        f"{r['median_us']:.1f} / {r['p99_us']:.1f} us | {r['cold_jump']:.4f} rad / {r['cold_failures']} / "
        f"{r['cold_motion']:.3f} rad | {r['warm_jump']:.4f} rad / {r['warm_failures']} / "
        f"{r['warm_motion']:.3f} rad |\n"
        for r in rows
    )
    return head + body


def common_arguments(description: str | None) -> argparse.ArgumentParser:
    """The options this bench shares with ``scripts/bench_ik_trust.py`` (the same runs and targets)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--robots", default="panda,ur10")
    parser.add_argument("--tasks", default="xyz,pose")
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--positions", type=int, default=2000)
    parser.add_argument("--poses", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--runs-dir", type=Path, default=Path("/tmp/gbds-bench-ik-peers"))
    parser.add_argument("--markdown", type=Path, help="write the table here")
    return parser


def each_run(args: argparse.Namespace, bench: Callable[[str, str, argparse.Namespace], Any]) -> list[Any]:
    """``bench(robot, task, args)`` for every robot and task asked, in order (the runs folder made)."""
    args.runs_dir.mkdir(parents=True, exist_ok=True)
    return [
        bench(name.strip(), task.strip(), args)
        for name in args.robots.split(",")
        if name.strip()
        for task in args.tasks.split(",")
    ]


def main() -> None:
    parser = common_arguments(__doc__)
    parser.add_argument("--lines", type=int, default=20)
    parser.add_argument("--restarts", type=int, default=0, help="also gbds with this many random restarts")
    parser.add_argument("--solvers", default="", help="only these (parts of their labels: gbds,ik_LM)")
    args = parser.parse_args()
    print("robot  task  solver          success   median       p99 | cold jump fail motion | warm ...")
    rows = [row for rows in each_run(args, bench) for row in rows]
    if args.markdown:
        args.markdown.write_text(markdown(rows))


if __name__ == "__main__":
    main()
