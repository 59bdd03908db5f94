"""What a saved run achieved: reaching errors at a checkpoint (and, where measured, workspace volumes)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gbds.analysis.alpha_shape import alpha_volume
from gbds.analysis.errors import evaluate_model
from gbds.analysis.ground_truth import ground_truth_points
from gbds.exceptions import RunError
from gbds.robot.model import Robot
from gbds.runs.collisions import run_checker
from gbds.runs.config import RunConfig, eval_target_names
from gbds.runs.copies import load_run_robot, load_run_targets
from gbds.runs.evaluation import reaching_errors_and_angles
from gbds.runs.folder import RunFolder
from gbds.runs.run import learner_at, open_run
from gbds.voxels import (
    coverage,
    coverage_curve,
    key_coverage,
    occupied,
    samples_to_coverage,
    voxel_volume,
)

__all__ = ["analyse_run", "evaluate_run", "learner_at"]


def _default_set(config: RunConfig, run: RunFolder, robot: Robot) -> str:
    """The run's first evaluation set (what its learning curve measured); refused when it has none."""
    names, note = eval_target_names(config, robot)
    if not names:
        raise RunError(f"{run.path}: the run has no evaluation set ({note}); give the targets to evaluate on")
    return names[0]


def evaluate_run(
    run_dir: str | Path,
    targets: str | None = None,
    at: int | None = None,
    alpha_radius: float = 0.05,
    cell: float = 0.1,
    truth_samples: int = 1_000_000,
    workspace: bool = True,
) -> dict[str, Any]:
    """What a run's learner reaches (noise off) and, for k = 3 or a pose, what the run discovered of the
    workspace (of positions).

    The run folder is verified first (:meth:`~gbds.runs.folder.RunFolder.verify`: a foreign or corrupt
    file is named); the robot and the run's target files are read from its copies
    (:mod:`gbds.runs.copies`), so a moved folder, or one whose original URDF is gone, evaluates the same.

    The workspace measures are the discovered alpha volume, the occupied voxel volume and the coverage:
    the fraction of the ground truth's occupied voxels that the run visited (the ground truth:
    :func:`~gbds.analysis.ground_truth.ground_truth_points`, cached).

    Args:
        run_dir: the run folder.
        targets: the target set x* (default: the run's first evaluation set; a file the run was made
            with is read from its copy).
        at: the checkpoint, in samples (None: the last one).
        alpha_radius: the alpha radius R [m] of the discovered volume.
        cell: the voxel edge [m] of the voxel volume and the coverage.
        truth_samples: motor-babbling samples of the ground truth.
        workspace: whether to measure the workspace (skipped for k < 3 without orientation).

    Returns:
        The summary of the reaching errors [m] (and, with orientation, the angle errors [deg]:
        :meth:`~gbds.analysis.errors.Evaluation.summary`) with
        ``run_dir``, ``n_prototypes``, ``per_target`` and, when measured, ``alpha_volume_m3``,
        ``alpha_radius_m``, ``voxel_volume_m3``, ``cell_m``, ``coverage`` and ``truth_samples``; for a run
        with collision checks, ``collisions`` (the mode) and ``colliding_answers`` (the fraction of the
        answers g(x*) on the targets that collide), and the coverage is of the collision-free truth.
    """
    config, run = open_run(run_dir)
    run.verify()
    robot = load_run_robot(run)
    learner = learner_at(run, at)
    name = targets or _default_set(config, run, robot)
    X = load_run_targets(run, name, robot)
    n = at if at is not None else run.checkpoints[-1]
    evaluation = evaluate_model(robot, learner, X, name=name, samples=n)
    report = evaluation.summary()
    report["run_dir"] = str(run.path)
    report["n_prototypes"] = getattr(learner, "n_prototypes", None)
    checker = run_checker(run, robot)
    if checker is not None:  # the answers q = g(x*), as reached (clipped), that collide
        report["collisions"] = checker.mode
        report["colliding_answers"] = float(
            checker.in_collision_batch(robot.clip(learner.predict_batch(X))).mean()
        )
    if workspace and len(robot.task_space.position_index) == 3:
        # the workspace is that of the position part (a pose's too), x's first three coordinates
        x = run.samples(stop=n)["x"].astype(np.float64)[:, :3]
        truth = ground_truth_points(robot, truth_samples, checker=checker)[:, :3]
        report["alpha_volume_m3"] = alpha_volume(x, alpha_radius).volume
        report["alpha_radius_m"] = alpha_radius
        report["voxel_volume_m3"] = voxel_volume(x, cell)
        report["cell_m"] = cell
        report["coverage"] = coverage(x, truth, cell)
        report["truth_samples"] = truth_samples
    report["per_target"] = evaluation.per_target()
    return report


