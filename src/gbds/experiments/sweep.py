"""Many runs at once: jobs (run config + folder + what to measure) through any ``concurrent.futures``
Executor: local processes by default, a Dask cluster with ``scheduler=ADDRESS``.

A job whose run folder is complete is not run again; one that was interrupted is resumed; its
analysis is stored beside the run (``analysis.json``) and reused. A job that fails is reported and the
others go on.
"""

from __future__ import annotations

import concurrent.futures as cf
import ipaddress
import json
import logging
import multiprocessing
import traceback
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gbds._io import atomic_write_json
from gbds.exceptions import GbdsError, GbdsWarning, InvalidInput, RunError
from gbds.runs.folder import RunFolder

__all__ = [
    "DaskExecutor",
    "Job",
    "JobResult",
    "executor_for",
    "reaches_other_machines",
    "run_job",
    "run_sweep",
]


@dataclass(frozen=True)
class Job:
    """One run of a sweep.

    Attributes:
        name: unique within the sweep.
        config: a :class:`~gbds.runs.config.RunConfig` as JSON.
        out: the run folder.
        budgets: sample counts to analyse.
        measure: what to measure at each budget (see :func:`gbds.analysis.report.analyse_run`).
    """

    name: str
    config: dict[str, Any]
    out: str
    budgets: tuple[int, ...] = ()
    measure: dict[str, Any] = field(default_factory=dict)


@dataclass
class JobResult:
    """A job's outcome: its analysis, or the error that stopped it."""

    job: Job
    analysis: dict[str, Any] | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        """Whether the job succeeded."""
        return self.error is None


def run_job(job: Job) -> dict[str, Any]:
    """Run (or resume, or reuse) the job's run, then analyse it at its budgets (or reuse that too).

    The analysis is stored beside the run (``analysis.json``) with the budgets and measure it was made
    for, and reused when they are the same.

    Args:
        job: the job.

    Returns:
        The run's analysis (:func:`~gbds.analysis.report.analyse_run`).
    """
    from gbds.analysis.report import analyse_run
    from gbds.runs.config import RunConfig
    from gbds.runs.copies import run_components
    from gbds.runs.run import check_explorer, explore, resume

    config = RunConfig.from_json(job.config)
    out = Path(job.out)
    analysis_path = out / "analysis.json"
    if (out / "config.json").exists():
        run = RunFolder.open(out)
        if RunConfig.from_json(run.config) != config:
            raise RunError(f"{out} holds a run of another config; remove it or choose another --out")
        if run.n_samples < config.samples:
            resume(out)  # checks the recorded explorer itself
        else:
            check_explorer(run, run_components(run, config).explorer)  # the robot and targets: the copies
    else:
        explore(config, out=out)
    key = {"budgets": list(job.budgets), "measure": job.measure}
    if analysis_path.exists():
        stored = json.loads(analysis_path.read_text())
        if stored.get("key") == key:
            return dict(stored["analysis"])
    analysis = analyse_run(out, job.budgets, job.measure)
    atomic_write_json(analysis_path, {"key": key, "analysis": analysis})
    return analysis


def _one_line(exc: BaseException) -> str:
    """``type: message`` of an exception, on one line, with a text even when the exception has none."""
    text = " ".join(str(exc).split()) or _SILENT.get(type(exc).__name__, "no message")
    return f"{type(exc).__name__}: {text}"


#: What an exception that comes without a message means here.
_SILENT = {
    "CancelledError": "the job was cancelled before it finished (its worker or the scheduler went away)"
}


def _run_job_reporting(job: Job) -> tuple[dict[str, Any] | None, str | None]:
    """``run_job`` in a worker: the error comes back as one line of text, so nothing unpicklable crosses
    processes."""
    try:
        return run_job(job), None
    except GbdsError as exc:
        return None, _one_line(exc)
    except Exception as exc:  # a failed run must not stop the sweep: report it with where it happened
        where = "".join(traceback.format_exception(exc)).strip().splitlines()[-3:-1]
        return None, f"{_one_line(exc)} ({' | '.join(s.strip() for s in where)})"


class DaskExecutor(cf.Executor):
    """A Dask client's executor that can tell a lost scheduler from a failed job."""

    def __init__(self, client: Any, address: str) -> None:
        self.client = client
        self.address = address
        self._executor = client.get_executor()

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future[Any]:
        """Run ``fn(*args, **kwargs)`` on a worker of the cluster.

        Args:
            fn: the function.
            args: its positional arguments.
            kwargs: its keyword arguments.

        Returns:
            The job's future.

        Raises:
            RunError: the client has lost its scheduler (Dask's ``ClosedClientError`` and its kin).
        """
        try:
            return self._executor.submit(fn, *args, **kwargs)  # type: ignore[no-any-return]
        except Exception:
            lost = self.lost()
            if lost is None:
                raise
            raise RunError(lost) from None

    def lost(self) -> str | None:
        """Why the sweep cannot go on, when the client has lost its scheduler.

        Returns:
            One line naming the scheduler, or None while the client is connected.
        """
        status = str(self.client.status)
        if status == "running":
            return None
        return (
            f"the Dask scheduler at {self.address} is gone: the connection was lost (client {status}); "
            "the runs that finished are kept in their folders and reused when the sweep is run again"
        )


