"""The local linear map's cost per sample in k = 3 and in k = 6 (pose) dimensions, at equal prototype counts.

Run: ``python scripts/bench_llm_dims.py [--fill 30000] [--samples 20000] [--rounds 5]``. Fills a 3-D map
(n = 7 joints, d = 0.05 m, the default cutoff 3 and eta 1) with ``--fill`` samples of random positions
in a 0.5 m cube, and a 6-D map with samples of the same positions and three orientation coordinates
uniform in +-0.3 m, until it holds as many prototypes. Then times, in a numba loop as the compiled
exploration loop calls them, one prediction g(x*) and one update (x, q, w = 0.5) per sample, best of
``--rounds`` rounds, each from the filled map:

- ``resident``: x near a random prototype (offsets of 0.2 d in all), x* as far again: no insertion, so
  both maps keep their prototype count, the comparison the issue asks for;
- ``fresh``: x from the filling distribution: the 6-D map inserts a prototype on most samples (its
  space is far from covered), the 3-D map on few.

Prints per sample [us] and the ratio to k = 3 measured in the same run; the floor is ratio <= 1.5.
"""

from __future__ import annotations

import argparse
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
from typing import Any

import numba
import numpy as np

from gbds.learning.compiled import llm_buffers, llm_predict, llm_update
from gbds.learning.local_linear_map import LocalLinearMap

N_JOINTS = 7
RADIUS = 0.05
POSITION_SPAN = 0.5
ORIENTATION_HALF_SPAN = 0.3
WEIGHT = 0.5
#: Offsets of a resident query from its prototype, and of its target, as a fraction of d.
RESIDENT_OFFSET = 0.2
FLOOR = 1.5


@numba.njit(cache=True)
def _samples(X: Any, XS: Any, Q: Any, m: Any, P: int, cells: int) -> int:
    """Predict at XS[i] and update with (X[i], Q[i], WEIGHT) for every row; returns the prototypes then."""
    work = llm_buffers(X.shape[1], Q.shape[1])
    out = np.empty(Q.shape[1])
    for i in range(X.shape[0]):
        work = llm_predict(XS[i], out, m, P, cells, work)
        code, work = llm_update(X[i], Q[i], WEIGHT, m, P, cells, work)
        P += code > 0
        cells += code == 2
    return P


def _draw(rng: np.random.Generator, count: int, k: int) -> Any:
    """Task vectors (count, k): positions in the cube, orientation coordinates in +-0.3 m."""
    X = rng.uniform(-POSITION_SPAN / 2, POSITION_SPAN / 2, (count, k))
    X[:, 3:] = rng.uniform(-ORIENTATION_HALF_SPAN, ORIENTATION_HALF_SPAN, (count, k - 3))
    return X


def _commands(X: Any, A: Any) -> Any:
    """Commands of a linear map q = A x [rad] (a map's cost does not depend on them)."""
    return np.ascontiguousarray(X @ A[:, : X.shape[1]].T)


def _fill(k: int, samples: int, target: int | None, rng: np.random.Generator, A: Any) -> LocalLinearMap:
    """A map filled with ``samples`` samples, or until it holds ``target`` prototypes."""
    model = LocalLinearMap(np.zeros(N_JOINTS), k, radius=RADIUS)
    X = _draw(rng, samples, k)
    Q = _commands(X, A)
    for x, q in zip(X, Q, strict=True):
        model.update(x, q, WEIGHT)
        if target is not None and model.n_prototypes >= target:
            break
    return model


def _time(state: dict[str, Any], X: Any, XS: Any, Q: Any, rounds: int) -> tuple[float, int]:
    """Best time per sample [s] of :func:`_samples` from the map of ``state``, and its prototypes after."""
    best = float("inf")
    P_end = 0
    for _ in range(rounds):
        model = LocalLinearMap.from_state(state)
        model.reserve(len(X))
        m, P, cells = model.kernel_arrays()
        t = time.perf_counter()
        P_end = _samples(X, XS, Q, m, P, cells)
        best = min(best, (time.perf_counter() - t) / len(X))
    return best, P_end


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--fill", type=lambda v: int(float(v)), default=30_000)
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=20_000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    A = rng.standard_normal((N_JOINTS, 6))
    maps = {3: _fill(3, args.fill, None, rng, A)}
    P = maps[3].n_prototypes
    maps[6] = _fill(6, args.fill, P, rng, A)
    if maps[6].n_prototypes != P:
        raise SystemExit(f"the 6-D map reached {maps[6].n_prototypes} prototypes, not {P}: raise --fill")
    _samples_warmup = _draw(rng, 2, 3), _draw(rng, 2, 6)
    for X in _samples_warmup:  # compile both variants outside the timing
        model = LocalLinearMap.from_state(maps[X.shape[1]].state())
        model.reserve(len(X))
        m, P0, cells = model.kernel_arrays()
        _samples(X, X, _commands(X, A), m, P0, cells)
    print(f"n = {N_JOINTS}, d = {RADIUS} m, cutoff 3, {P} prototypes in each map, {args.samples} samples")
    print(f"{'case':<10} {'k':>2} {'us/sample':>10} {'ratio':>6} {'prototypes after':>17}")
    worst = 0.0
    for case in ("resident", "fresh"):
        base = 0.0
        for k in (3, 6):
            model = maps[k]
            if case == "resident":
                rows = rng.integers(0, P, args.samples)
                step = RESIDENT_OFFSET * RADIUS / np.sqrt(k)
                X = model.centres[rows] + rng.normal(0.0, step, (args.samples, k))
                XS = X + rng.normal(0.0, step, (args.samples, k))
            else:
                X = _draw(rng, args.samples, k)
                XS = _draw(rng, args.samples, k)
            X, XS = np.ascontiguousarray(X), np.ascontiguousarray(XS)
            t, P_end = _time(model.state(), X, XS, _commands(X, A), args.rounds)
            if k == 3:
                base = t
            ratio = t / base
            if case == "resident":
                worst = max(worst, ratio)
            print(f"{case:<10} {k:>2} {t * 1e6:>10.2f} {ratio:>6.2f} {P_end:>17}")
    verdict = "met" if worst <= FLOOR else "NOT met"
    print(f"floor: ratio <= {FLOOR} at equal prototype counts (resident): {worst:.2f}, {verdict}")


if __name__ == "__main__":
    main()
