"""The paper's experiments: Fig. 2a (Goal Babbling's learning curve), Table 1 (discovered workspace and
grid45 error of Direction Sampling by budget), Table 2 (the five test grids by budget), Table 3 (noise
weights against discovered workspace).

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gbds._io import atomic_write_json, atomic_write_npy
from gbds.analysis.alpha_shape import alpha_volume, hull_volume, motor_babbling
from gbds.exceptions import InvalidInput
from gbds.experiments.paper import TABLE3_WEIGHTS
from gbds.experiments.sweep import Job, JobResult, run_sweep
from gbds.exploration.targets import TABLE2_SETS
from gbds.robot.spec import load_robot_spec
from gbds.runs.loop import RunConfig
from gbds.voxels import occupied, voxel_volume

__all__ = ["EXPERIMENTS", "Protocol", "ground_truth", "reproduce"]


EXPERIMENTS = ("fig2a", "table1", "table2", "table3", "active")


@dataclass(frozen=True)
class Protocol:
    """Budgets and sizes of one reproduction (the full one, or ``quick``)."""

    runs: int = 5
    gb_samples: int = 20_000
    gb_eval_every: int = 400
    ds_budgets: tuple[int, ...] = (10_000, 50_000, 60_000, 100_000, 1_000_000)
    table3_samples: int = 60_000
    truth_samples: int = 3_000_000
    radii: tuple[float, ...] = (0.01, 0.05)
    voxel: float = 0.1

    @classmethod
    def quick(cls, runs: int = 2) -> Protocol:
        return cls(
            runs=runs,
            gb_samples=5_000,
            gb_eval_every=250,
            ds_budgets=(10_000, 30_000, 60_000),
            table3_samples=20_000,
            truth_samples=300_000,
            radii=(0.01, 0.05),
        )


# -- ground truth ------------------------------------------------------------------------------------------
def ground_truth(
    out: Path, robot_spec: dict[str, Any], n: int, radii: Sequence[float], voxel: float, seed: int = 12345
) -> dict[str, Any]:
    """Motor babbling ground truth: alpha volumes at ``radii``, voxel and hull volumes; cached in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "ground_truth.json"
    key = {"robot": robot_spec, "n": n, "radii": list(radii), "voxel": voxel, "seed": seed}
    if summary_path.exists():
        stored = json.loads(summary_path.read_text())
        if stored.get("key") == key and (out / "ground_truth_keys.npy").exists():
            return dict(stored)
    robot = load_robot_spec(robot_spec)
    t0 = time.perf_counter()
    points = motor_babbling(robot, n, rng=seed)
    alpha = {}
    for r in radii:
        alpha[str(r)] = alpha_volume(points, r).volume
    summary = {
        "key": key,
        "n_points": n,
        "alpha_volume_m3": alpha,
        "voxel_volume_m3": voxel_volume(points, voxel),
        "hull_volume_m3": hull_volume(points),
        "seconds": time.perf_counter() - t0,
    }
    atomic_write_npy(out / "ground_truth_keys.npy", occupied(points, voxel))
    # a thinned copy for the figures
    atomic_write_npy(out / "ground_truth_points.npy", points[:: max(1, n // 200_000)].astype(np.float32))
    atomic_write_json(summary_path, summary)
    return summary


# -- the reproduction --------------------------------------------------------------------------------------
def _jobs(what: Sequence[str], p: Protocol, runs_dir: Path, truth_keys: Path, seed0: int) -> list[Job]:
    jobs: list[Job] = []
    measure_volume = {"truth_keys": str(truth_keys), "radii": list(p.radii), "voxel": p.voxel}
    if "fig2a" in what or "table1" in what:
        for s in range(p.runs):
            cfg = RunConfig(
                method="gb",
                samples=p.gb_samples,
                seed=seed0 + s,
                eval_every=p.gb_eval_every,
                checkpoint_every=p.gb_samples,
            )
            jobs.append(Job(f"gb-seed{s}", cfg.to_json(), str(runs_dir / f"gb-seed{s}")))
    if {"table1", "table2", "active"} & set(what):
        top = max(p.ds_budgets)
        methods = ["ds", "active"] if "active" in what else ["ds"]
        for method, s in itertools.product(methods, range(p.runs)):
            cfg = RunConfig(
                method=method,
                samples=top,
                seed=seed0 + s,
                eval_every=min(p.ds_budgets),
                keep=list(p.ds_budgets),
                eval_targets=["grid45", *TABLE2_SETS],
                checkpoint_every=min(p.ds_budgets),
            )
            measure = {**measure_volume, "eval_sets": ["grid45", *TABLE2_SETS]}
            name = f"{method}-seed{s}"
            jobs.append(Job(name, cfg.to_json(), str(runs_dir / name), p.ds_budgets, measure))
    if "table3" in what:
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
                jobs.append(
                    Job(name, cfg.to_json(), str(runs_dir / name), (p.table3_samples,), measure_volume)
                )
    return jobs


def reproduce(
    what: Sequence[str],
    out: str | Path = "docs/results",
    protocol: Protocol | None = None,
    executor: Any = None,
    seed: int = 0,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run the experiments ``what`` (names of :data:`EXPERIMENTS`); write tables and figures to ``out``."""
    what = list(EXPERIMENTS) if "all" in what else list(what)
    bad = [w for w in what if w not in EXPERIMENTS]
    if bad:
        raise InvalidInput(f"unknown experiments {bad}; valid: {', '.join(EXPERIMENTS)}, all")
    p = protocol or Protocol()
    out = Path(out)
    runs_dir = out / "runs"
    t0 = time.perf_counter()
    truth = None
    if {"table1", "table2", "table3", "active"} & set(what):
        log(f"ground truth: motor babbling, {p.truth_samples} samples ...")
        truth = ground_truth(runs_dir, {"spec": "coman"}, p.truth_samples, p.radii, p.voxel)
    jobs = _jobs(what, p, runs_dir, runs_dir / "ground_truth_keys.npy", seed)

    def report(r: JobResult) -> None:
        log(f"  {r.job.name}: {'done' if r.ok else 'FAILED ' + str(r.error)}")

    log(f"{len(jobs)} runs ...")
    results = run_sweep(jobs, executor, on_result=report)
    by_name = {r.job.name: r for r in results}
    failed = [r for r in results if not r.ok]
    seconds = time.perf_counter() - t0
    from gbds.experiments.tables import write_results

    summary = write_results(out, what, p, truth, by_name, seconds)
    summary["failed"] = [f"{r.job.name}: {r.error}" for r in failed]
    summary["seconds"] = seconds
    return summary
