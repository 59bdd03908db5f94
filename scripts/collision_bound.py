"""Ceiling experiment of the collision cost floor (issue 14): what collision-aware exploration costs at least.

Run: ``python scripts/collision_bound.py [--robots coman,panda] [--method ds] [--samples 20000]
[--backend geometric [--seeds 0,1] [--segments 9000] [--obstacles FILE] [--coverage 100000]
[--truth 1000000]]``.
With ``--backend geometric`` it measures the geometric backend (issue 26) instead, against the exact
check: Direction Sampling runs with ``--collisions self`` (``all`` with ``--obstacles``) on the compiled
path, one per seed; their saved postures checked by coal (every posture as stored); the first
``--segments`` executed segments (q+_{t-1}, q+_t) swept by coal every 2 mrad (a contact there is a miss);
the fraction of uniform postures free by coal that the backend refuses; the cost of its cut a command
(in the kernel, on the recorded segments) and of one coal check of a saved q+, against the loop's; and the
commands the coal backend cuts in the same run (same seed, the generic loop). With ``--coverage N``
instead: Direction Sampling runs of N samples with either backend, one per seed, each run's coverage (the
fraction of the ground truth's occupied voxels it visited, as ``gbds evaluate`` measures it) of the
collision-free ground truths that coal and the geometric backend keep, and its discovered alpha volume;
the median over the seeds.
Otherwise, in one process, for each robot and on the same run, it times

- (a) the compiled loop, collisions off (the floor's baseline), and the generic (per-sample Python) loop
  that collision checks take;
- (b) the least any correct collision handling must do: ONE check of each executed posture q+_t of a
  ``--collisions self`` run, one posture a call as a sequential loop must make it, through each of
  coal's broad phases that Pinocchio offers (stopping at the first contact) and through every enabled
  pair without a broad phase; and, as a bound no per-sample loop reaches, the same postures in one
  batched call;
- (c) the checker's ``last_free`` on the segments (q+_{t-1}, q*_t) that run's loop gave it (recorded),
  split into commands that were not cut (the sweep alone) and commands cut short (sweep and bisection);
- and the whole ``--collisions self`` loop.

Beside them, two ways of checking fewer or cheaper postures, measured on the same segments and postures:
how far a point of the robot can move between two of the sweep's checks (the bound of conservative
advancement: over each checked pair of geometries, the sum over the joints between them of the joint's
motion times the farthest the geometry can lie from its axis, for which the chain of joint offsets plus
the geometry's bounding sphere is an upper bound), and how many checks a sweep with a step derived from
that bound would need at the resolution the 0.02 rad sweep has in the median; and, for a robot with
collision meshes, one check with each mesh replaced by its convex hull (coal's qhull), and whether the
answers stay the same.

The ceiling of the throughput ratio is a / (a + b): whatever the sweep does, a loop that checks each
sample once cannot be faster. Beside it: a_generic / (a_generic + b) relative to the compiled loop, the
ceiling of a generic loop (the collisions loop is generic: the compiled path calls no coal). The floors
are 0.5x on COMAN and 0.1x on panda (aim 0.3x). One core: numba and BLAS threads pinned to one; the
best of ``--rounds`` interleaved rounds counts; times are the process's CPU time (on a shared machine
wall time measures the other processes too).
"""

from __future__ import annotations

import argparse
import functools
import inspect
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import coal
import numba
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gbds import RunConfig, explore, load_robot
from gbds._typing import FloatArray
from gbds.analysis.alpha_shape import alpha_volume
from gbds.analysis.ground_truth import ground_truth_points
from gbds.analysis.report import evaluate_run
from gbds.exploration.explorer import EVENT_CUT
from gbds.robot._advance_arrays import Advance
from gbds.robot._advance_kernels import advance
from gbds.robot.collision_coal import DEFAULT_STEP, CoalBackend
from gbds.robot.collision_geometric import GeometricBackend
from gbds.robot.geometry import collision_data
from gbds.robot.model import Robot
from gbds.robot.obstacles import load_obstacles
from gbds.runs.folder import RunFolder
from gbds.voxels import coverage

