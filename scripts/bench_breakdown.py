"""Where a compiled Direction Sampling sample's time goes, on COMAN, one core.

Run: ``python scripts/bench_breakdown.py [--samples 100000] [--rounds 3] [--method ds]``. Runs the loop
on the compiled path (no evaluations, blocks of 10^4 as a run's), then replays its samples through each
compiled part alone, in numba loops without Python between the calls: the learner's update (rebuilding
the map as the run did), its prediction at the targets on the same map, the noise, the FK with
Pinocchio's operations, the sample weight; the explorer and the kernel's bookkeeping are the rest. Each
figure is the best of the rounds, per sample, beside the bare Pinocchio FK call.
"""

from __future__ import annotations

import argparse
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
import timeit
from typing import Any

import numba
import numpy as np
import pinocchio as pin

from gbds import RunConfig, load_robot
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_TARGET
from gbds.learning.compiled import llm_buffers, llm_predict, llm_update
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.noise import _perturb
from gbds.learning.weights import sample_weight, unit_scale
from gbds.robot.exact_chain import exact_poses
from gbds.runs._compiled import SAMPLES_PER_CALL
from gbds.runs.config import build
from gbds.runs.loop import Loop


@numba.njit(cache=True)
def _learn(
    X: Any,
    Q: Any,
    W: Any,
    XS: Any,
    reach: Any,
    m: Any,
    P: int,
    cells: int,
    i0: int,
    i1: int,
    predict: bool,
    counts: Any,
) -> tuple[int, int]:
    """Update the map with samples i0 .. i1 - 1 (and predict at each REACH target first, if asked), as the
    loop does; counts[i] = the prototypes before sample i."""
    work = llm_buffers(X.shape[1], Q.shape[1])
    out = np.empty(Q.shape[1])
    for i in range(i0, i1):
        counts[i] = P
        if predict and reach[i]:
            work = llm_predict(XS[i], out, m, P, cells, work)
        code, work = llm_update(X[i], Q[i], W[i], m, P, cells, work)
        P += code > 0
        cells += code == 2
    return P, cells


@numba.njit(cache=True)
def _noise(Q: Any, XS: Any, A: Any, b: Any, vectors: Any, params: Any, normals: Any) -> None:
    q = np.empty(Q.shape[1])
    for i in range(Q.shape[0]):
        q[:] = Q[i]
        _perturb(q, XS[i], A, b, vectors, params, normals[i % normals.shape[0]])


@numba.njit(cache=True)
def _weights(X: Any, XS: Any, Q: Any, scale: Any) -> float:
    total = 0.0
    for i in range(1, X.shape[0]):
        total += sample_weight(XS[i], XS[i - 1], X[i], X[i - 1], Q[i], Q[i - 1], scale, 1.0)
    return total


def reach_mask(events: Any, method: str) -> Any:
    """Which samples commanded g(x*) (REACH), from the run's event flags: not the returns home. A return
    of Direction Sampling is its one EVENT_HOME sample; one of Goal Babbling is a whole path, from its
    EVENT_HOME sample to the next path's EVENT_NEW_TARGET.

    Args:
        events: the samples' ``event`` column (N,).
        method: the explorer ("gb" or another).

    Returns:
        (N,) bool, C-contiguous.
    """
    home = (events & EVENT_HOME) != 0
    if method == "gb":
        starts = np.flatnonzero(events & (EVENT_HOME | EVENT_NEW_TARGET))
        path = np.searchsorted(starts, np.arange(len(events)), side="right") - 1  # the path of each sample
        home = np.where(path >= 0, home[starts[np.maximum(path, 0)]], False)
    return np.ascontiguousarray(~home)


def _best(fn: Any, rounds: int) -> float:
    best = float("inf")
    for _ in range(rounds):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=100_000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--method", default="ds")
    args = parser.parse_args()
    N = args.samples
    robot = load_robot("coman")
    config = RunConfig(method=args.method, samples=N, eval_targets=[])
    runs: list[dict[str, Any]] = []
    t_loop = float("inf")
    for _ in range(args.rounds + 1):  # the first compiles
        loop = Loop(build(config, robot))
        loop.compiled_path()
        runs.append({})
        t = time.perf_counter()
        loop.run(N, lambda t, buf: runs[-1].setdefault("blocks", []).append(buf), 10_000, None, N)
        t_loop = min(t_loop, (time.perf_counter() - t) / N)
    s = {
        c: np.concatenate([b[c] for b in runs[-1]["blocks"]]) for c in ("x", "q", "weight", "x_star", "event")
    }
    X, Q, W, XS = s["x"], s["q"], s["weight"], s["x_star"]
    reach = reach_mask(s["event"], args.method)
    counts = np.empty(N, dtype=np.int64)

    def learn(predict: bool) -> Any:
        def go() -> None:
            model = LocalLinearMap(robot.home, robot.n_task)
            for i0 in range(
                0, N, SAMPLES_PER_CALL
            ):  # as the loop: room for one kernel call's insertions at a time
                model.reserve(SAMPLES_PER_CALL)
                m, P, cells = model.kernel_arrays()
                model.set_counts(
                    *_learn(
                        X, Q, W, XS, reach, m, P, cells, i0, min(N, i0 + SAMPLES_PER_CALL), predict, counts
                    ),
                )

        return go

    learn(True)()
    t_update = _best(learn(False), args.rounds) / N
    t_predict = _best(learn(True), args.rounds) / N - t_update
    noise = Loop(build(config, robot)).noise
    A, b, vectors, params, drawn, _ = noise.kernel_arrays()
    normals = np.random.default_rng(0).standard_normal((1024, drawn.shape[1]))
    nz = (Q, XS, A, b, vectors, params, normals)
    _noise(*nz)
    t_noise = _best(lambda: _noise(*nz), args.rounds) / N
    out = np.empty((N, 3))
    assert robot.exact_chain is not None
    chain, eye, no_rotations = robot.exact_chain, np.eye(3), np.empty((0, 3, 3))  # the positions alone
    exact_poses(Q[:10], chain, eye, out[:10], no_rotations)
    t_fk = _best(lambda: exact_poses(Q, chain, eye, out, no_rotations), args.rounds) / N
    scale = unit_scale([j.type for j in robot.joints])
    _weights(X, XS, Q, scale)
    t_weight = _best(lambda: _weights(X, XS, Q, scale), args.rounds) / N
    q = Q[0].copy()
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id

    def bare() -> None:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)

    t_bare = min(timeit.repeat(bare, number=20_000, repeat=7)) / 20_000
    parts = {
        "learner update (insertion + gradient step)": t_update,
        "learner prediction g(x*)": t_predict,
        "noise and clipping": t_noise,
        "FK (Pinocchio's operations)": t_fk,
        "sample weight": t_weight,
    }
    rest = t_loop - sum(parts.values())
    print(
        f"COMAN, {args.method}, {N} samples, best of {args.rounds}; bare Pinocchio FK {t_bare * 1e6:.2f} us"
    )
    print(f"{'part':<44} {'us/sample':>9} {'x bare FK':>9}")
    for name, t in [
        *parts.items(),
        ("explorer, buffers, kernel bookkeeping (rest)", rest),
        ("sample", t_loop),
    ]:
        print(f"{name:<44} {t * 1e6:>9.2f} {t / t_bare:>9.2f}")


if __name__ == "__main__":
    main()
