"""The geometric backend's shape kernels on a robot's recorded postures (docs/collisions.md, "Speed").

Run: ``python scripts/bench_shape_kernels.py [--robot coman] [--samples 20000] [--seed 0] [--rounds 3]
[--segments 9000] [--postures FILE.npy]``. A Direction Sampling run with ``--collisions self`` on the
geometric backend records its saved postures (kept in ``--postures`` when given, and read from there when
that file exists: two trees compared on the same postures); on them, in compiled loops, the best of
``--rounds`` interleaved rounds (CPU time, one thread):

- the bodies' placements at a posture;
- every pair's lower bound (``pair_separation_of`` on each pair of the shape set);
- a full evaluation: every group's clearance, as the advancement evaluates it at a segment's start
  (the spheres first, a pair's own bound only where it could lower its group's least);
- the advancement along each of the first ``--segments`` executed segments (q+_{t-1}, q+_t), and how many
  of them it cuts short (the recording run's kernel let the robot go there: a cut is a bound's shortfall
  or jitter, the move-apart rule stopping a group that rests against another).
"""

from __future__ import annotations

import argparse
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np

from collision_bound import _checkers, _ds_run
from gbds._typing import FloatArray
from gbds.robot._advance_arrays import Advance
from gbds.robot._advance_kernels import _evaluate_all, advance
from gbds.robot._shape_kernels import body_placements, pair_separation_of


@numba.njit(cache=True)
def _placements(g: Advance, Q: FloatArray) -> float:
    """The bodies' placements at each posture."""
    acc = 0.0
    for i in range(Q.shape[0]):
        body_placements(Q[i], g.shapes, g.poses)
        acc += g.poses[0, 0, 0]
    return acc


@numba.njit(cache=True)
def _every_pair(g: Advance, Q: FloatArray) -> float:
    """Every pair's bound at each posture."""
    S, acc = g.shapes, 0.0
    for i in range(Q.shape[0]):
        body_placements(Q[i], S, g.poses)
        for p in range(S.pairs.shape[0]):
            acc += pair_separation_of(S.pairs, S.kind, S.size, S.placement, S.body, p, g.poses)[0]
    return acc


@numba.njit(cache=True)
def _full(g: Advance, Q: FloatArray) -> float:
    """Every group's clearance at each posture (the memo cleared: evaluated afresh)."""
    acc = 0.0
    for i in range(Q.shape[0]):
        g.memo_valid[0] = 0
        acc += _evaluate_all(g, Q[i])
    return acc


@numba.njit(cache=True)
def _segments(g: Advance, Q: FloatArray) -> int:
    """The advancement along each segment (Q[i], Q[i + 1]): how many it cuts."""
    out = np.empty(Q.shape[1])
    cut = 0
    for i in range(Q.shape[0] - 1):
        cut += advance(g, Q[i], Q[i + 1], out)[1]
    return cut


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robot", default="coman")
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=20_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--segments", type=int, default=9000)
    parser.add_argument("--postures", type=Path, help="the recorded postures (.npy): read, or written")
    args = parser.parse_args()
    robot, _, checker = _checkers(args.robot, None)
    if args.postures is not None and args.postures.exists():
        Q = np.load(args.postures)
    else:
        Q = _ds_run(robot, checker, args.samples, args.seed, None)[1]
        if args.postures is not None:
            np.save(args.postures, Q)
    g = checker.arrays
    postures = Q[: min(len(Q), 4000)]
    path = Q[: args.segments + 1]
    rows: dict[str, tuple[Callable[[], object], int]] = {
        "body placements, a posture": (lambda: _placements(g, postures), len(postures)),
        f"every pair's bound ({len(g.shapes.pairs)} pairs), a posture": (
            lambda: _every_pair(g, postures[:2000]),
            len(postures[:2000]),
        ),
        f"full evaluation ({len(g.group_start) - 1} groups), a posture": (
            lambda: _full(g, postures),
            len(postures),
        ),
        f"the advancement, a segment ({len(path) - 1} executed)": (lambda: _segments(g, path), len(path) - 1),
    }
    for fn, _ in rows.values():  # compiled outside the timing
        fn()
    best = dict.fromkeys(rows, np.inf)
    for _ in range(args.rounds):
        for name, (fn, count) in rows.items():
            t0 = time.process_time()
            fn()
            best[name] = min(best[name], (time.process_time() - t0) / count)
    print(f"{robot.name}, {len(Q)} recorded postures, best of {args.rounds} rounds, CPU")
    for name in rows:
        print(f"  {name}: {best[name] * 1e6:.2f} us")
    print(f"  segments cut by the advancement: {_segments(g, path)} of {len(path) - 1}")


if __name__ == "__main__":
    main()
