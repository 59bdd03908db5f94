"""Benchmark of the exploration loop: samples per second with learning on COMAN, for each method.

Run: ``python scripts/bench_explore.py [--samples 100000] [--methods ds,active,gb]``. Reports each
method's throughput, its cost per sample as a ratio to a bare Pinocchio FK call (forwardKinematics +
updateFramePlacement) measured in the same process, and each method's throughput relative to the first
one (random Direction Sampling by default). Methods are measured in interleaved rounds so that a busy
machine slows all of them alike; the best round counts. One core: numba and BLAS threads pinned to one.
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
    args = parser.parse_args()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]

    robot = load_robot("coman")
    for method in methods:  # compile (numba) outside the timing
        explore(RunConfig(method=method, samples=2000, seed=args.seed), robot=robot)
    q = robot.sample(1, 0)[0]
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id

    def bare() -> None:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)

    t_fk = min(timeit.repeat(bare, number=20_000, repeat=7)) / 20_000
    best: dict[str, float] = {}
    prototypes: dict[str, int | None] = {}
    for _ in range(args.rounds):
        for method in methods:
            config = RunConfig(method=method, samples=args.samples, seed=args.seed, eval_every=args.samples)
            result = explore(config, robot=robot)
            best[method] = max(best.get(method, 0.0), result.samples_per_second)
            prototypes[method] = result.n_prototypes
    print(f"COMAN, {args.samples} samples per run, best of {args.rounds} interleaved rounds")
    print(f"bare Pinocchio FK: {t_fk * 1e6:.2f} us/call")
    head = f"{'method':<8} {'samples/s':>10} {'us/sample':>10} {'x bare FK':>10} {'vs ' + methods[0]:>8}"
    print(head + " prototypes")
    for method in methods:
        rate = best[method]
        print(
            f"{method:<8} {rate:>10,.0f} {1e6 / rate:>10.2f} {1 / rate / t_fk:>10.1f} "
            f"{rate / best[methods[0]]:>8.2f} {prototypes[method]}"
        )


if __name__ == "__main__":
    main()
