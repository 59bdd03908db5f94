"""What a saved run achieved: reaching errors at a checkpoint (and, where measured, workspace volumes)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gbds.evaluate import evaluate_model
from gbds.learner import LocalLinearMap
from gbds.run import robot_from_config, start_run
from gbds.targets import load_targets
from gbds.voxels import coverage, voxel_volume
from gbds.workspace import alpha_volume, motor_babbling

__all__ = ["evaluate_run"]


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
    state = run.checkpoint(at)
    learner = LocalLinearMap.from_state({k[8:]: v for k, v in state.items() if k.startswith("learner.")})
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
