"""The reproduction of the paper's experiments: the ground truth, one sweep of runs, tables and figures.

Volumes are reported two ways side by side (docs/results.md says why): the paper's estimator, the alpha
volume at R (the paper's R = 0.01 m and a radius that suits the sample density), each as a percentage of
the ground truth's alpha volume at the same R; and a density-robust coverage, the fraction of the
ground truth's occupied voxels (10 cm) that the run visited.
"""

from __future__ import annotations

import itertools
import json
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from gbds._io import atomic_write_json, atomic_write_npy
from gbds.analysis.alpha_shape import alpha_volume, hull_volume
from gbds.analysis.ground_truth import TRUTH_SEED, ground_truth_points
from gbds.exceptions import InvalidInput
from gbds.experiments.exploration import exploration_jobs, write_exploration
from gbds.experiments.paper import TABLE3_WEIGHTS
from gbds.experiments.protocol import DEFAULT_OUT, EXPERIMENTS, ExperimentProtocol
from gbds.experiments.sweep import Job, JobResult, run_sweep
from gbds.experiments.tables import write_results
from gbds.exploration.targets import TABLE2_SETS
from gbds.robot.spec import load_robot_spec
from gbds.runs.config import RunConfig
from gbds.voxels import occupied, voxel_volume

__all__ = ["ground_truth", "reproduce"]