@contextmanager
def _quiet_dask_client() -> Iterator[None]:
    """Dask's client-side loggers silenced: a lost scheduler would print pages of reconnection tracebacks,
    where the sweep says it in one line (:meth:`DaskExecutor.lost`). Every ``distributed`` logger, since
    Dask's logging config gives some their own level, and tornado's and asyncio's, which log the tracebacks
    of the client's failed callbacks as errors."""
    names = {"distributed", "tornado", "asyncio"} | {
        n for n in logging.root.manager.loggerDict if n.startswith(("distributed.", "tornado."))
    }
    loggers = [logging.getLogger(n) for n in sorted(names)]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


#: The schemes of Dask addresses that reach other machines (``host:port`` alone is tcp).
_NETWORK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def reaches_other_machines(address: str) -> bool:
    """Whether a Dask address may reach another machine: a network scheme and a host not on loopback.

    Args:
        address: ``tcp://host:port``, ``tls://...``, ``inproc://...`` or ``host:port``.

    Returns:
        False for ``localhost``, ``127.x.x.x``, ``::1``, ``inproc://`` addresses and schemes Dask has not
        (an address of no protocol reaches nothing: connecting to it is the one error line then).
    """
    scheme, _, rest = address.rpartition("://")
    if (scheme or "tcp") not in _NETWORK_SCHEMES:
        return False
    host = rest.rsplit(":", 1)[0] if rest.count(":") == 1 or rest.startswith("[") else rest
    host = host.strip("[]").lower()
    if host == "localhost":
        return False
    try:
        return not ipaddress.ip_address(host).is_loopback
    except ValueError:
        return True


@contextmanager
def executor_for(
    scheduler: str | None = None, workers: int | None = None, timeout: float = 20.0
) -> Iterator[cf.Executor]:
    """Where a sweep's jobs run: local processes, or the workers of a Dask cluster.

    Args:
        scheduler: a Dask scheduler's address (``tcp://host:port``); None: local processes (spawned).
        workers: local processes (None: one per core); unused with ``scheduler``.
        timeout: how long to try to reach the scheduler [s].

    Yields:
        The Executor (a :class:`DaskExecutor` with ``scheduler``), shut down (or the Dask client closed)
        on exit.
    """
    if scheduler is None:
        # spawn, not fork: a forked copy of a process holding numba's and Pinocchio's state (or threads)
        # can die at start-up
        context = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            yield pool
        return
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise InvalidInput(f"--scheduler needs dask.distributed: {exc}") from None
    if reaches_other_machines(scheduler):
        warnings.warn(
            f"the Dask scheduler at {scheduler} is not on loopback: a Dask scheduler and its workers run "
            "whatever any client that reaches them submits; use one only on a network you trust "
            "(docs/robustness.md)",
            GbdsWarning,
            stacklevel=3,
        )
    with _quiet_dask_client():
        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except (OSError, ValueError, TypeError) as exc:  # refused, timed out, or not an address
            raise InvalidInput(f"cannot reach the Dask scheduler at {scheduler}: {_one_line(exc)}") from None
        try:
            yield DaskExecutor(client, scheduler)
        finally:
            client.close()


def _lost(executor: cf.Executor) -> str | None:
    """Why the executor cannot run anything any more (a Dask scheduler gone), or None."""
    return executor.lost() if isinstance(executor, DaskExecutor) else None


def run_sweep(
    jobs: Sequence[Job],
    executor: cf.Executor | None = None,
    on_result: Callable[[JobResult], None] | None = None,
) -> list[JobResult]:
    """Run all jobs through an Executor; a job that fails is reported and the others go on.

    Args:
        jobs: the jobs, with unique names.
        executor: where they run (default: local processes, :func:`executor_for`).
        on_result: called with each result as it arrives.

    Returns:
        The results, in the jobs' order.

    Raises:
        RunError: the Dask scheduler is gone (one line naming it); finished runs stay in their folders.
    """
    names = [j.name for j in jobs]
    if len(set(names)) != len(names):
        raise InvalidInput("job names must be unique")
    if executor is None:
        with executor_for() as pool:
            return run_sweep(jobs, pool, on_result)
    futures = {executor.submit(_run_job_reporting, job): i for i, job in enumerate(jobs)}
    results: list[JobResult | None] = [None] * len(jobs)
    # Dask's executor futures are concurrent.futures.Future objects: one waiting loop serves both
    for future in cf.as_completed(list(futures)):
        job = jobs[futures[future]]
        try:
            analysis, error = future.result()
            result = JobResult(job, analysis=analysis, error=error)
        except Exception as exc:  # the worker itself died (killed, out of memory): report, go on
            lost = _lost(executor)
            if lost is not None:
                for other in futures:
                    other.cancel()
                raise RunError(lost) from None
            result = JobResult(job, error=_one_line(exc))
        results[futures[future]] = result
        if on_result is not None:
            on_result(result)
    return [r for r in results if r is not None]


def mean_std(values: Iterable[float]) -> tuple[float, float]:
    """Mean and (population) standard deviation of the finite values.

    Args:
        values: the values (None, NaN and inf are skipped).

    Returns:
        (mean, std), both NaN when no value is finite.
    """
    arr = np.array([v for v in values if v is not None and np.isfinite(v)], dtype=np.float64)
    if arr.size == 0:
        return float("nan"), float("nan")
    return float(arr.mean()), float(arr.std())
