"""The run figures: PNGs written, non-empty, different for different runs; the learning curve skipped
(with a warning) when the run has no evaluations. Runs are test data: random walks through the real FK."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import matplotlib.image
import numpy as np
import pytest

from gbds import RunError, ShapeError, load_robot
from gbds.analysis.plots import plot_learning_curve, plot_run, plot_workspace
from gbds.runs.folder import RunFolder
from tests.conftest import DATA


def make_run(
    path: Path, robot_kwargs: dict[str, Any], n: int, seed: int, evaluations: bool = True
) -> RunFolder:
    """Test data: n samples of a random walk in joint space, and a made-up decaying learning curve."""
    robot = load_robot(**robot_kwargs)
    rng = np.random.default_rng(seed)
    Q = robot.clip(robot.home + np.cumsum(rng.normal(0.0, 0.02, (n, robot.n_joints)), axis=0))
    X = robot.fk_batch(Q)
    targets = robot.home_position + rng.normal(0.0, 0.1, (5, robot.n_task))
    run = RunFolder.create(
        path, {"robot": robot_kwargs, "method": "gb", "explorer": {"targets": targets.tolist()}}
    )
    samples: dict[str, np.ndarray] = {
        "q": Q,
        "x": X,
        "x_star": X,
        "weight": np.ones(n),
        "event": np.zeros(n, np.uint8),
    }
    run.commit({c: v.astype(np.float32) if c != "event" else v for c, v in samples.items()}, None)
    if evaluations:
        decay = rng.uniform(0.3, 0.6)
        run.update_metrics(
            evaluations=[
                {
                    "samples": s,
                    "mean_error_m": 0.3 * (1 + s) ** -decay,
                    "median_error_m": 0.2 * (1 + s) ** -decay,
                    "max_error_m": 0.5 * (1 + s) ** -decay,
                    "other.mean_error_m": 0.4 * (1 + s) ** -decay,
                }
                for s in range(0, n + 1, n // 5)
            ]
        )
    return run


def image(path: Path) -> np.ndarray:
    return np.asarray(matplotlib.image.imread(path))


def test_figures_written_and_differ_between_runs(tmp_path: Path) -> None:
    a = make_run(tmp_path / "a", {"spec": "coman"}, 4000, seed=1)
    b = make_run(tmp_path / "b", {"spec": "coman"}, 4000, seed=2)
    written_a = plot_run(a.path)
    written_b = plot_run(b.path, tmp_path / "figures")
    assert (
        [p.name for p in written_a] == [p.name for p in written_b] == ["learning_curve.png", "workspace.png"]
    )
    assert all(p.parent == a.path / "plots" for p in written_a)
    assert all(p.parent == tmp_path / "figures" for p in written_b)
    for pa, pb in zip(written_a, written_b, strict=True):
        ia, ib = image(pa), image(pb)
        assert pa.stat().st_size > 10_000 and ia.std() > 0.01  # something is drawn
        assert ia.shape == ib.shape and np.abs(ia - ib).max() > 0.5


def test_no_evaluations_skips_the_learning_curve(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    run = make_run(tmp_path / "run", {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}, 500, 0, False)
    with caplog.at_level(logging.WARNING, logger="gbds.analysis.plots"):
        written = plot_run(run.path)
    assert [p.name for p in written] == ["workspace.png"]
    assert "learning curve skipped" in caplog.text


def test_workspace_ground_truth_and_axes(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 0.2, (1000, 3))
    plain = image(plot_workspace(x, tmp_path / "plain.png"))
    truth = image(plot_workspace(x, tmp_path / "truth.png", ground_truth=rng.uniform(-1, 1, (3000, 3))))
    assert np.abs(plain - truth).max() > 0.5
    assert plot_workspace(x[:, :1], tmp_path / "one.png", task_axes="z").is_file()  # z against the sample
    with pytest.raises(ShapeError):
        plot_workspace(x, tmp_path / "bad.png", task_axes="xy")
    with pytest.raises(RunError):
        plot_run(tmp_path / "not-a-run")


def test_learning_curve_with_angle_errors_has_a_second_panel(tmp_path: Path) -> None:
    entries = [
        {"samples": s, "mean_error_m": 0.1 / (1 + s), "median_error_m": 0.08 / (1 + s), "max_error_m": 0.3}
        for s in (0, 1000, 2000, 4000)
    ]
    position = image(plot_learning_curve(entries, tmp_path / "position.png", dpi=50))
    angles = [
        {
            **e,
            "mean_angle_error_deg": 10.0 / (1 + i),
            "median_angle_error_deg": 8.0 / (1 + i),
            "max_angle_error_deg": 30.0 / (1 + i),
            "other.mean_angle_error_deg": 12.0 / (1 + i),
        }
        for i, e in enumerate(entries)
    ]
    both = image(plot_learning_curve(angles, tmp_path / "pose.png", dpi=50))
    assert position.shape[:2] == (round(4.5 * 50), 7 * 50)
    assert both.shape[:2] == (round(7.5 * 50), 7 * 50)
    # the upper panel draws the same position curve; the lower one is not empty
    lower = both[both.shape[0] // 2 + 20 : -40, 60:-20]
    assert lower.std() > 0.01