def ground_truth(
    out: Path,
    robot_spec: dict[str, Any],
    n: int,
    radii: Sequence[float],
    cell: float,
    seed: int = TRUTH_SEED,
) -> dict[str, Any]:
    """The ground truth's volumes, computed once per key and kept in ``out``.

    Beside ``ground_truth.json`` it writes ``ground_truth_keys.npy`` (the occupied voxel keys, for the
    runs' coverage) and ``ground_truth_points.npy`` (a thinned float32 copy for the figures). The points
    come from :func:`~gbds.analysis.ground_truth.ground_truth_points` (cached).

    Args:
        out: the folder to write to (created).
        robot_spec: the robot, as a run config's ``robot`` entry.
        n: motor-babbling samples.
        radii: the alpha radii R [m].
        cell: the voxel edge [m].
        seed: the seed of the draw.

    Returns:
        ``key``, ``n_points``, ``alpha_volume_m3`` (by R), ``voxel_volume_m3``, ``hull_volume_m3`` [m^3]
        and ``seconds``.
    """
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "ground_truth.json"
    key = {"robot": robot_spec, "n": n, "radii": list(radii), "cell": cell, "seed": seed}
    if summary_path.exists():
        stored = json.loads(summary_path.read_text())
        if stored.get("key") == key and (out / "ground_truth_keys.npy").exists():
            return dict(stored)
    robot = load_robot_spec(robot_spec)
    t0 = time.perf_counter()
    points = ground_truth_points(robot, n, seed=seed)
    alpha = {}
    for r in radii:
        alpha[str(r)] = alpha_volume(points, r).volume
    summary = {
        "key": key,
        "n_points": n,
        "alpha_volume_m3": alpha,
        "voxel_volume_m3": voxel_volume(points, cell),
        "hull_volume_m3": hull_volume(points),
        "seconds": time.perf_counter() - t0,
    }
    atomic_write_npy(out / "ground_truth_keys.npy", occupied(points, cell))
    # a thinned copy for the figures
    atomic_write_npy(out / "ground_truth_points.npy", points[:: max(1, n // 200_000)].astype(np.float32))
    atomic_write_json(summary_path, summary)
    return summary


def _gb_jobs(p: ExperimentProtocol, runs_dir: Path, seed0: int) -> list[Job]:
    """Goal Babbling's runs (Fig. 2a, Table 1's last row)."""
    jobs = []
    for s in range(p.runs):
        cfg = RunConfig(
            method="gb",
            samples=p.gb_samples,
            seed=seed0 + s,
            eval_every=p.gb_eval_every,
            checkpoint_every=p.gb_samples,
        )
        jobs.append(Job(f"gb-seed{s}", cfg.to_json(), str(runs_dir / f"gb-seed{s}")))
    return jobs


def _ds_jobs(
    methods: Sequence[str], p: ExperimentProtocol, runs_dir: Path, volume: dict[str, Any], seed0: int
) -> list[Job]:
    """Direction Sampling's runs at Tables 1 and 2's budgets, random and/or active."""
    jobs = []
    for method, s in itertools.product(methods, range(p.runs)):
        cfg = RunConfig(
            method=method,
            samples=max(p.ds_budgets),
            seed=seed0 + s,
            eval_every=min(p.ds_budgets),
            keep=list(p.ds_budgets),
            eval_targets=["grid45", *TABLE2_SETS],
            checkpoint_every=min(p.ds_budgets),
        )
        measure = {**volume, "eval_sets": ["grid45", *TABLE2_SETS]}
        name = f"{method}-seed{s}"
        jobs.append(Job(name, cfg.to_json(), str(runs_dir / name), p.ds_budgets, measure))
    return jobs


def _table3_jobs(p: ExperimentProtocol, runs_dir: Path, volume: dict[str, Any], seed0: int) -> list[Job]:
    """Table 3's runs: one row of noise weights each."""
    jobs = []
    for w, weights in enumerate(TABLE3_WEIGHTS):
        for s in range(p.runs):
            cfg = RunConfig(
                method="ds",
                samples=p.table3_samples,
                seed=seed0 + s,
                noise_weights=list(weights),
                eval_every=p.table3_samples,
                checkpoint_every=p.table3_samples,
            )
            name = f"ds-w{w}-seed{s}"
            jobs.append(Job(name, cfg.to_json(), str(runs_dir / name), (p.table3_samples,), volume))
    return jobs


def _jobs(
    what: Sequence[str], p: ExperimentProtocol, runs_dir: Path, truth_keys: Path, seed0: int
) -> list[Job]:
    """Every run the experiments ``what`` need, each once."""
    jobs: list[Job] = []
    volume = {"truth_keys": str(truth_keys), "radii": list(p.radii), "cell": p.cell}
    if "fig2a" in what or "table1" in what:
        jobs += _gb_jobs(p, runs_dir, seed0)
    if {"table1", "table2", "active"} & set(what):
        jobs += _ds_jobs(["ds", "active"] if "active" in what else ["ds"], p, runs_dir, volume, seed0)
    if "table3" in what:
        jobs += _table3_jobs(p, runs_dir, volume, seed0)
    return jobs


def _exploration(
    out: Path, p: ExperimentProtocol, executor: Executor | None, seed: int, log: Callable[[str], None]
) -> dict[str, Any]:
    """The ``exploration`` experiment on ``p.robot``: its ground truth and runs in
    ``runs/exploration-ROBOT``."""
    t0 = time.perf_counter()
    runs_dir = out / "runs" / f"exploration-{Path(p.robot).stem}"
    log(f"ground truth of {p.robot}: motor babbling, {p.truth_samples} samples ...")
    ground_truth(runs_dir, {"spec": p.robot}, p.truth_samples, (), p.cell)
    jobs = exploration_jobs(p, runs_dir, runs_dir / "ground_truth_keys.npy", seed)
    log(f"{len(jobs)} runs ...")
    results = run_sweep(
        jobs,
        executor,
        on_result=lambda r: log(f"  {r.job.name}: {'done' if r.ok else 'FAILED ' + str(r.error)}"),
    )
    summary = write_exploration(out, p, {r.job.name: r for r in results}, time.perf_counter() - t0)
    return {**summary, "partial": bool(summary["failed"]), "seconds": time.perf_counter() - t0}


def reproduce(
    what: Sequence[str],
    out: str | Path = DEFAULT_OUT,
    protocol: ExperimentProtocol | None = None,
    executor: Executor | None = None,
    seed: int = 0,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run the paper's experiments and write their tables and figures.

    Finished runs and analyses in ``out/runs`` are reused (see :mod:`gbds.experiments.sweep`). When a run
    fails, the tables of the others go to ``results.partial.md`` / ``*.partial.json`` (and
    ``*.partial.png``) beside the complete ones, which are left as they are.

    Args:
        what: names of :data:`~gbds.experiments.protocol.EXPERIMENTS`, or "all".
        out: the folder of ``results.md``, ``results.json``, the figures and ``runs/`` (default
            :data:`~gbds.experiments.protocol.DEFAULT_OUT`, ``./gbds-results``).
        protocol: budgets and sizes (default: the paper's, :class:`ExperimentProtocol`).
        executor: where the runs go (default: local processes).
        seed: the seed of the first run of each row (run i: seed + i).
        log: progress messages go here.

    Returns:
        The JSON summary (also in ``results.json``) with ``failed`` (one line per failed run),
        ``partial`` (whether any failed), ``results`` (the Markdown file written) and ``seconds``.
    """
    what = [w for w in EXPERIMENTS if w != "exploration"] if "all" in what else list(what)
    bad = [w for w in what if w not in EXPERIMENTS]
    if bad:
        raise InvalidInput(f"unknown experiments {bad}; valid: {', '.join(EXPERIMENTS)}, all")
    p = protocol or ExperimentProtocol()
    out = Path(out)
    if "exploration" in what:
        explored = _exploration(out, p, executor, seed, log)
        what = [w for w in what if w != "exploration"]
        if not what:
            return explored
    runs_dir = out / "runs"
    t0 = time.perf_counter()
    truth = None
    if {"table1", "table2", "table3", "active"} & set(what):
        log(f"ground truth: motor babbling, {p.truth_samples} samples ...")
        truth = ground_truth(runs_dir, {"spec": "coman"}, p.truth_samples, p.radii, p.cell)
    jobs = _jobs(what, p, runs_dir, runs_dir / "ground_truth_keys.npy", seed)

    def report(r: JobResult) -> None:
        log(f"  {r.job.name}: {'done' if r.ok else 'FAILED ' + str(r.error)}")

    log(f"{len(jobs)} runs ...")
    results = run_sweep(jobs, executor, on_result=report)
    by_name = {r.job.name: r for r in results}
    failed = [r for r in results if not r.ok]
    seconds = time.perf_counter() - t0
    summary = write_results(out, what, p, truth, by_name, seconds, partial=bool(failed))
    summary["failed"] = [f"{r.job.name}: {r.error}" for r in failed]
    summary["seconds"] = seconds
    if failed:
        log(
            f"{len(failed)} of {len(jobs)} runs failed: the tables of the others are in "
            f"{summary['results']}; complete results already in {out} are left as they were"
        )
    return summary
