"""Benchmark of the learned inverse against numerical IK on the same targets, in the same process.

Run: ``python scripts/bench_ik.py [--robots coman,panda,xarm7] [--targets 10000] [--markdown FILE]``;
``--task-axes pose`` (or ``xyz+z``) measures damped least squares on pose targets instead (below).
For each robot it explores with Direction Sampling (COMAN 10^6 samples, panda and xarm7 10^5; the run
folders are kept in ``--runs-dir`` and reused), builds :class:`gbds.ik.solver.LearnedIK` from the run,
and draws the targets: FK of uniformly sampled configurations, kept where the position lies in an
explored voxel (0.1 m). Position only, joint limits respected, tolerance 0.1 mm, the solvers:

- learned ``none`` / ``feedback`` / ``jacobian`` (``LearnedIK.solve``);
- damped least squares from the map's answers given, the map's query not timed (the ceiling of the time
  floor: what the learned start saves the refinement);
- damped least squares from the home posture (``gbds.ik.dls.dls_batch``, the same compiled kernel as
  ``jacobian`` uses, so both are compiled alike);
- the same with up to 10 random restarts for the targets not yet reached.

It reports the success within 0.1 mm (and within 1 mm, for the model-free ``feedback``), the median and
p99 steps, the time per target (each batch timed once after a warm-up call), and the largest joint step
along lines: 100 straight lines of 200 points 1 mm apart through the explored region, each point solved
on its own, and the largest joint-space step between consecutive solutions [rad; m for prismatic
joints] (the maximum over the lines, and the median of the lines' maxima).

With ``--task-axes pose`` (a task space with orientation) no run is explored: damped least squares
from the home posture (and with up to 10 random restarts) on pose targets reachable by construction,
FK of postures within 0.3 rad of q_home on every joint (the issue's construction,
``gbds.exploration.pose_targets.reachable``) and FK of postures uniform within the joint limits; a
target is reached within 0.1 mm and 0.1 deg (and, looser, 1 mm and 1 deg).
"""

from __future__ import annotations

import argparse
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import gbds
from gbds._typing import FloatArray
from gbds.exploration.pose_targets import reachable
from gbds.ik.dls import DLSResult, dls_batch
from gbds.ik.errors import DEFAULT_ANGLE_TOL
from gbds.ik.solver import LearnedIK
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot

TOL = 1e-4
BUDGETS = {"coman": 1_000_000, "panda": 100_000, "xarm7": 100_000}
Solver = Callable[[FloatArray], tuple[FloatArray, FloatArray, FloatArray]]


def learned_ik(robot_name: str, runs_dir: Path, samples: int) -> LearnedIK:
    """The learned inverse of a Direction Sampling run of ``samples`` (explored once, then reused)."""
    out = runs_dir / f"{robot_name}-ds-{samples}"
    if not (out / "config.json").exists():
        gbds.explore(
            gbds.RunConfig(robot={"spec": robot_name}, method="ds", samples=samples, eval_every=samples),
            out=out,
        )
    return LearnedIK.from_run(out)


def reachable_targets(ik: LearnedIK, n: int, rng: np.random.Generator) -> FloatArray:
    """FK of uniform configurations, kept where the position lies in the explored region."""
    kept: list[FloatArray] = []
    total = 0
    while total < n:
        X = ik.robot.fk_batch(ik.robot.sample(4 * n, rng))
        X = X[ik.explored(X)]
        kept.append(X)
        total += len(X)
    return np.concatenate(kept)[:n]


def lines(ik: LearnedIK, count: int, points: int, rng: np.random.Generator) -> list[FloatArray]:
    """Straight lines of ``points`` points 1 mm apart whose every point lies in the explored region."""
    out: list[FloatArray] = []
    tries = 0
    while len(out) < count and tries < 200 * count:
        tries += 1
        start = reachable_targets(ik, 1, rng)[0]
        d = rng.normal(size=start.shape)
        d /= np.linalg.norm(d)
        line = start + np.arange(points)[:, None] * 1e-3 * d
        if ik.explored(line).all():
            out.append(line)
    return out


