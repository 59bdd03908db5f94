"""Ceiling experiment of the pose throughput floor (issue 17): what a pose sample costs at the least.

Run: ``python scripts/pose_bound.py [--samples 100000] [--rounds 2] [--methods ds,gb]``. On COMAN, in one
process, for each method in position (``xyz``) and pose space with the defaults, it

- times the compiled loop (best of the rounds, interleaved over all rows with the replay below, so that a
  busy machine slows all alike; the floor: pose at least 0.6x the samples/s of xyz);
- replays the run's samples through the map alone (predictions at the targets x*, updates at the
  positions reached), as the loop calls it: the map's share, the rest is FK, noise, explorer, weights;
- on the final map, times the map's arithmetic with an oracle search: every query's prototypes within
  the cutoff found beforehand (scipy's KD-tree, not timed), then only the responsibilities, the blend at
  x* and the blend and gradient step at x, over the run's own neighbourhoods (the prototypes the map held
  at each sample: they are numbered in insertion order and never move). No neighbour search can cost
  less than nothing, so xyz loop / (rest + oracle arithmetic) bounds what any search reaches ("none at
  x*" is the share of targets with no prototype within the cutoff, where the map takes the nearest one);
- times the memory traffic alone of the same neighbours' models (the rows o_p, W_p that every exact blend
  reads and the gradient step writes): xyz loop / (rest + traffic) bounds any exact implementation of the
  map with these defaults, whatever its search and arithmetic;
- on the final pose map, times the neighbour scan at x* with grids of other shapes (cells over the first
  g coordinates, ``cutoff * d / div`` wide, only the cells whose box lies within the cutoff probed), the
  alternatives to the shipped g = 3, div = 1.
"""

from __future__ import annotations

import argparse
import math
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numba
import numpy as np
from scipy.spatial import cKDTree

from bench_breakdown import _learn, reach_mask
from gbds import RunConfig, load_robot
from gbds._hashgrid import EMPTY, new_table, slot
from gbds._typing import FloatArray, IntArray
from gbds.learning._llm_grid import (
    _CELL_MARGIN,
    _build_grid,
    _dist2,
    _padded,
    _padded_wide,
)
from gbds.learning._llm_lanes import _bucket_dist2
from gbds.learning._llm_predict import _blend, _unit_offset
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.runs._compiled import SAMPLES_PER_CALL
from gbds.runs.config import build
from gbds.runs.loop import Loop


@numba.njit(cache=False)  # takes a kernel as an argument: not cacheable
def _oracle(
    XS: Any, X: Any, Q: Any, lists: Any, C: Any, F: Any, d: float, pad: Any, eta: float, idx: Any, bw: Any
) -> float:
    """The map's arithmetic for each sample with its neighbour lists given (lists: (start, ids) at x*, at x;
    idx, bw: buffers as long as the longest list).

    The gradient step writes F (a copy): its values drift from the run's, its cost does not.
    """
    n = Q.shape[1]
    out = np.empty(n)
    half_inv_d2, inv_d = 0.5 / (d * d), 1.0 / d
    total = 0.0
    for i in range(XS.shape[0]):
        for at in range(2):
            start, ids = lists[2 * at], lists[2 * at + 1]
            xs = pad(XS[i] if at == 0 else X[i])
            count = 0
            s = 0.0
            for u in range(start[i], start[i + 1]):
                p = ids[u]
                b = math.exp(-_dist2(C, p, xs) * half_inv_d2)
                idx[count] = p
                bw[count] = b
                s += b
                count += 1
            if count == 0:
                continue
            _blend(xs, C, F, idx, bw, count, s, inv_d, out)
            if at == 1:
                a = len(xs)
                for t in range(count):
                    p = idx[t]
                    f = eta * 1e-9 * bw[t] / s  # tiny: the map stays close to the run's
                    us = _unit_offset(C, p, xs, inv_d)
                    for j in range(n):
                        fe = f * (Q[i, j] - out[j])
                        F[p, j] += fe
                        for c in range(a):
                            F[p, n + a * j + c] += fe * us[c]
            total += out[0]
    return total


@numba.njit(cache=False)  # takes a kernel as an argument: not cacheable
def _traffic(lists: Any, F: Any) -> float:
    """Only the memory traffic of the map's models: each sample reads the rows of F (o_p, W_p) of its
    neighbours at x*, and reads and writes those at x, with no other arithmetic: what any exact blend and
    gradient step over these neighbours must move (F: a copy; the sums run per column, so that no chain of
    additions, only the loads, sets the pace)."""
    acc = np.zeros(F.shape[1])
    for i in range(lists[0].shape[0] - 1):
        for at in range(2):
            start, ids = lists[2 * at], lists[2 * at + 1]
            for u in range(start[i], start[i + 1]):
                p = ids[u]
                for c in range(F.shape[1]):
                    acc[c] += F[p, c]
                if at == 1:
                    for c in range(F.shape[1]):
                        F[p, c] += 1e-300
    return acc.sum()


