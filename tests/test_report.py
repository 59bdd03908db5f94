"""What a saved run reached: the angle errors of a pose run beside its position errors, in the learning
curve, the library's report and ``gbds evaluate --json``; a position run's records without them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gbds import RunConfig, explore, load_robot
from gbds.analysis.errors import evaluate_model
from gbds.analysis.report import evaluate_run, learner_at
from gbds.runs.evaluation import error_summary
from gbds.runs.folder import RunFolder

ANGLE_KEYS = ("mean_angle_error_deg", "median_angle_error_deg", "max_angle_error_deg")


@pytest.fixture(scope="module")
def pose_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("pose") / "run"
    config = RunConfig(
        robot={"spec": "panda", "task_axes": "pose"},
        method="gb",
        targets="poses81",
        samples=600,
        eval_every=300,
        seed=1,
    )
    explore(config, out, compiled=False)  # the learning curve is the loop's either way; no kernels compiled
    return out


def test_error_summary_adds_angles_in_degrees() -> None:
    e = np.array([0.01, 0.02, 0.04])
    assert list(error_summary(e, None)) == ["mean_error_m", "median_error_m", "max_error_m"]
    s = error_summary(e, np.radians([1.0, 2.0, 6.0]), "set.")
    assert s["set.mean_angle_error_deg"] == pytest.approx(3.0)
    assert s["set.median_angle_error_deg"] == pytest.approx(2.0)
    assert s["set.max_angle_error_deg"] == pytest.approx(6.0)
    assert s["set.max_error_m"] == 0.04


def test_the_learning_curve_of_a_pose_run_holds_angle_errors(pose_run: Path) -> None:
    curve = RunFolder.open(pose_run).evaluations
    assert [e["samples"] for e in curve] == [300, 600]
    for entry in curve:
        assert all(0.0 < entry[k] < 180.0 for k in ANGLE_KEYS)
        assert entry["median_angle_error_deg"] <= entry["max_angle_error_deg"]
        assert 0.0 < entry["mean_error_m"] < 1.0


def test_evaluate_reports_angle_errors_beside_position_errors(pose_run: Path) -> None:
    report = evaluate_run(pose_run, truth_samples=20_000)
    robot = load_robot("panda", task_axes="pose")
    run = RunFolder.open(pose_run)
    X = np.array([row["target"] for row in report["per_target"]])
    evaluation = evaluate_model(robot, learner_at(run), X)
    assert evaluation.angles is not None
    assert report["mean_angle_error_deg"] == pytest.approx(np.degrees(evaluation.angles).mean(), rel=1e-12)
    assert report["max_angle_error_deg"] == pytest.approx(np.degrees(evaluation.angles).max(), rel=1e-12)
    # the position errors are of the position part only [m]
    learner = learner_at(run)
    reached = robot.fk_batch(robot.clip(learner.predict_batch(X)))
    assert report["mean_error_m"] == pytest.approx(np.linalg.norm(reached[:, :3] - X[:, :3], axis=1).mean())
    assert all("angle_error_deg" in row for row in report["per_target"])
    assert report["mean_angle_error_deg"] == run.evaluations[-1]["mean_angle_error_deg"]
    # the workspace of a pose run is that of its positions
    assert 0.0 < report["coverage"] < 1.0 and report["voxel_volume_m3"] > 0.0

    res = subprocess.run(
        [sys.executable, "-m", "gbds.cli", "evaluate", str(pose_run), "--json", "--no-workspace"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    cli = json.loads(res.stdout)
    for key in ("mean_error_m", "median_error_m", "max_error_m", *ANGLE_KEYS):
        assert cli[key] == report[key]
    text = subprocess.run(
        [sys.executable, "-m", "gbds.cli", "evaluate", str(pose_run), "--no-workspace"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert text.returncode == 0, text.stderr
    assert "poses81 (81 targets) after 600 samples" in text.stdout and "orientation: mean" in text.stdout


def test_a_position_run_records_no_angle_errors(tmp_path: Path) -> None:
    config = RunConfig(robot={"spec": "panda"}, method="gb", targets="cube27", samples=300, eval_every=300)
    explore(config, tmp_path / "run", compiled=False)
    entry = RunFolder.open(tmp_path / "run").evaluations[-1]
    assert not any("angle" in k for k in entry)
    report = evaluate_run(tmp_path / "run", workspace=False)
    assert not any("angle" in k for k in report) and "angle_error_deg" not in report["per_target"][0]
