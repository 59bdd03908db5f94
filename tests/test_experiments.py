"""The reproduction end to end on a tiny protocol: tables with the paper beside, figures, reuse."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image as mpimg
import pytest

from gbds import InvalidInput
from gbds.experiments.protocol import ExperimentProtocol
from gbds.experiments.reproduction import reproduce

TINY = ExperimentProtocol(
    runs=1,
    gb_samples=1000,
    gb_eval_every=250,
    ds_budgets=(1000, 2000),
    table3_samples=1000,
    truth_samples=20_000,
    radii=(0.1,),
    cell=0.2,
)


def test_reproduce_all_tiny(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GBDS_CACHE_DIR", str(tmp_path / "cache"))  # the ground truth's cache
    lines: list[str] = []
    summary = reproduce(["all"], out=tmp_path, protocol=TINY, log=lines.append)
    assert summary["failed"] == []
    text = (tmp_path / "results.md").read_text()
    for heading in ("Ground truth", "Fig. 2a", "Table 1", "Table 2", "Table 3"):
        assert heading in text
    assert "| 27.62 |" in text and "| 3.3 |" in text  # the paper's Table 3 sits beside ours
    data = json.loads((tmp_path / "results.json").read_text())
    cov = data["table1"]["2000"]["coverage"][0]
    assert 0 < cov <= 1
    assert (
        data["table1"]["2000"]["coverage"][0] >= data["table1"]["1000"]["coverage"][0]
    )  # grows with samples
    assert len(data["table3"]) == 4
    for png in ("fig2a.png", "workspace.png", "active.png"):
        assert mpimg.imread(tmp_path / png).std() > 0  # not a blank image
    active = (tmp_path / "active.md").read_text()
    assert "active / random" in active and "coverage" in active
    # a second call reuses every finished run and analysis
    stamp = (tmp_path / "runs" / "ds-seed0" / "analysis.json").stat().st_mtime_ns
    reproduce(["table1"], out=tmp_path, protocol=TINY, log=lines.append)
    assert (tmp_path / "runs" / "ds-seed0" / "analysis.json").stat().st_mtime_ns == stamp


def test_unknown_experiment() -> None:
    with pytest.raises(InvalidInput, match="table9"):
        reproduce(["table9"], protocol=TINY)


def test_partial_results_never_overwrite_complete_ones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A sweep where one run fails (a config that raises) writes its tables beside the complete ones."""
    from concurrent.futures import ThreadPoolExecutor
    from dataclasses import replace

    from gbds.experiments import reproduction
    from gbds.experiments.sweep import Job

    one = replace(TINY, runs=1)
    with ThreadPoolExecutor(1) as pool:
        complete = reproduce(["fig2a"], out=tmp_path, protocol=one, executor=pool, log=lambda _: None)
    assert not complete["partial"] and complete["results"] == str(tmp_path / "results.md")
    before = {name: (tmp_path / name).read_bytes() for name in ("results.md", "results.json", "fig2a.png")}

    make_jobs = reproduction._gb_jobs

    def with_a_failing_run(p: ExperimentProtocol, runs_dir: Path, seed0: int) -> list[Job]:
        good, second = make_jobs(p, runs_dir, seed0)
        return [good, Job(second.name, {**second.config, "robot": {"spec": "no_such_robot"}}, second.out)]

    monkeypatch.setattr(reproduction, "_gb_jobs", with_a_failing_run)
    lines: list[str] = []
    with ThreadPoolExecutor(1) as pool:
        partial = reproduce(
            ["fig2a"], out=tmp_path, protocol=replace(TINY, runs=2), executor=pool, log=lines.append
        )
    assert partial["partial"] and partial["results"] == str(tmp_path / "results.partial.md")
    assert len(partial["failed"]) == 1 and "gb-seed1: " in partial["failed"][0]
    assert "unknown robot 'no_such_robot'" in partial["failed"][0] and "\n" not in partial["failed"][0]
    assert {name: (tmp_path / name).read_bytes() for name in before} == before  # untouched
    text = (tmp_path / "results.partial.md").read_text()
    assert "Partial results" in text and "gb-seed1" in text and "(fig2a.partial.png)" in text
    assert json.loads((tmp_path / "results.partial.json").read_text())["partial"] is True
    assert (tmp_path / "fig2a.partial.png").exists()
    assert any("results.partial.md" in line for line in lines)
    # complete again: the partial files it supersedes go
    monkeypatch.undo()
    with ThreadPoolExecutor(1) as pool:
        reproduce(["fig2a"], out=tmp_path, protocol=one, executor=pool, log=lambda _: None)
    assert not list(tmp_path.glob("*.partial.*"))
