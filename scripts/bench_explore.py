"""Benchmark of the exploration loop: samples per second of Direction Sampling with learning on COMAN.

Run: ``python scripts/bench_explore.py [--samples 100000] [--method ds]``. Reports the throughput, the
cost per sample, and its ratio to a bare Pinocchio FK call (forwardKinematics + updateFramePlacement)
measured in the same process: the ratio says how far the loop is from the cost of the oracle alone.
One core: numba and BLAS threads are pinned to one.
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
    parser.add_argument("--method", default="ds")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    robot = load_robot("coman")
    explore(RunConfig(method=args.method, samples=2000, seed=args.seed))  # compile (numba) outside the timing
    q = robot.sample(1, 0)[0]
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id

    def bare() -> None:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)

    t_fk = min(timeit.repeat(bare, number=20_000, repeat=7)) / 20_000
    config = RunConfig(method=args.method, samples=args.samples, seed=args.seed, eval_every=args.samples)
    result = explore(config)
    per_sample = 1.0 / result.samples_per_second
    print(f"method {args.method}, {args.samples} samples, {result.n_prototypes} prototypes at the end")
    print(f"bare Pinocchio FK:        {t_fk * 1e6:8.2f} us/call")
    rate = result.samples_per_second
    print(f"exploration with learning: {per_sample * 1e6:8.2f} us/sample = {rate:,.0f} samples/s")
    print(f"ratio to bare FK:          {per_sample / t_fk:8.1f}")


if __name__ == "__main__":
    main()
