"""Benchmark of the exploration loop: samples per second with learning on COMAN, for each method.

Run: ``python scripts/bench_explore.py [--samples 100000] [--methods ds,active,gb] [--path both]``.
Reports each method's throughput on the compiled path, the generic (per-sample Python) path or both, its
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

import pinocchio as pin

from gbds import RunConfig, explore, load_robot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=100_000)
    parser.add_argument("--methods", default="ds,active")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--path", choices=("compiled", "generic", "both"), default="compiled")
    args = parser.parse_args()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    paths = ["compiled", "generic"] if args.path == "both" else [args.path]
    rows = [(m, p) for m in methods for p in paths]

    robot = load_robot("coman")
    for method, path in rows:  # compile (numba) outside the timing
        explore(
            RunConfig(method=method, samples=2000, seed=args.seed), robot=robot, compiled=path == "compiled"
        )
    q = robot.sample(1, 0)[0]
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id

    def bare() -> None:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)

    def fk_now() -> float:
        return min(timeit.repeat(bare, number=20_000, repeat=3)) / 20_000

    best: dict[tuple[str, str], float] = {}
    ratio: dict[tuple[str, str], float] = {}
    prototypes: dict[str, int | None] = {}
    t_fk = float("inf")
    for _ in range(args.rounds):
        for row in rows:
            # the FK call measured just before and after each run: the ratio compares the same stretch
            # of machine time (on a shared machine the load changes between runs)
            before = fk_now()
            config = RunConfig(method=row[0], samples=args.samples, seed=args.seed, eval_every=args.samples)
            result = explore(config, robot=robot, compiled=row[1] == "compiled")
            beside = (before + fk_now()) / 2
            t_fk = min(t_fk, beside)
            best[row] = max(best.get(row, 0.0), result.samples_per_second)
            ratio[row] = min(ratio.get(row, float("inf")), 1 / result.samples_per_second / beside)
            prototypes[row[0]] = result.n_prototypes
    print(f"COMAN, {args.samples} samples per run, best of {args.rounds} interleaved rounds")
    print(f"bare Pinocchio FK: {t_fk * 1e6:.2f} us/call (best); 'x bare FK': the best round's ratio")
    head = f"{'method':<8} {'path':<9} {'samples/s':>10} {'us/sample':>10} {'x bare FK':>10} {'vs first':>8}"
    print(head + " prototypes")
    for row in rows:
        rate = best[row]
        print(
            f"{row[0]:<8} {row[1]:<9} {rate:>10,.0f} {1e6 / rate:>10.2f} {ratio[row]:>10.1f} "
            f"{rate / best[rows[0]]:>8.2f} {prototypes[row[0]]}"
        )


if __name__ == "__main__":
    main()