def analyse_run(run_dir: str | Path, budgets: Sequence[int], measure: dict[str, Any]) -> dict[str, Any]:
    """What a run reached at each budget, for a sweep's analysis.

    Args:
        run_dir: the run folder.
        budgets: the sample counts to analyse.
        measure: what to measure: ``eval_sets`` (target set names: reaching errors of the learner kept
            at that budget), ``truth_keys`` (a ``.npy`` of the ground truth's voxel keys: coverage and
            voxel volume at voxel edge ``cell`` [m]) and ``radii`` (alpha radii R [m] of the alpha
            volumes, measured only with ``truth_keys``), ``curve_budgets`` (sample counts of the
            coverage curve, with ``truth_keys``: from the saved positions) and ``coverage_levels``
            (coverage levels in (0, 1], with ``truth_keys``: the samples each took).

    Returns:
        ``evaluations`` (the run's own learning curve), ``budgets``: by budget (as a string),
        ``SET.mean_error_m`` [m] (and ``SET.mean_angle_error_deg`` [deg] with orientation), ``coverage``,
        ``voxel_volume_m3`` [m^3] and ``alpha_volume_m3@R`` [m^3]; with ``curve_budgets``,
        ``coverage_curve``: ``budgets`` and their ``coverage``; with
        ``coverage_levels``, ``samples_to_coverage``: by level (as a string), the samples (None: not
        reached by the run's end).
    """
    _, run = open_run(run_dir)
    robot = load_run_robot(run)
    x_all = run.samples()["x"].astype(np.float64)
    truth_keys = np.load(measure["truth_keys"]) if measure.get("truth_keys") else None
    out: dict[str, Any] = {"evaluations": run.evaluations, "budgets": {}}
    if truth_keys is not None and measure.get("curve_budgets"):
        b = [int(n) for n in measure["curve_budgets"] if n <= len(x_all)]
        curve = coverage_curve(x_all, truth_keys, float(measure["cell"]), b)
        out["coverage_curve"] = {"budgets": b, "coverage": curve.tolist()}
    if truth_keys is not None and measure.get("coverage_levels"):
        levels = [float(v) for v in measure["coverage_levels"]]
        needed = samples_to_coverage(x_all, truth_keys, float(measure["cell"]), levels)
        out["samples_to_coverage"] = {str(v): n for v, n in zip(levels, needed, strict=True)}
    for n in budgets:
        entry: dict[str, Any] = {}
        if n in run.checkpoints and measure.get("eval_sets"):
            learner = learner_at(run, n)
            for name in measure["eval_sets"]:
                X = load_run_targets(run, name, robot)
                errors, angles = reaching_errors_and_angles(robot, learner, X)
                entry[f"{name}.mean_error_m"] = float(errors.mean())
                if angles is not None:
                    entry[f"{name}.mean_angle_error_deg"] = float(np.degrees(angles).mean())
        if truth_keys is not None:
            x = x_all[:n]
            cell = float(measure["cell"])
            visited = occupied(x, cell)
            entry["coverage"] = key_coverage(visited, truth_keys)
            entry["voxel_volume_m3"] = float(visited.size * cell**3)
            for r in measure.get("radii", ()):
                entry[f"alpha_volume_m3@{r}"] = alpha_volume(x, float(r), workers=1).volume
        out["budgets"][str(n)] = entry
    return out
