"""Ceiling experiment of the learned IK's time floor (issue 13): what asking the map costs at the least.

Run: ``python scripts/query_bound.py [--robot coman] [--targets 10000]`` (the run folders of
``scripts/bench_ik.py``, explored there if missing). On the same targets and in one process it times

- damped least squares from home (the floor's baseline) and from the map's answers given (the
  refinement alone);
- the map's query as ``LearnedIK.solve(refine="none")`` does it (search and blend);
- the blend alone: for each target the prototypes within the cutoff found beforehand (scipy's KD-tree,
  not timed), then only the arithmetic of g(x) = sum_p b_p (o_p + W_p (x - c_p) / d) / sum_p b_p with
  b_p = exp(-|x - c_p|^2 / (2 d^2)), the prototypes in the order the tree returns them and in a copy
  stored in that order (contiguous: the least memory traffic any layout gives).

The floor (learned + jacobian at most 0.7x of DLS from home) needs query + refinement <= 0.7x; the blend
alone bounds the query from below whatever the neighbour search.
"""

from __future__ import annotations

import argparse
import math
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
from scipy.spatial import cKDTree

from bench_ik import BUDGETS, TOL, learned_ik, reachable_targets
from gbds._typing import FloatArray, IntArray
from gbds.ik.dls import dls_batch


@numba.njit(cache=True)
def blend(
    X: FloatArray, F: FloatArray, W: FloatArray, offsets: FloatArray, idx: IntArray, start: IntArray, d: float
) -> FloatArray:
    """g(X[r]) from the prototypes idx[start[r]:start[r + 1]], (N, n)."""
    n = offsets.shape[1]
    out = np.zeros((X.shape[0], n))
    half_inv_d2 = 0.5 / (d * d)
    for r in range(X.shape[0]):
        s = 0.0
        for t in range(start[r], start[r + 1]):
            p = idx[t]
            d0, d1, d2 = X[r, 0] - F[p, 0], X[r, 1] - F[p, 1], X[r, 2] - F[p, 2]
            b = math.exp(-(d0 * d0 + d1 * d1 + d2 * d2) * half_inv_d2)
            s += b
            for j in range(n):
                out[r, j] += b * (offsets[p, j] + (W[p, j, 0] * d0 + W[p, j, 1] * d1 + W[p, j, 2] * d2) / d)
        if s > 0.0:  # none within the cutoff: the map takes the nearest prototype, left out here
            for j in range(n):
                out[r, j] /= s
    return out


def best_of(fn: Callable[[], object], rounds: int, n: int) -> float:
    """The fastest of ``rounds`` calls, per target [us]."""
    fn()
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times) / n * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robot", default="coman")
    parser.add_argument("--targets", type=int, default=10_000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--runs-dir", type=Path, default=Path("/tmp/gbds-bench-ik"))
    args = parser.parse_args()
    ik = learned_ik(args.robot, args.runs_dir, BUDGETS.get(args.robot, 100_000))
    X = reachable_targets(ik, args.targets, np.random.default_rng(0))
    robot, state = ik.robot, ik.learner.state()
    F, Off, W = state["centres"], state["offsets"], state["slopes"]
    d, cutoff = float(state["radius"]), float(state["cutoff"])
    found = cKDTree(F).query_ball_point(X, cutoff * d)
    counts = np.array([len(f) for f in found])
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    idx = np.concatenate([np.asarray(f, dtype=np.int64) for f in found])
    contiguous = np.arange(idx.size, dtype=np.int64)
    Fc, Offc, Wc = F[idx], Off[idx], W[idx]
    answers = ik.solve(X).q
    home = np.tile(robot.home, (len(X), 1))
    n = len(X)
    rows = {
        "DLS from home": best_of(lambda: dls_batch(robot, X, home, tol=TOL), args.rounds, n),
        "DLS from the map's answers (refinement alone)": best_of(
            lambda: dls_batch(robot, X, answers, tol=TOL), args.rounds, n
        ),
        "the map's query (LearnedIK, refine none)": best_of(lambda: ik.solve(X), args.rounds, n),
        "the blend alone, prototypes as stored": best_of(
            lambda: blend(X, F, W, Off, idx, start, d), args.rounds, n
        ),
        "the blend alone, prototypes contiguous": best_of(
            lambda: blend(X, Fc, Wc, Offc, contiguous, start, d), args.rounds, n
        ),
    }
    base = rows["DLS from home"]
    print(f"{args.robot}: {n} targets, {len(F)} prototypes, {counts.mean():.1f} within the cutoff on average")
    for label, us in rows.items():
        print(f"  {label:<48} {us:7.2f} us per target  {us / base:5.2f}x DLS from home")
    need = 0.7 * base - rows["DLS from the map's answers (refinement alone)"]
    print(f"  the floor (0.7x) leaves the query {need:.2f} us per target")


if __name__ == "__main__":
    main()