def timed(solve: Solver, X: FloatArray, warm: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    solve(warm)  # compile and warm caches outside the timing
    t0 = time.perf_counter()
    Q, err, steps = solve(X)
    return Q, err, steps, (time.perf_counter() - t0) / len(X)


def solvers(ik: LearnedIK, rng: np.random.Generator, batches: list[FloatArray]) -> dict[str, Solver]:
    robot = ik.robot
    starts = {id(X): ik.solve(X).q for X in batches}

    def learned(mode: str) -> Solver:
        def solve(X: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
            s = ik.solve(X, refine=mode, tol=TOL)
            return s.q, s.error, np.asarray(s.steps, dtype=np.float64)

        return solve

    def from_answers(X: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        # the ceiling of the time floor: the learned start without the cost of the map's query
        Q, err, steps = dls_batch(robot, X, starts[id(X)], tol=TOL)
        return Q, err, steps.astype(np.float64)

    def from_home(X: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        Q, err, steps = dls_batch(robot, X, np.tile(robot.home, (len(X), 1)), tol=TOL)
        return Q, err, steps.astype(np.float64)

    def restarts(X: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        Q, err, first = dls_batch(robot, X, np.tile(robot.home, (len(X), 1)), tol=TOL)
        steps = first.astype(np.float64)
        for _ in range(10):
            todo = np.flatnonzero(err > TOL)
            if todo.size == 0:
                break
            Q2, e2, s2 = dls_batch(robot, X[todo], robot.sample(todo.size, rng), tol=TOL)
            steps[todo] += s2
            better = e2 < err[todo]
            Q[todo[better]], err[todo[better]] = Q2[better], e2[better]
        return Q, err, steps

    return {
        "learned, none": learned("none"),
        "learned, feedback": learned("feedback"),
        "learned, jacobian": learned("jacobian"),
        "DLS from the map's answers, query not timed": from_answers,
        "DLS from home": from_home,
        "DLS, up to 10 restarts": restarts,
    }


def largest_steps(solve: Solver, paths: list[FloatArray], X: FloatArray) -> tuple[float, float]:
    """The largest joint step between consecutive solutions: over all lines (X, their points in order),
    and the lines' median."""
    Q, _, _ = solve(X)
    per_line = []
    for i, line in enumerate(paths):
        q = Q[i * len(line) : (i + 1) * len(line)]
        per_line.append(float(np.abs(np.diff(q, axis=0)).max()))
    return max(per_line), float(np.median(per_line))


def bench(name: str, args: argparse.Namespace) -> list[dict[str, Any]]:
    rng = np.random.default_rng(args.seed)
    ik = learned_ik(name, args.runs_dir, BUDGETS.get(name, 100_000))
    X = reachable_targets(ik, args.targets, rng)
    paths = lines(ik, args.lines, 200, rng)
    rows = []
    line_points = np.concatenate(paths) if paths else np.empty((0, ik.robot.n_task))
    warm = X[:10]
    for label, solve in solvers(ik, rng, [X, warm, line_points]).items():
        _, err, steps, per_target = timed(solve, X, warm)
        big, median_big = largest_steps(solve, paths, line_points) if paths else (float("nan"), float("nan"))
        rows.append(
            {
                "robot": name,
                "solver": label,
                "success_0.1mm": float((err <= TOL).mean()),
                "success_1mm": float((err <= 1e-3).mean()),
                "median_steps": float(np.median(steps)),
                "p99_steps": float(np.percentile(steps, 99)),
                "us_per_target": per_target * 1e6,
                "largest_step": big,
                "median_largest_step": median_big,
                "lines": len(paths),
                "targets": len(X),
            }
        )
        r = rows[-1]
        print(
            f"{name:<7} {label:<24} {r['success_0.1mm']:>7.2%} {r['success_1mm']:>7.2%} "
            f"{r['median_steps']:>5.0f}/{r['p99_steps']:<5.0f} {r['us_per_target']:>9.1f} us "
            f"{r['largest_step']:>8.4f} {r['median_largest_step']:>8.4f}",
            flush=True,
        )
    return rows


def _restarts(robot: Robot, X: FloatArray, rng: np.random.Generator, count: int) -> DLSResult:
    """DLS from home, then from up to ``count`` random postures for the targets not yet reached."""
    found = dls_batch(robot, X, np.tile(robot.home, (len(X), 1)), tol=TOL)
    Q, err, angle, ok, steps = found.q, found.error, found.angle_error, found.reached, found.steps
    assert angle is not None
    for _ in range(count):
        todo = np.flatnonzero(~ok)
        if todo.size == 0:
            break
        again = dls_batch(robot, X[todo], robot.sample(todo.size, rng), tol=TOL)
        assert again.angle_error is not None
        steps[todo] += again.steps
        better = again.reached | (
            np.hypot(again.error, robot.orientation_scale * again.angle_error)
            < np.hypot(err[todo], robot.orientation_scale * angle[todo])
        )
        rows = todo[better]
        Q[rows], err[rows], angle[rows], ok[rows] = (
            again.q[better],
            again.error[better],
            again.angle_error[better],
            again.reached[better],
        )
    return DLSResult(Q, err, steps, ok, angle)


def bench_pose(name: str, args: argparse.Namespace) -> list[dict[str, Any]]:
    """DLS from home (and with restarts) on pose targets reachable by construction (see the module)."""
    rng = np.random.default_rng(args.seed)
    robot = load_robot(name, task_axes=args.task_axes)
    sets = {
        "within 0.3 rad of home": reachable(robot, args.targets, seed=args.seed + 1),
        "uniform in the limits": robot.fk_batch(robot.sample(args.targets, rng)),
    }
    solvers: dict[str, Callable[[FloatArray], DLSResult]] = {
        "DLS from home": lambda X: dls_batch(robot, X, np.tile(robot.home, (len(X), 1)), tol=TOL),
        "DLS, up to 10 restarts": lambda X: _restarts(robot, X, rng, 10),
    }
    rows = []
    for targets, X in sets.items():
        for label, solve in solvers.items():
            solve(X[:10])  # compile outside the timing
            t0 = time.perf_counter()
            found = solve(X)
            per_target = (time.perf_counter() - t0) / len(X)
            assert found.angle_error is not None
            loose = (found.error <= 1e-3) & (found.angle_error <= np.radians(1.0))
            rows.append(
                {
                    "robot": f"{name} ({args.task_axes})",
                    "targets": targets,
                    "solver": label,
                    "success": float(found.reached.mean()),
                    "success_1mm_1deg": float(loose.mean()),
                    "median_steps": float(np.median(found.steps)),
                    "p99_steps": float(np.percentile(found.steps, 99)),
                    "us_per_target": per_target * 1e6,
                    "median_error_mm": float(np.median(found.error) * 1e3),
                    "median_angle_deg": float(np.degrees(np.median(found.angle_error))),
                    "count": len(X),
                }
            )
            r = rows[-1]
            print(
                f"{r['robot']:<14} {targets:<24} {label:<24} {r['success']:>7.2%} "
                f"{r['success_1mm_1deg']:>7.2%} {r['median_steps']:>5.0f}/{r['p99_steps']:<5.0f} "
                f"{r['us_per_target']:>9.1f} us",
                flush=True,
            )
    return rows


def markdown_pose(rows: list[dict[str, Any]]) -> str:
    head = (
        f"| robot | targets | solver | within 0.1 mm and {np.degrees(DEFAULT_ANGLE_TOL):g} deg "
        "| within 1 mm and 1 deg | median / p99 steps | time per target |\n|---|---|---|---|---|---|---|\n"
    )
    body = "".join(
        f"| {r['robot']} | {r['targets']} ({r['count']}) | {r['solver']} | {r['success']:.2%} | "
        f"{r['success_1mm_1deg']:.2%} | {r['median_steps']:.0f} / {r['p99_steps']:.0f} | "
        f"{r['us_per_target']:.1f} us |\n"
        for r in rows
    )
    return head + body


def markdown(rows: list[dict[str, Any]]) -> str:
    head = (
        "| robot | solver | success within 0.1 mm | within 1 mm | median / p99 steps | time per target "
        "| largest joint step along lines (max / median of lines) |\n|---|---|---|---|---|---|---|\n"
    )
    body = "".join(
        f"| {r['robot']} | {r['solver']} | {r['success_0.1mm']:.2%} | {r['success_1mm']:.2%} | "
        f"{r['median_steps']:.0f} / {r['p99_steps']:.0f} | {r['us_per_target']:.1f} us | "
        f"{r['largest_step']:.4f} / {r['median_largest_step']:.4f} |\n"
        for r in rows
    )
    return head + body


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robots", default="coman,panda,xarm7")
    parser.add_argument("--targets", type=int, default=10_000)
    parser.add_argument("--lines", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--runs-dir", type=Path, default=Path("/tmp/gbds-bench-ik"))
    parser.add_argument("--markdown", type=Path, help="write the table here")
    parser.add_argument("--task-axes", default="xyz", help="pose or xyz+x|y|z: DLS on pose targets (above)")
    args = parser.parse_args()
    if args.task_axes != "xyz":
        print(f"{'robot':<14} {'targets':<24} {'solver':<24} <0.1mm+ <1mm+ steps med/p99  time")
        rows = [
            row for name in args.robots.split(",") if name.strip() for row in bench_pose(name.strip(), args)
        ]
        if args.markdown:
            args.markdown.write_text(markdown_pose(rows))
        return
    args.runs_dir.mkdir(parents=True, exist_ok=True)
    print("robot   solver                   <0.1mm    <1mm steps med/p99   time/target  max step  median")
    rows = [row for name in args.robots.split(",") if name.strip() for row in bench(name.strip(), args)]
    if args.markdown:
        args.markdown.write_text(markdown(rows))


if __name__ == "__main__":
    main()