@numba.njit(cache=False)  # takes a kernel as an argument: not cacheable
def _scan(
    XS: Any, links: Any, slots: Any, table: Any, w: float, cut: float, div: int, pad: Any
) -> tuple[int, int]:
    """The prototypes within ``cut`` of each query from cells ``w`` wide over the table's g coordinates,
    offsets -div .. div per axis, probing only the cells whose box lies within the cutoff (a depth-first
    walk over the axes that drops a branch as soon as its partial gap exceeds the cutoff): (found, probes).
    """
    g = table.shape[1] - 1
    cut2 = cut * cut
    mask = table.shape[0] // 2 - 1
    width = 2 * div + 1
    key = np.empty(g, np.int64)
    cx = np.empty(g, np.int64)
    gap2 = np.empty((g, width))
    level = np.empty(g, np.int64)
    partial = np.empty(g + 1)
    found = 0
    probes = 0
    for i in range(XS.shape[0]):
        x = XS[i]
        xs = pad(x)
        for j in range(g):
            cx[j] = math.floor(x[j] / w)
            for o in range(width):
                lo = (cx[j] + o - div) * w
                gap = max(lo - x[j], x[j] - lo - w, 0.0)
                gap2[j, o] = gap * gap
        j = 0
        level[0] = 0
        partial[0] = 0.0
        while j >= 0:
            if level[j] == width:  # this axis is done: back to the previous one
                j -= 1
                if j >= 0:
                    level[j] += 1
                continue
            v = partial[j] + gap2[j, level[j]]
            if v > cut2:
                level[j] += 1
                continue
            if j < g - 1:
                partial[j + 1] = v
                j += 1
                level[j] = 0
                continue
            for t in range(g):
                key[t] = cx[t] + level[t] - div
            probes += 1
            bucket = table[slot(table, key, mask), g]
            while bucket != EMPTY:
                acc, low = _bucket_dist2(slots, bucket, xs)
                if low <= cut2:
                    for t in range(links[bucket, 1]):
                        found += acc[t] <= cut2
                bucket = links[bucket, 0]
            level[j] += 1
    return found, probes


def _collector(kept: list[dict[str, Any]]) -> Callable[[int, dict[str, Any]], None]:
    """The loop's block callback that keeps each block's samples in ``kept``."""
    return lambda _, block: kept.append(block)


def _best(fn: Callable[[], Any], rounds: int) -> float:
    best = math.inf
    for _ in range(rounds):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _lists(tree: cKDTree, X: FloatArray, cut: float, before: IntArray) -> tuple[IntArray, IntArray]:
    """For each query X[i], the prototypes within ``cut`` among the first before[i], as (start, ids)."""
    found = [[p for p in f if p < b] for f, b in zip(tree.query_ball_point(X, cut), before, strict=True)]
    start = np.zeros(len(X) + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(f) for f in found])
    return start, np.concatenate([np.asarray(f, dtype=np.int64) for f in found])


def measure(method: str, axes: str, samples: int, rounds: int) -> dict[str, Any]:
    """One row, timed but for the loop and the replay (``run``, ``replay``: :func:`main` interleaves their
    rounds over all rows): the oracle arithmetic and the traffic [s per sample], the final map."""
    robot = load_robot("coman", task_axes=axes)
    config = RunConfig(
        robot={"spec": "coman", "task_axes": axes}, method=method, samples=samples, eval_targets=[]
    )
    blocks: list[dict[str, Any]] = []

    def run() -> None:
        loop = Loop(build(config, robot))
        loop.compiled_path()
        blocks.clear()
        loop.run(samples, _collector(blocks), 10_000, None, samples)

    run()  # compiles, and keeps the samples (every round's are the same)
    s = {
        c: np.ascontiguousarray(np.concatenate([b[c] for b in blocks]))
        for c in ("x", "q", "weight", "x_star", "event")
    }
    X, Q, W, XS = s["x"], s["q"], s["weight"], s["x_star"]
    reach = reach_mask(s["event"], method)
    final: dict[str, LocalLinearMap] = {}
    counts = np.empty(samples + 1, dtype=np.int64)

    def replay() -> None:
        model = LocalLinearMap(robot.home, robot.n_task, radius=config.learner["radius"])
        for i0 in range(0, samples, SAMPLES_PER_CALL):
            model.reserve(SAMPLES_PER_CALL)
            m, P, cells = model.kernel_arrays()
            i1 = min(samples, i0 + SAMPLES_PER_CALL)
            model.set_counts(*_learn(X, Q, W, XS, reach, m, P, cells, i0, i1, True, counts))
        final["map"] = model

    replay()
    model = final["map"]
    P, k = model.n_prototypes, model.n_task
    cut = model.cutoff * model.radius
    tree = cKDTree(model.centres)
    counts[samples] = P
    # the run's own neighbourhoods: at x*, the prototypes before sample i; at x, also the one it inserted
    lists = (*_lists(tree, XS, cut, counts[:-1]), *_lists(tree, X, cut, counts[1:]))
    neighbours = (len(lists[1]) / samples, len(lists[3]) / samples)
    alone = float(np.mean(np.diff(lists[0]) == 0))  # targets with no prototype within the cutoff
    pad = _padded_wide if k > 3 else _padded
    C, F = model._C, model._F.copy()
    longest = max(int(np.diff(lists[0]).max()), int(np.diff(lists[2]).max()), 1)
    buffers = (np.empty(longest, dtype=np.int64), np.empty(longest))
    args = (XS, X, Q, lists, C, F, model.radius, pad, model.learning_rate, *buffers)
    _oracle(*args)
    t_oracle = _best(lambda: _oracle(*args), rounds) / samples
    _traffic(lists, F)
    t_traffic = _best(lambda: _traffic(lists, F), rounds) / samples
    return {
        "run": run,
        "replay": replay,
        "loop": math.inf,
        "map": math.inf,
        "oracle": t_oracle,
        "traffic": t_traffic,
        "row_bytes": F.shape[1] * 8,
        "neighbours": neighbours,
        "alone": alone,
        "prototypes": P,
        "model": model,
        "XS": XS,
        "pad": pad,
    }


