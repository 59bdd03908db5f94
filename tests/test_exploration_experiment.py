"""The exploration experiment: samples to each coverage level, coverage curves, errors, on a tiny
protocol; explorer specs with fields."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import matplotlib.image as mpimg
import pytest

from gbds.experiments.exploration import curve_budgets, explorer_label, parse_explorer
from gbds.experiments.protocol import ExperimentProtocol
from gbds.experiments.reproduction import reproduce

TINY = ExperimentProtocol(
    runs=2,
    truth_samples=20_000,
    cell=0.2,
    explorers=("ds", "progress:max_goals=8"),
    exploration_samples=2000,
    random_samples=3000,
    curve_points=6,
    coverage_levels=(0.05, 0.99),
    error_budgets=(1000, 2000),
)


def test_explorer_specs_and_budgets() -> None:
    assert parse_explorer("active:transit_step=0.05,p_random=0") == (
        "active",
        {"transit_step": 0.05, "p_random": 0},
    )
    assert explorer_label("active:transit_step=0.05") == "active-transit_step0.05"
    b = curve_budgets(1_000_000, 25)
    assert len(b) == 25 and b[0] == 1000 and b[-1] == 1_000_000
    assert all(
        later / earlier == pytest.approx(10 ** (3 / 24), rel=1e-3) for earlier, later in itertools.pairwise(b)
    )


def test_reproduce_exploration_tiny(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GBDS_CACHE_DIR", str(tmp_path / "cache"))
    summary = reproduce(["exploration"], out=tmp_path, protocol=TINY, log=lambda _: None)
    assert summary["failed"] == [] and not summary["partial"]
    data = json.loads((tmp_path / "exploration-coman.json").read_text())
    random, progress = data["levels"]["ds"], data["levels"]["progress-max_goals8"]
    assert all(0 < n <= 3000 for n in random["0.05"]["samples"])  # a low level is reached, exactly
    assert progress["0.99"]["samples"] == [None, None]  # nearly all of the workspace is not
    text = (tmp_path / "exploration-coman.md").read_text()
    assert "not reached by 2e+03 (0 of 2 seeds)" in text and "| progress-max_goals8 | 2e+03 |" in text
    analysis = json.loads(
        (tmp_path / "runs" / "exploration-coman" / "ds-seed0" / "analysis.json").read_text()
    )
    curve = analysis["analysis"]["coverage_curve"]
    assert curve["budgets"][-1] == 3000 and curve["coverage"] == sorted(curve["coverage"])
    assert mpimg.imread(tmp_path / "exploration-coman.png").std() > 0
