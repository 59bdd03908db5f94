"""Sweeps through an Executor: local processes and a Dask LocalCluster; failures reported, finished
runs not redone."""

from __future__ import annotations

import concurrent.futures as cf
from pathlib import Path

import numpy as np
import pytest

from gbds.experiments.sweep import Job, JobResult, executor_for, run_sweep
from gbds.runs.config import RunConfig
from tests.conftest import as_written_by_an_older_gbds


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
    full = tmp_path / "full"
    explore(RunConfig.from_json(job.config), out=full)

    def interrupt(done: int, total: int) -> None:
        if done >= 500:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):  # the job's run, interrupted after its resume point at 500
        explore(RunConfig.from_json(job.config), out=job.out, progress=interrupt)
    assert RunFolder.open(job.out).n_samples == 500
    [res] = run_sweep([job])
    assert res.ok, res.error
    resumed = RunFolder.open(job.out)
    assert resumed.n_samples == 1500
    expected = RunFolder.open(full).samples()
    assert all(np.array_equal(expected[c], resumed.samples()[c]) for c in expected)
    foreign = Job("foreign", {**job.config, "seed": 9}, job.out)
    [res] = run_sweep([foreign])
    assert not res.ok and "another config" in str(res.error)
    # a finished run whose recorded explorer differs (made by a gbds with other defaults) is not reused
    config_path = Path(job.out, "config.json")
    data = json.loads(config_path.read_text())
    record = {**data["resolved"]["explorer"], "step_width": 0.1}
    as_written_by_an_older_gbds(job.out, {**data, "resolved": {**data["resolved"], "explorer": record}})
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


def test_an_unreachable_scheduler_is_one_line_in_bounded_time() -> None:
    from gbds.exceptions import InvalidInput

    with (
        pytest.raises(InvalidInput, match=r"cannot reach the Dask scheduler at tcp://127.0.0.1:1: OSError: "),
        executor_for("tcp://127.0.0.1:1", timeout=1),
    ):
        pass


class _LostClient:
    """A Dask client whose scheduler has gone: every job comes back cancelled, without a message."""

    status = "closed"

    def get_executor(self) -> object:
        return self

    def submit(self, fn: object, *args: object) -> cf.Future[object]:
        future: cf.Future[object] = cf.Future()
        future.cancel()
        future.set_running_or_notify_cancel()  # as Dask's executor does: waiters see it cancelled
        return future


def test_a_lost_scheduler_is_one_clear_line(tmp_path: Path) -> None:
    from gbds.exceptions import RunError
    from gbds.experiments.sweep import DaskExecutor

    executor = DaskExecutor(_LostClient(), "tcp://10.1.2.3:8786")
    with pytest.raises(RunError, match=r"^the Dask scheduler at tcp://10.1.2.3:8786 is gone: ") as caught:
        run_sweep(_jobs(tmp_path), executor)
    assert "\n" not in str(caught.value) and "CancelledError" not in str(caught.value)


def test_failed_jobs_report_type_and_message_on_one_line(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from gbds.experiments import sweep

    def fails(job: Job) -> dict[str, object]:
        raise ValueError("a message\n  over two lines")

    monkeypatch.setattr(sweep, "run_job", fails)
    analysis, error = sweep._run_job_reporting(_jobs(tmp_path)[0])
    assert analysis is None and error is not None
    assert error.startswith("ValueError: a message over two lines (") and "\n" not in error
    # a future cancelled without a message still says what happened
    assert "cancelled" in sweep._one_line(cf.CancelledError())


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_scheduler_killed_during_a_sweep(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """A real scheduler process killed after the first result: one line, no pages of tracebacks."""
    import subprocess
    import sys

    from gbds.exceptions import RunError

    pytest.importorskip("dask.distributed")
    address = f"tcp://127.0.0.1:{_free_port()}"
    port = address.rsplit(":", 1)[1]
    null = subprocess.DEVNULL
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", port,
         "--no-dashboard"], stdout=null, stderr=null,
    )  # fmt: skip
    worker = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--no-dashboard"],
        stdout=null, stderr=null,
    )  # fmt: skip
    slow = RunConfig(method="ds", samples=200_000, checkpoint_every=100_000).to_json()
    jobs = [_jobs(tmp_path)[0], Job("slow", slow, str(tmp_path / "slow"))]
    finished: list[str] = []

    def kill_the_scheduler(result: JobResult) -> None:
        finished.append(result.job.name)
        scheduler.kill()

    try:
        with executor_for(address, timeout=30) as ex, pytest.raises(RunError, match="is gone") as caught:
            run_sweep(jobs, ex, on_result=kill_the_scheduler)
    finally:
        for p in (scheduler, worker):
            p.kill()
            p.wait()
    assert str(caught.value).startswith(f"the Dask scheduler at {address} is gone: ")
    assert "Traceback" not in capfd.readouterr().err
    [first] = finished
    assert (tmp_path / first / "analysis.json").exists()  # the finished run is kept for the next sweep


def test_a_scheduler_killed_before_the_jobs_are_submitted(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """Killed while the sweep prepares (reproduce's ground truth runs first): the client has closed by the
    time the jobs are submitted, and submitting is one line too."""
    import socket
    import subprocess
    import sys
    import time

    from gbds.exceptions import RunError

    pytest.importorskip("dask.distributed")
    port = _free_port()
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port),
         "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    address = f"tcp://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while socket.socket().connect_ex(("127.0.0.1", port)) != 0:  # up, so a short timeout suffices
            assert time.monotonic() < deadline and scheduler.poll() is None
            time.sleep(0.1)
        # the timeout bounds the client's attempts to reconnect too: closed within about 2 s of the kill
        with executor_for(address, timeout=2) as ex, pytest.raises(RunError, match="is gone") as caught:
            scheduler.kill()
            scheduler.wait()
            while ex.client.status != "closed":  # type: ignore[attr-defined]
                assert time.monotonic() < deadline
                time.sleep(0.1)
            run_sweep(_jobs(tmp_path), ex)
    finally:
        scheduler.kill()
        scheduler.wait()
    assert str(caught.value).startswith(f"the Dask scheduler at {address} is gone: ")
    assert "Traceback" not in capfd.readouterr().err


def test_a_scheduler_off_loopback_is_warned_of_in_one_line() -> None:
    import warnings

    from gbds.exceptions import GbdsWarning, InvalidInput
    from gbds.experiments.sweep import reaches_other_machines

    here = ("tcp://127.0.0.1:8786", "tcp://localhost:8786", "tcp://[::1]:8786", "inproc://a", "127.0.0.1:86")
    for address in (*here, "nosuchscheme://10.0.0.5:8786"):
        assert not reaches_other_machines(address)
    there = ("tcp://10.0.0.5:8786", "tcp://cluster.example:8786", "tcp://127.0.0.1.example:8786")
    for address in (*there, "tls://[2001:db8::1]:8786", "10.0.0.5:8786"):
        assert reaches_other_machines(address)
    with (
        pytest.warns(GbdsWarning) as record,
        pytest.raises(InvalidInput, match="cannot reach"),
        executor_for("tcp://192.0.2.1:8786", timeout=0.5),  # TEST-NET-1: reaches no one
    ):
        pass
    (warning,) = [w for w in record if issubclass(w.category, GbdsWarning)]
    message = str(warning.message)
    assert "\n" not in message and "run whatever" in message and "tcp://192.0.2.1:8786" in message
    with warnings.catch_warnings():
        warnings.simplefilter("error", GbdsWarning)  # no warning for loopback
        with pytest.raises(InvalidInput), executor_for("tcp://127.0.0.1:1", timeout=1):
            pass