def grid_variants(row: dict[str, Any], rounds: int) -> list[tuple[int, int, float, float, float]]:
    """(g, div, us per query, probes, found) of the scan at x* on the final map, for each grid shape."""
    model, XS, pad = row["model"], row["XS"], row["pad"]
    C, P, cut = model._C, model.n_prototypes, model.cutoff * model.radius
    out = []
    for g, div in [(3, 1), (3, 2), (4, 1), (5, 1), (6, 1)]:
        w = cut / div * _CELL_MARGIN
        links, slots, table, _ = _build_grid(C, P, w, new_table(1024, g))
        _scan(XS[:10], links, slots, table, w, cut, div, pad)
        found, probes = _scan(XS, links, slots, table, w, cut, div, pad)
        t = _best(partial(_scan, XS, links, slots, table, w, cut, div, pad), rounds)
        out.append((g, div, t / len(XS) * 1e6, probes / len(XS), found / len(XS)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=100_000)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--methods", default="ds,gb")
    args = parser.parse_args()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    rows = {(m, a): measure(m, a, args.samples, args.rounds) for m in methods for a in ("xyz", "pose")}
    for _ in range(args.rounds):  # interleaved over rows, so that a busy machine slows all of them alike
        for r in rows.values():
            r["loop"] = min(r["loop"], _best(r["run"], 1) / args.samples)
            r["map"] = min(r["map"], _best(r["replay"], 1) / args.samples)
    for r in rows.values():
        r["rest"] = r["loop"] - r["map"]
    print(f"COMAN, {args.samples} samples, best of {args.rounds} rounds, one core; us per sample")
    print(
        f"{'method':<7}{'task':<6}{'loop':>8}{'map':>8}{'rest':>8}{'oracle':>8}{'traffic':>8}"
        "  neighbours x* / x  none at x*  row bytes  prototypes"
    )
    for (m, a), r in rows.items():
        print(
            f"{m:<7}{a:<6}{r['loop'] * 1e6:>8.2f}{r['map'] * 1e6:>8.2f}{r['rest'] * 1e6:>8.2f}"
            f"{r['oracle'] * 1e6:>8.2f}{r['traffic'] * 1e6:>8.2f}  {r['neighbours'][0]:>6.1f} / "
            f"{r['neighbours'][1]:<6.1f} {r['alone']:>10.1%} {r['row_bytes']:>10} {r['prototypes']:>11}"
        )
    for m in methods:
        xyz, pose = rows[(m, "xyz")], rows[(m, "pose")]
        print(
            f"{m}: pose / xyz measured {xyz['loop'] / pose['loop']:.2f}x; with a free neighbour search at "
            f"most {xyz['loop'] / (pose['rest'] + pose['oracle']):.2f}x; moving the models' rows alone at "
            f"most {xyz['loop'] / (pose['rest'] + pose['traffic']):.2f}x (floor 0.6x)"
        )
    for m in methods:
        print(f"{m} pose, scan at x* on the final map: g, div, us/query, probes, found")
        for g, div, t, probes, found in grid_variants(rows[(m, "pose")], args.rounds):
            print(f"  g={g} div={div}: {t:7.2f} us  {probes:7.1f} probes  {found:6.1f} found")


if __name__ == "__main__":
    main()
