"""Benchmark of the exploration loop: samples per second with learning on a robot, for each method.

Run: ``python scripts/bench_explore.py [--robot coman] [--samples 100000] [--methods ds,active,gb]
[--path both] [--collisions self] [--collision-backend geometric] [--task-axes xyz,pose]``; a task space
written ``SPACE@C`` (``pose@2``)
runs the local linear map with the neighbour cutoff C [d] instead of its default for SPACE.
Reports each method's throughput on the compiled path, the generic (per-sample Python) path or both (and,
with ``--collisions``, with collision checks on: compiled with a backend that ships kernels, the geometric
one, generic with coal), its
cost per sample as a ratio to a bare Pinocchio FK call (forwardKinematics + updateFramePlacement) measured
in each round beside it, and each row's throughput relative to the first. Methods, paths and the FK call
are measured in interleaved rounds so that a busy machine slows all of them alike; the best round counts.
One core: numba and BLAS threads pinned to one.
"""

from __future__ import annotations

import argparse
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import timeit
from typing import Any

import pinocchio as pin

from gbds import LocalLinearMap, RunConfig, explore, load_robot
from gbds.robot.collision_backends import DEFAULT_BACKEND
from gbds.runs.collisions import build_checker


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=100_000)
    parser.add_argument("--methods", default="ds,active")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--path", choices=("compiled", "generic", "both"), default="compiled")
    parser.add_argument("--robot", default="coman", help="a robot name or file (default coman)")
    parser.add_argument(
        "--collisions", choices=("self", "all"), help="also measure each method with these collision checks"
    )
    parser.add_argument("--obstacles", help="the obstacles file of --collisions all")
    parser.add_argument(
        "--collision-backend",
        default=DEFAULT_BACKEND,
        help=f"the backend of --collisions ({DEFAULT_BACKEND})",
    )
    parser.add_argument(
        "--task-axes",
        default="xyz",
        help="comma-separated task spaces to measure each method in (e.g. xyz,pose: pose against position); "
        "SPACE@C: with the map's neighbour cutoff C [d] (e.g. pose@2,pose@1.75)",
    )
    args = parser.parse_args()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    paths = ["compiled", "generic"] if args.path == "both" else [args.path]
    if args.collisions:
        paths.append(args.collisions)  # compiled where the backend ships kernels
    spaces = [a.strip() for a in args.task_axes.split(",") if a.strip()]
    rows = [(m, p, a) for a in spaces for m in methods for p in paths]

    robots = {a: load_robot(args.robot, task_axes=a.partition("@")[0]) for a in spaces}
    robot = robots[spaces[0]]
    checks: dict[str, Any] = {}
    if args.collisions:  # built once, as gbds explore builds it; its matrix is sampled outside the timing
        checks = {
            "checker": build_checker(args.collisions, robot, args.obstacles, backend=args.collision_backend)
        }

    def run(method: str, path: str, space: str, samples: int) -> Any:
        axes, _, cutoff = space.partition("@")
        config = RunConfig(
            robot={"spec": args.robot, "task_axes": axes},
            method=method,
            samples=samples,
            seed=args.seed,
            eval_every=samples,
            collisions=path if path == args.collisions else "none",
            obstacles=args.obstacles if path == args.collisions else None,
            collision_backend=args.collision_backend,
        )
        extra = checks if path == args.collisions else {}
        robot = robots[space]
        learner = None
        if cutoff:
            learner = LocalLinearMap(
                robot.home,
                robot.n_task,
                config.learner["radius"],
                config.learner["learning_rate"],
                cutoff=float(cutoff),
            )
        return explore(config, robot=robot, learner=learner, compiled=path != "generic", **extra)

    for method, path, axes in rows:  # compile (numba) outside the timing
        run(method, path, axes, 2000)
    q = robot.sample(1, 0)[0]
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id

    def bare() -> None:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)

    def fk_now() -> float:
        return min(timeit.repeat(bare, number=20_000, repeat=3)) / 20_000

    best: dict[tuple[str, str, str], float] = {}
    ratio: dict[tuple[str, str, str], float] = {}
    prototypes: dict[tuple[str, str, str], int | None] = {}
    t_fk = float("inf")
    for _ in range(args.rounds):
        for row in rows:
            # the FK call measured just before and after each run: the ratio compares the same stretch
            # of machine time (on a shared machine the load changes between runs)
            before = fk_now()
            result = run(*row, args.samples)
            beside = (before + fk_now()) / 2
            t_fk = min(t_fk, beside)
            best[row] = max(best.get(row, 0.0), result.samples_per_second)
            ratio[row] = min(ratio.get(row, float("inf")), 1 / result.samples_per_second / beside)
            prototypes[row] = result.n_prototypes
    print(f"{robot.name}, {args.samples} samples per run, best of {args.rounds} interleaved rounds")
    print(f"bare Pinocchio FK: {t_fk * 1e6:.2f} us/call (best); 'x bare FK': the best round's ratio")
    head = f"{'method':<8} {'path':<9} {'task':<9} {'samples/s':>10} {'us/sample':>10} {'x bare FK':>10}"
    print(head + f" {'vs first':>8} prototypes")
    for row in rows:
        rate = best[row]
        print(
            f"{row[0]:<8} {row[1]:<9} {row[2]:<9} {rate:>10,.0f} {1e6 / rate:>10.2f} {ratio[row]:>10.1f} "
            f"{rate / best[rows[0]]:>8.2f} {prototypes[row]}"
        )
    for axes in spaces:
        for method in methods:
            if args.collisions:
                ratios = [
                    f"{best[(method, args.collisions, axes)] / best[(method, p, axes)]:.2f}x {p}"
                    for p in paths[:-1]
                ]
                print(f"{method} {axes} with collisions {args.collisions}: {', '.join(ratios)}")
            if axes != spaces[0]:
                vs = [f"{best[(method, p, axes)] / best[(method, p, spaces[0])]:.2f}x {p}" for p in paths]
                print(f"{method} {axes} against {spaces[0]}: {', '.join(vs)}")


if __name__ == "__main__":
    main()