FLOORS = {"coman": 0.5, "panda": 0.1}
#: coal's broad phases as Pinocchio wraps them (DynamicAABBTreeArray is left out: it misses contacts).
MANAGERS = ("DynamicAABBTree", "Naive", "SSaP", "SaP", "IntervalTree")


class _Recording:
    """A checker that keeps every segment the loop asks it to move along, its outcome and the fraction
    moved (a mixin before a backend class)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.segments: list[tuple[FloatArray, FloatArray, bool]] = []
        self.outcomes: list[FloatArray] = []
        self.fractions: list[float] = []

    def last_free_unchecked(self, q_from: FloatArray, q_to: FloatArray, *args: Any) -> Any:
        q_plus, fraction, cut = super().last_free_unchecked(q_from, q_to, *args)  # type: ignore[misc]
        self.segments.append((q_from.copy(), q_to.copy(), cut))
        self.outcomes.append(q_plus.copy())
        self.fractions.append(fraction)
        return q_plus, fraction, cut


class Recorder(_Recording, CoalBackend):
    """The coal backend, recording."""


class GeometricRecorder(_Recording, GeometricBackend):
    """The geometric backend, recording (its runs take the generic loop: the same samples, bit for bit)."""


def _check_all(model: pin.Model, data: pin.Data, manager: Any, P: list[FloatArray]) -> list[bool]:
    """One broad-phase collision check (early exit) of every configuration in P."""
    return [pin.computeCollisions(model, data, manager, p, True) for p in P]


def _sweep_all(sweep: Callable[[FloatArray, FloatArray], object], segments: list[Any]) -> list[object]:
    """The sweep of every segment (start, end)."""
    return [sweep(a, b) for a, b in segments]


def per_call(fn: Callable[[], object], calls: int) -> float:
    """The time of one call of ``fn`` run ``calls`` times in a row [us per call]."""
    t0 = time.process_time()
    fn()
    return (time.process_time() - t0) / calls * 1e6


def one_check_rows(checker: CoalBackend, robot: Robot, Q: FloatArray) -> dict[str, Callable[[], object]]:
    """Ways of checking each posture of Q (N, n) once, each a function that checks them all."""
    model, geometry = checker.geometry_model
    data, gdata = model.createData(), collision_data(geometry)
    P = [robot.to_pinocchio_unchecked(q).copy() for q in Q]
    rows: dict[str, Callable[[], object]] = {}
    for name in MANAGERS:
        manager = getattr(pin, f"BroadPhaseManager_{name}CollisionManager")(model, geometry, gdata)
        rows[f"broad phase {name}, one call a posture"] = functools.partial(
            _check_all, model, data, manager, P
        )
    rows["every enabled pair, no broad phase"] = lambda: [
        pin.computeCollisions(model, data, geometry, gdata, p, True) for p in P
    ]
    rows["the checker's in_collision_unchecked"] = lambda: [checker.in_collision_unchecked(q) for q in Q]
    pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(model, geometry, 1)
    batch = robot.to_pinocchio_batch(Q)
    rows["(bound) all postures in one batched call"] = lambda: pin.computeCollisionsInParallel(
        1, pool, batch, True, False
    )
    return rows


def motion_weights(checker: CoalBackend) -> FloatArray:
    """For each checked geometry pair, an upper bound on how far [m] a point of one geometry moves relative
    to the other per unit [rad, m] of each joint's motion, (pairs, n).

    Only the joints between the two geometries in the kinematic tree move them relative to each other (an
    obstacle's: every joint above the geometry); a revolute joint moves a point by at most its distance
    from the axis, bounded by the chain of joint offsets to the geometry plus its bounding sphere, a
    prismatic joint by its own motion.
    """
    model, geometry = checker.geometry_model
    prismatic = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")

    def chain(index: int, common: int) -> FloatArray:
        obj = geometry.geometryObjects[index]
        shape = obj.geometry
        reach = float(np.linalg.norm(obj.placement.act(np.asarray(shape.aabb_center)))) + shape.aabb_radius
        w = np.zeros(model.nv)
        for j in reversed(list(model.supports[obj.parentJoint])):
            if j == common:
                break
            joint = model.joints[j]
            slides = joint.shortname() in prismatic
            w[joint.idx_v] += 1.0 if slides else reach
            reach += float(np.linalg.norm(model.jointPlacements[j].translation))
            if slides:
                lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
                reach += float(max(abs(lo), abs(hi)))
        return w

    rows = []
    for pair in geometry.collisionPairs:
        ja = geometry.geometryObjects[pair.first].parentJoint
        jb = geometry.geometryObjects[pair.second].parentJoint
        common = max(set(model.supports[ja]) & set(model.supports[jb]))
        rows.append(chain(pair.first, common) + chain(pair.second, common))
    return np.array(rows)


def hull_check(checker: CoalBackend, robot: Robot, Q: FloatArray) -> tuple[float, float, int] | None:
    """One check a posture with each mesh replaced by its convex hull, and with the meshes: [us] each, and
    the postures whose answers differ (None: the robot has no meshes)."""
    model, geometry = checker.geometry_model
    hulls = geometry.copy()
    meshes = 0
    for obj in hulls.geometryObjects:
        if isinstance(obj.geometry, coal.BVHModelBase):
            mesh = obj.geometry.clone()
            mesh.buildConvexHull(True, "Qt")
            obj.geometry = mesh.convex
            meshes += 1
    if meshes == 0:
        return None
    data = model.createData()
    P = [robot.to_pinocchio_unchecked(q).copy() for q in Q]
    answers = []
    times = []
    for geom in (hulls, geometry):
        manager = pin.BroadPhaseManager_NaiveCollisionManager(model, geom, collision_data(geom))
        t0 = time.process_time()
        answers.append([pin.computeCollisions(model, data, manager, p, True) for p in P])
        times.append((time.process_time() - t0) / len(P) * 1e6)
    return times[0], times[1], int(np.sum(np.array(answers[0]) != np.array(answers[1])))


def bound(name: str, method: str, samples: int, rounds: int, seed: int) -> None:
    """Measure and print the rows of the module's docstring for one robot."""
    robot = load_robot(name)
    recorder = Recorder(robot)
    checker = CoalBackend(robot, matrix=recorder.matrix)

    def run(collisions: str, compiled: bool, chk: CoalBackend | None, n: int) -> float:
        config = RunConfig(
            robot={"spec": name}, method=method, samples=n, seed=seed, eval_every=n, collisions=collisions
        )
        t0 = time.process_time()
        explore(config, robot=robot, compiled=compiled, checker=chk)
        return (time.process_time() - t0) / n * 1e6

    run("self", False, recorder, samples)  # the segments and outcomes, and numba compiled
    run("none", True, None, 2000)
    Q = np.array(recorder.outcomes)
    segments = recorder.segments
    cut = np.array([c for _, _, c in segments])
    groups = {
        "every segment": [(a, b) for a, b, _ in segments],
        "commands not cut": [(a, b) for a, b, c in segments if not c],
        "commands cut short": [(a, b) for a, b, c in segments if c],
    }
    rows = one_check_rows(checker, robot, Q)
    sweep = checker.last_free_unchecked
    best: dict[str, float] = {}
    for _ in range(rounds):
        timed = {
            "(a) compiled loop, collisions off": run("none", True, None, samples),
            "(a) generic loop, collisions off": run("none", False, None, samples),
            "the collisions-self loop (generic)": run("self", False, checker, samples),
        }
        for label, fn in rows.items():
            timed[f"(b) {label}"] = per_call(fn, len(Q))
        for label, group in groups.items():
            if group:
                timed[f"(c) last_free, {label}"] = per_call(
                    functools.partial(_sweep_all, sweep, group), len(group)
                )
        for label, us in timed.items():
            best[label] = min(best.get(label, float("inf")), us)
    a, generic = best["(a) compiled loop, collisions off"], best["(a) generic loop, collisions off"]
    b = min(v for k, v in best.items() if k.startswith("(b)") and "(bound)" not in k)
    c = best["(c) last_free, every segment"]
    print(
        f"{name}, {method}, {samples} samples (seed {seed}), {cut.mean():.3f} of the commands cut short; "
        f"best of {rounds} interleaved rounds, CPU us per sample:"
    )
    for label, us in best.items():
        print(f"  {label:<58} {us:8.2f}")
    loop = best["the collisions-self loop (generic)"]
    print(f"  ceiling a / (a + b), compiled loop + one check:          {a / (a + b):.2f}x")
    print(f"  generic loop + one check, relative to the compiled loop: {a / (generic + b):.2f}x")
    print(f"  generic loop + last_free, relative to the compiled loop: {a / (generic + c):.2f}x")
    print(f"  measured, collisions-self loop / compiled loop:          {a / loop:.2f}x")
    floor = FLOORS.get(name)
    if floor is not None:
        verdict = "within reach" if a / (a + b) >= floor else "out of reach with coal on this machine"
        print(f"  floor {floor}x: {verdict} for a compiled loop with one check a sample")

    D = np.array([np.abs(b_ - a_) for a_, b_ in groups["every segment"]])
    span = D.max(axis=1)
    moving = span > 0
    motion = (D[moving] @ motion_weights(checker).T).max(axis=1)  # [m] over the whole segment
    checks = np.maximum(1, np.ceil(span[moving] / DEFAULT_STEP))
    between = motion / checks
    eps = float(np.median(between))
    print(
        f"  the 0.02 rad sweep: {checks.mean():.1f} postures a segment; a point moves up to "
        f"{100 * eps:.1f} cm between two checks (median; 90 %: {100 * np.percentile(between, 90):.1f} cm, "
        f"max {100 * between.max():.1f} cm)"
    )
    for step in (eps, 0.02, 0.05):
        print(
            f"  a sweep whose points move <= {100 * step:.1f} cm between checks: "
            f"{np.maximum(1, np.ceil(motion / step)).mean():.1f} postures a segment"
        )
    hull = hull_check(checker, robot, Q)
    if hull is not None:
        print(
            f"  convex hulls for the meshes: {hull[0]:.2f} us a check against {hull[1]:.2f} us with the "
            f"meshes; {hull[2]} of {len(Q)} postures answered differently"
        )
    print()


#: The judge's sweep of the geometric backend's segments [rad, m].
FINE = 0.002


@numba.njit(cache=True)
def _advance_all(g: Advance, starts: FloatArray, ends: FloatArray) -> int:
    """The advancement of every segment (starts[i] -> ends[i]) in one kernel: the cut count."""
    out = np.empty(starts.shape[1])
    cut = 0
    for i in range(starts.shape[0]):
        cut += advance(g, starts[i], ends[i], out)[1]
    return cut


def _checkers(name: str, obstacles: str | None) -> tuple[Robot, CoalBackend, GeometricBackend]:
    """The robot, and the coal and geometric backends on one matrix and scene (mode "all" with obstacles)."""
    robot = load_robot(name)
    mode: Literal["self", "all"] = "all" if obstacles else "self"
    scene = load_obstacles(obstacles) if obstacles else None
    coal_checker = CoalBackend(robot, mode, scene)
    return robot, coal_checker, GeometricBackend(robot, mode, scene, coal_checker.matrix)


def _ds_run(
    robot: Robot, checker: CoalBackend | GeometricBackend, samples: int, seed: int, obstacles: str | None
) -> tuple[Any, FloatArray, FloatArray, NDArray[np.bool_], float]:
    """A Direction Sampling run with these checks (compiled where the backend ships kernels): its result,
    saved postures q (N, n) [rad, m] and positions x (N, k) [m] (as stored), which commands were cut, and
    its CPU time a sample [us]."""
    backend = "geometric" if isinstance(checker, GeometricBackend) else "coal"
    section = {"mode": checker.mode, "backend": backend, "obstacles": obstacles}
    options: dict[str, Any] = {"method": "ds", "samples": samples, "seed": seed, "eval_every": samples}
    config = RunConfig(robot={"spec": robot.name}, collisions=section, **options)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.process_time()
        result = explore(config, out=Path(tmp) / "run", robot=robot, checker=checker)
        loop_us = (time.process_time() - t0) / samples * 1e6
        with RunFolder.open(Path(tmp) / "run") as run:
            saved = run.samples()
            Q = np.asarray(saved["q"], dtype=np.float64)
            X = np.asarray(saved["x"], dtype=np.float64)
            cut = (saved["event"] & EVENT_CUT) != 0
    return result, Q, X, cut, loop_us


def geometric(name: str, samples: int, seeds: list[int], segments: int, obstacles: str | None) -> None:
    """Measure and print the geometric backend's rows (the module's docstring) for one robot."""
    robot, coal_checker, checker = _checkers(name, obstacles)
    print(
        f"{name}, collisions {checker.mode}, geometric backend {checker.parameters()}, "
        f"{len(checker.shapes.pairs)} pairs"
    )
    for seed in seeds:
        result, Q, _, cut, loop_us = _ds_run(robot, checker, samples, seed, obstacles)
        coal_cut = _ds_run(robot, coal_checker, samples, seed, obstacles)[3]
        t0 = time.process_time()
        hits = coal_checker.in_collision_batch(Q)
        check_us = (time.process_time() - t0) / len(Q) * 1e6
        print(
            f"  seed {seed}: {hits.sum()} of {len(Q)} saved postures collide by coal; {cut.mean():.3f} of "
            "the "
            f"commands cut (coal's backend: {coal_cut.mean():.3f}); loop {loop_us:.1f} us a sample (CPU, "
            f"with compiling the first time), one coal check of a saved q+ {check_us:.1f} us "
            f"({result.samples_per_second:,.0f} samples/s)"
        )
        if seed == seeds[0]:
            starts, ends = Q[:segments], Q[1 : segments + 1]
            _advance_all(checker.arrays, starts[:10], ends[:10])
            t0 = time.process_time()
            _advance_all(checker.arrays, starts, ends)
            cost = (time.process_time() - t0) / len(starts) * 1e6
            missed = sum(
                bool(coal_checker.last_free(a, b, step=FINE)[2]) for a, b in zip(starts, ends, strict=True)
            )
            print(
                f"  {len(starts)} executed segments: {missed} where coal's {FINE} rad sweep finds a "
                "contact; "
                f"the advancement {cost:.2f} us a segment (CPU, in the kernel)"
            )
    U = robot.sample(20_000, rng=0)
    free = ~coal_checker.in_collision_batch(U)
    refused = checker.in_collision_batch(U[free])
    passed = int(np.count_nonzero(~checker.in_collision_batch(U[~free])))
    print(
        f"  uniform postures: {free.mean():.3f} free by coal; the backend refuses {refused.mean():.4f} of "
        "those "
        f"and passes {passed} that coal finds in collision"
    )
    print()


def coverages(name: str, samples: int, seeds: list[int], obstacles: str | None, truth: int) -> None:
    """Print each backend's Direction Sampling coverage of either backend's collision-free ground truth, and
    its discovered alpha volume, per seed and the median (the module's docstring)."""
    robot, coal_checker, checker = _checkers(name, obstacles)
    defaults = inspect.signature(evaluate_run).parameters
    cell, radius = defaults["cell"].default, defaults["alpha_radius"].default
    truths = {
        "coal": ground_truth_points(robot, truth, checker=coal_checker)[:, :3],
        "geometric": ground_truth_points(robot, truth, checker=checker)[:, :3],
    }
    print(
        f"{name}, collisions {checker.mode}, Direction Sampling, {samples} samples, seeds {seeds}; ground "
        f"truths of {truth} configurations: {', '.join(f'{k} keeps {len(v)}' for k, v in truths.items())}; "
        f"coverage at cell {cell} m, alpha volume at R = {radius} m"
    )
    rows: dict[str, list[list[float]]] = {}
    for label, chk in (("coal", coal_checker), ("geometric", checker)):
        for seed in seeds:
            _, Q, X, cut, loop_us = _ds_run(robot, chk, samples, seed, obstacles)
            still, since = _longest_still(Q)
            x = X[:, :3]
            row = [coverage(x, t, cell) for t in truths.values()] + [alpha_volume(x, radius).volume]
            rows.setdefault(label, []).append(row)
            print(
                f"  {label} backend, seed {seed}: coverage of the coal truth {row[0]:.4f}, of the geometric "
                f"truth {row[1]:.4f}; alpha volume {row[2]:.4f} m^3; {cut.mean():.3f} of the commands cut; "
                f"{loop_us:.1f} us a sample (CPU); the longest stretch standing still {still} samples (after "
                f"sample {since})"
            )
    medians = {label: np.median(np.array(r), axis=0) for label, r in rows.items()}
    for label, m in medians.items():
        print(
            f"  {label} backend, median: coverage of the coal truth {m[0]:.4f}, of the geometric truth "
            f"{m[1]:.4f}; alpha volume {m[2]:.4f} m^3"
        )
    g, c = medians["geometric"], medians["coal"]
    print(
        f"  geometric / coal: {g[0] / c[0]:.3f}x (both of the coal truth), {g[1] / c[0]:.3f}x (each of its "
        f"own truth), alpha volume {g[2] / c[2]:.3f}x"
    )
    _cut_depth(robot, coal_checker, checker, min(samples, 20_000), seeds[0], obstacles)
    print()


#: A saved posture within this of the one before in every joint [rad, m] counts as the robot standing still.
STILL = 1e-4


def _longest_still(Q: FloatArray) -> tuple[int, int]:
    """The longest stretch of consecutive samples whose postures Q (N, n) stand still, and where it starts."""
    still = np.concatenate([[False], np.abs(np.diff(Q, axis=0)).max(axis=1) <= STILL, [False]])
    edges = np.flatnonzero(np.diff(still.astype(np.int8)))
    if len(edges) == 0:
        return 0, 0
    starts, ends = edges[::2], edges[1::2]
    i = int(np.argmax(ends - starts))
    return int(ends[i] - starts[i]), int(starts[i])


def _cut_depth(
    robot: Robot,
    coal_checker: CoalBackend,
    checker: GeometricBackend,
    samples: int,
    seed: int,
    obstacles: Any,
) -> None:
    """Print how far along the geometric run's own commands either backend moves, where they cut them."""
    scene = checker.obstacles if checker.mode == "all" else None
    recorder = GeometricRecorder(robot, checker.mode, scene, checker.matrix)
    section = {"mode": checker.mode, "backend": "geometric", "obstacles": obstacles}
    options: dict[str, Any] = {"method": "ds", "samples": samples, "seed": seed, "eval_every": samples}
    config = RunConfig(robot={"spec": robot.name}, collisions=section, **options)
    explore(config, robot=robot, compiled=False, checker=recorder)
    geo = np.array(recorder.fractions)
    ref = np.array([coal_checker.last_free_unchecked(a, b)[1] for a, b, _ in recorder.segments])
    both = (geo < 1) & (ref < 1)
    print(
        f"  the geometric run's first {samples} commands (seed {seed}): cut by the geometric backend "
        f"{np.mean(geo < 1):.3f}, by coal {np.mean(ref < 1):.3f}, by the geometric backend alone "
        f"{np.mean((geo < 1) & (ref == 1)):.3f}; where both cut, the fraction moved: median "
        f"{np.median(geo[both]) if both.any() else np.nan:.5f} (geometric) against "
        f"{np.median(ref[both]) if both.any() else np.nan:.5f} (coal)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robots", default="coman,panda")
    parser.add_argument("--method", default="ds")
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=20_000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--backend", choices=("coal", "geometric"), default="coal")
    parser.add_argument("--seeds", default="0,1", help="--backend geometric: the runs' seeds")
    parser.add_argument("--segments", type=int, default=9000, help="--backend geometric: segments swept")
    parser.add_argument("--obstacles", help="--backend geometric: explore with collisions all in this scene")
    parser.add_argument(
        "--coverage",
        type=lambda v: int(float(v)),
        help="--backend geometric: measure the coverage of runs of this many samples instead",
    )
    parser.add_argument(
        "--truth", type=lambda v: int(float(v)), default=1_000_000, help="--coverage: ground truth samples"
    )
    args = parser.parse_args()
    warnings.simplefilter("ignore", DeprecationWarning)
    for name in [r.strip() for r in args.robots.split(",") if r.strip()]:
        if args.backend == "geometric":
            seeds = [int(s) for s in args.seeds.split(",")]
            if args.coverage:
                coverages(name, args.coverage, seeds, args.obstacles, args.truth)
            else:
                geometric(name, args.samples, seeds, args.segments, args.obstacles)
        else:
            bound(name, args.method, args.samples, args.rounds, args.seed)


if __name__ == "__main__":
    main()
