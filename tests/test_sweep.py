"""Sweeps through an Executor: local processes and a Dask LocalCluster; failures reported, finished
runs not redone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gbds.experiments.sweep import Job, executor_for, run_sweep
from gbds.runs.config import RunConfig


def _jobs(tmp: Path) -> list[Job]:
    good = [
        Job(
            f"ds{s}",
            RunConfig(method="ds", samples=1500, seed=s, checkpoint_every=500).to_json(),
            str(tmp / f"ds{s}"),
        )
        for s in range(2)
    ]
    bad = RunConfig(robot={"spec": "no_such_robot"}, method="ds", samples=500).to_json()
    return [*good, Job("bad", bad, str(tmp / "bad"))]


def test_local_sweep_reports_failures_and_skips_finished_runs(tmp_path: Path) -> None:
    seen: list[str] = []
    with executor_for(workers=2) as pool:
        results = run_sweep(_jobs(tmp_path), pool, on_result=lambda r: seen.append(r.job.name))
    assert sorted(seen) == ["bad", "ds0", "ds1"]
    by = {r.job.name: r for r in results}
    assert by["ds0"].ok and by["ds1"].ok
    assert not by["bad"].ok and "unknown robot 'no_such_robot'" in str(by["bad"].error)
    assert by["ds0"].analysis is not None and by["ds0"].analysis["evaluations"][-1]["samples"] == 1500
    stamp = {p: p.stat().st_mtime_ns for p in (tmp_path / "ds0").rglob("*.npz")}
    # restarted: the finished runs are reused, not run again
    again = run_sweep(_jobs(tmp_path)[:2])
    assert all(r.ok for r in again)
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "ds0").rglob("*.npz")} == stamp
    assert again[0].analysis == by["ds0"].analysis


def test_sweep_resumes_interrupted_runs_and_refuses_foreign_ones(tmp_path: Path) -> None:
    import json

    from gbds.runs.folder import RunFolder
    from gbds.runs.run import explore

    job = _jobs(tmp_path)[0]
    explore(RunConfig.from_json(job.config), out=job.out)
    full = RunFolder.open(job.out).samples()
    progress = Path(job.out) / "progress.json"
    record = json.loads(progress.read_text())
    record.update(samples=500, chunks=record["chunks"][:1], checkpoints=[500])
    # the resume point at 500 was dropped by the finished run: put back the state a real one would hold
    short = RunConfig.from_json({**job.config, "samples": 500})
    explore(short, out=tmp_path / "short")
    Path(job.out, "checkpoints", "0000000500.npz").write_bytes(
        RunFolder.open(tmp_path / "short").checkpoint_path(500).read_bytes()
    )
    progress.write_text(json.dumps(record))
    [res] = run_sweep([job])
    assert res.ok, res.error
    resumed = RunFolder.open(job.out)
    assert resumed.n_samples == 1500
    assert all(np.array_equal(full[c], resumed.samples()[c]) for c in full)
    foreign = Job("foreign", {**job.config, "seed": 9}, job.out)
    [res] = run_sweep([foreign])
    assert not res.ok and "another config" in str(res.error)
    # a finished run whose recorded explorer differs (made by a gbds with other defaults) is not reused
    config_path = Path(job.out, "config.json")
    data = json.loads(config_path.read_text())
    config_path.write_text(json.dumps({**data, "explorer": {**data["explorer"], "step_width": 0.1}}))
    [res] = run_sweep([job])
    assert not res.ok and "other explorer parameters" in str(res.error) and "step_width" in str(res.error)


def test_dask_local_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("dask.distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as c,
        executor_for(c.scheduler_address) as ex,
    ):
        results = run_sweep(_jobs(tmp_path), ex)
    by = {r.job.name: r for r in results}
    assert by["ds0"].ok and by["ds1"].ok and not by["bad"].ok
    assert (tmp_path / "ds1" / "analysis.json").exists()
