"""What a saved run achieved: reaching errors at a checkpoint (and, where measured, workspace volumes)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gbds._state import part
from gbds.analysis.alpha_shape import alpha_volume, motor_babbling
from gbds.analysis.errors import evaluate_model, reaching_errors
from gbds.exploration.targets import load_targets
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.runs.folder import RunFolder
from gbds.runs.loop import robot_from_config, start_run
from gbds.voxels import coverage, key_coverage, occupied, voxel_volume

__all__ = ["analyse_run", "evaluate_run", "learner_at"]


def learner_at(run: RunFolder, n: int | None = None) -> LocalLinearMap:
    """The run's local linear map as checkpointed after ``n`` samples (default: the last checkpoint)."""
    state = run.checkpoint(n)
    return LocalLinearMap.from_state(part(state, "learner."))


def evaluate_run(
    run_dir: str | Path,
    targets: str | None = None,
    at: int | None = None,
    radius: float = 0.05,
    voxel: float = 0.1,
    truth_samples: int = 1_000_000,
    workspace: bool = True,
) -> dict[str, Any]:
    """Reaching errors (noise off) of the run's learner after ``at`` samples (default: the last checkpoint);
    with ``workspace``, the discovered alpha volume (radius R [m]), voxel volume and coverage: the fraction
    of the ground truth's occupied voxels (``voxel`` [m], ``truth_samples`` of motor babbling) visited."""
    config, run = start_run(run_dir)
    robot = robot_from_config(config)
    learner = learner_at(run, at)
    name = targets or config.eval_targets[0]
    X = load_targets(name, robot.home_position, robot.n_task)
    n = at if at is not None else run.checkpoints[-1]
    evaluation = evaluate_model(robot, learner, X, name=name, samples=n)
    report = evaluation.summary()
    report["run_dir"] = str(run.path)
    report["n_prototypes"] = learner.n_prototypes
    if workspace and robot.n_task == 3:
        x = run.samples(stop=n)["x"].astype(np.float64)
        truth = motor_babbling(robot, truth_samples, rng=12345)
        report["alpha_volume_m3"] = alpha_volume(x, radius).volume
        report["radius_m"] = radius
        report["voxel_volume_m3"] = voxel_volume(x, voxel)
        report["voxel_m"] = voxel
        report["coverage"] = coverage(x, truth, voxel)
        report["truth_samples"] = truth_samples
    report["per_target"] = evaluation.per_target()
    return report


def analyse_run(run_dir: str | Path, budgets: Sequence[int], measure: dict[str, Any]) -> dict[str, Any]:
    """What a run reached at each budget: reaching errors on ``measure["eval_sets"]`` (from the learner
    kept at that budget), and with ``measure["truth_keys"]``, alpha volumes at ``measure["radii"]``,
    voxel volume and coverage of the ground truth's voxels (``measure["voxel"]``)."""
    config, run = start_run(run_dir)
    robot = robot_from_config(config)
    x_all = run.samples()["x"].astype(np.float64)
    truth_keys = np.load(measure["truth_keys"]) if measure.get("truth_keys") else None
    out: dict[str, Any] = {"evaluations": run.metrics().get("evaluations", []), "budgets": {}}
    for n in budgets:
        entry: dict[str, Any] = {}
        if n in run.checkpoints and measure.get("eval_sets"):
            learner = learner_at(run, n)
            for name in measure["eval_sets"]:
                X = load_targets(name, robot.home_position, robot.n_task)
                entry[f"{name}.mean_error_m"] = float(reaching_errors(robot, learner, X).mean())
        if truth_keys is not None:
            x = x_all[:n]
            voxel = float(measure["voxel"])
            visited = occupied(x, voxel)
            entry["coverage"] = key_coverage(visited, truth_keys)
            entry["voxel_volume_m3"] = float(visited.size * voxel**3)
            for r in measure.get("radii", ()):
                entry[f"alpha_volume_m3@{r}"] = alpha_volume(x, float(r), workers=1).volume
        out["budgets"][str(n)] = entry
    return out
