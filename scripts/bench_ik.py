"""Benchmark of the learned inverse against numerical IK on the same targets, in the same process.

Run: ``python scripts/bench_ik.py [--robots coman,panda,xarm7] [--targets 10000] [--markdown FILE]``.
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
from gbds.ik.dls import dls_batch
from gbds.ik.solver import LearnedIK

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
    args = parser.parse_args()
    args.runs_dir.mkdir(parents=True, exist_ok=True)
    print("robot   solver                   <0.1mm    <1mm steps med/p99   time/target  max step  median")
    rows = [row for name in args.robots.split(",") if name.strip() for row in bench(name.strip(), args)]
    if args.markdown:
        args.markdown.write_text(markdown(rows))


if __name__ == "__main__":
    main()
