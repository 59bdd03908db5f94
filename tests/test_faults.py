"""Runs under faults: a process killed at every file commit of a run (before the write, and after the
temporary file is written but before its rename) resumes to the uninterrupted run bit for bit, learning
curve included; two writers racing into one folder leave exactly one run, never a mix; every corrupted or
foreign file is named by the folder, by resume and by evaluate_run.

Children are forked from this process, which has gbds imported and its kernels compiled, so that each
costs milliseconds; the robot is the 20-joint planar arm (a plain URDF: no xacro per child).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import multiprocessing
import os
import shutil
import signal
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gbds import _io
from gbds.analysis.report import evaluate_run
from gbds.exceptions import CorruptRun, ForeignFile, RunError
from gbds.runs.config import RunConfig
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore, resume
from tests.conftest import DATA

FORK = multiprocessing.get_context("fork")
ROBOT = {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy", "home": [0.12] * 20}
LOST = 3  # a child's exit code: its run lost the race for the folder


@pytest.fixture(scope="module")
def targets(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("targets") / "targets.csv"
    xs, ys = np.meshgrid(np.linspace(0.4, 0.7, 3), np.linspace(-0.2, 0.2, 3))
    np.savetxt(path, np.stack([xs.ravel(), ys.ravel()], 1), delimiter=",")
    return path


def short(method: str, targets: Path, seed: int = 0) -> RunConfig:
    return RunConfig(
        robot=ROBOT,
        method=method,
        samples=600,
        seed=seed,
        checkpoint_every=200,
        eval_every=100,
        targets=str(targets),
        eval_targets=[str(targets)],
    )


def digest(path: Path) -> str:
    """Samples, final state, checkpoints and learning curve of a run, as one SHA-256."""
    run = RunFolder.open(path)
    h = hashlib.sha256()
    for name, arrays in (("samples", run.samples()), ("final", run.checkpoint())):
        for key in sorted(arrays):
            h.update(f"{name}.{key}".encode())
            h.update(np.ascontiguousarray(arrays[key]).tobytes())
    h.update(json.dumps([run.checkpoints, run.metrics()["evaluations"]], sort_keys=True).encode())
    return h.hexdigest()


def in_child(target: Callable[..., None], *args: Any) -> int:
    proc = FORK.Process(target=target, args=args)
    proc.start()
    proc.join(60)
    assert proc.exitcode is not None, "a child hung"
    return proc.exitcode


def killed_at(k: int, after_tmp: bool, work: Callable[[], object]) -> None:
    """Do ``work``, SIGKILLed at the k-th file commit (before it, or with its .tmp written)."""
    original = _io.atomic_write_bytes
    calls = [0]

    def commit(path: Path, data: bytes) -> None:
        calls[0] += 1
        if calls[0] == k:
            if after_tmp:
                with path.with_name(path.name + ".tmp").open("wb") as fh:
                    fh.write(data)
                    fh.flush()
                    os.fsync(fh.fileno())
            os.kill(os.getpid(), signal.SIGKILL)
        original(path, data)

    _io.atomic_write_bytes = commit  # type: ignore[assignment]
    work()


def count_commits(work: Callable[[], object], monkeypatch: pytest.MonkeyPatch) -> int:
    """Do ``work``; the number of file commits it made."""
    calls = [0]
    original = _io.atomic_write_bytes

    def commit(path: Path, data: bytes) -> None:
        calls[0] += 1
        original(path, data)

    with monkeypatch.context() as m:
        m.setattr(_io, "atomic_write_bytes", commit)
        work()
    return calls[0]


def finish(config: RunConfig, out: Path) -> None:
    """What a user does after a kill: resume the run, or start it again when no folder was left."""
    if not out.exists():
        explore(config, out=out)
        return
    if RunFolder.open(out).n_samples < config.samples:
        resume(out)
    else:
        with pytest.raises(RunError, match="already has all its"):
            resume(out)


@pytest.mark.parametrize("method", ["gb", "ds", "active"])
def test_a_kill_at_any_commit_resumes_to_the_same_run(
    tmp_path: Path, targets: Path, method: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = short(method, targets)
    commits = count_commits(partial(explore, config, out=tmp_path / "reference"), monkeypatch)
    reference = digest(tmp_path / "reference")
    assert commits >= 15  # copies, config, progress, 6 chunks, 3 checkpoints, 6 records, metrics
    for k in range(1, commits + 1):
        # Every commit and both moments of it for ds; for gb and active (the same commits in the same
        # order, only the explorer differs) each commit at one moment, alternating, which halves their time.
        for after_tmp in (False, True) if method == "ds" else (bool(k % 2),):
            out = tmp_path / f"k{k}-{int(after_tmp)}"
            assert in_child(killed_at, k, after_tmp, partial(explore, config, out=out)) == -signal.SIGKILL
            assert not out.exists() or (out / "progress.json").is_file()  # no folder, or a whole one
            finish(config, out)
            assert digest(out) == reference, (k, after_tmp)
            assert not list(out.rglob("*.tmp"))
    # a kill during the creation leaves only hidden siblings, never a part of a folder
    assert all(p.name.startswith(".") for p in tmp_path.iterdir() if "creating" in p.name)


def race(config: RunConfig, out: Path, barrier: Any) -> None:
    barrier.wait()
    try:
        explore(config, out=out)
    except RunError as exc:
        os._exit(LOST if "already holds a run" in str(exc) else 1)


def test_two_writers_racing_leave_one_run_never_mixed(tmp_path: Path, targets: Path) -> None:
    configs = {seed: short("ds", targets, seed) for seed in (3, 5)}
    references = {}
    for seed, config in configs.items():
        explore(config, out=tmp_path / f"reference{seed}")
        references[seed] = digest(tmp_path / f"reference{seed}")
    for i in range(20):
        out = tmp_path / f"race{i}"
        barrier = FORK.Barrier(2)
        procs = [FORK.Process(target=race, args=(c, out, barrier)) for c in configs.values()]
        for p in procs:
            p.start()
        for p in procs:
            p.join(60)
        assert sorted(p.exitcode for p in procs) == [0, LOST], i  # type: ignore[type-var]
        run = RunFolder.open(out)
        run.verify()  # every chunk and checkpoint carries the folder's run id
        winner = run.config["seed"]
        assert digest(out) == references[winner], i
        assert [p.exitcode for p in procs][list(configs).index(winner)] == 0


def hold_the_lock(out: Path, ready: Any, done: Any) -> None:
    with RunFolder.open(out, write=True):
        ready.set()
        done.wait(30)


def test_a_live_writer_blocks_a_resume_and_a_dead_one_does_not(tmp_path: Path, targets: Path) -> None:
    config = short("ds", targets)
    explore(dataclasses.replace(config, samples=400), out=tmp_path / "r")
    ready, done = FORK.Event(), FORK.Event()
    holder = FORK.Process(target=hold_the_lock, args=(tmp_path / "r", ready, done))
    holder.start()
    assert ready.wait(30)
    with pytest.raises(RunError, match=f"being written by another process \\(pid {holder.pid}\\)"):
        resume(tmp_path / "r", samples=600)
    os.kill(holder.pid, signal.SIGKILL)  # type: ignore[arg-type]
    holder.join(30)
    assert resume(tmp_path / "r", samples=600).samples == 600  # the dead holder's lock is gone


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory, targets: Path) -> dict[int, Path]:
    root = tmp_path_factory.mktemp("runs")
    out = {}
    for seed in (0, 1):
        explore(short("gb", targets, seed), out=root / f"seed{seed}")
        out[seed] = root / f"seed{seed}"
    return out


def damaged(runs: dict[int, Path], tmp_path: Path, damage: Callable[[RunFolder, RunFolder], Path]) -> Path:
    """A copy of run 0, damaged; returns the file named."""
    shutil.copytree(runs[0], tmp_path / "r")
    return damage(RunFolder.open(tmp_path / "r"), RunFolder.open(runs[1]))


def foreign_chunk(run: RunFolder, other: RunFolder) -> Path:
    path = run.chunk_path(200, 300)
    path.write_bytes(other.chunk_path(200, 300).read_bytes())
    return path


def foreign_checkpoint(run: RunFolder, other: RunFolder) -> Path:
    path = run.checkpoint_path(600)
    path.write_bytes(other.checkpoint_path(600).read_bytes())
    return path


def truncated_chunk(run: RunFolder, other: RunFolder) -> Path:
    path = run.chunk_path(100, 200)
    path.write_bytes(path.read_bytes()[:-50])
    return path


def garbage_checkpoint(run: RunFolder, other: RunFolder) -> Path:
    path = run.checkpoint_path(600)
    path.write_bytes(np.random.default_rng(0).bytes(path.stat().st_size))
    return path


def progress_of_wrong_types(run: RunFolder, other: RunFolder) -> Path:
    path = run.path / "progress.json"
    path.write_text(json.dumps({**run.progress, "samples": "lots"}))
    return path


def progress_of_another_run(run: RunFolder, other: RunFolder) -> Path:
    path = run.path / "progress.json"
    path.write_text((other.path / "progress.json").read_text())
    return path


@pytest.mark.parametrize(
    ("damage", "error"),
    [
        (foreign_chunk, ForeignFile),
        (foreign_checkpoint, ForeignFile),
        (truncated_chunk, CorruptRun),
        (garbage_checkpoint, CorruptRun),
        (progress_of_wrong_types, CorruptRun),
        (progress_of_another_run, ForeignFile),
    ],
)
def test_each_bad_file_is_named_by_every_reader(
    runs: dict[int, Path], tmp_path: Path, damage: Callable[[RunFolder, RunFolder], Path], error: type
) -> None:
    path = damaged(runs, tmp_path, damage)
    name = str(path.name).replace(".", r"\.")
    for read in (
        lambda: RunFolder.open(tmp_path / "r").verify(),
        lambda: resume(tmp_path / "r", samples=800),
        lambda: evaluate_run(tmp_path / "r", workspace=False),
    ):
        with pytest.raises(error, match=name):
            read()
    assert RunFolder.open(runs[0]).n_samples == 600  # the original is untouched


def finished_as(out: Path, samples: int) -> str:
    """Run the user's command again until it has nothing to do; the run's digest."""
    run = RunFolder.open(out)
    if not run.finished(samples):
        resume(out, samples=samples)
    with pytest.raises(RunError, match="already has all its"):
        resume(out, samples=samples)
    assert RunFolder.open(out).finished(samples) and "throughput" in RunFolder.open(out).metrics()
    return digest(out)


@pytest.mark.parametrize("old", [50, 250])
def test_an_extension_killed_at_any_commit_ends_as_the_run_made_that_long(
    tmp_path: Path, targets: Path, old: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """From 50 samples (shorter than a block of the longer run: it starts again) and from 250 (between two
    blocks: it goes on from 200), killed at every commit, the config's rewrite included."""
    config = short("ds", targets)
    explore(config, out=tmp_path / "reference")
    reference = digest(tmp_path / "reference")
    explore(dataclasses.replace(config, samples=old), out=tmp_path / "short")
    shutil.copytree(tmp_path / "short", tmp_path / "counted")
    commits = count_commits(partial(resume, tmp_path / "counted", samples=600), monkeypatch)
    assert digest(tmp_path / "counted") == reference
    full = RunFolder.open(tmp_path / "reference")
    ext = RunFolder.open(tmp_path / "counted")
    assert ext.chunks == full.chunks and ext.checkpoints == full.checkpoints
    assert [e["samples"] for e in ext.evaluations] == [100, 200, 300, 400, 500, 600]
    for k in range(1, commits + 1):
        out = tmp_path / f"k{k}"
        shutil.copytree(tmp_path / "short", out)
        extend = partial(resume, out, samples=600)
        assert in_child(killed_at, k, bool(k % 2), extend) == -signal.SIGKILL
        assert finished_as(out, 600) == reference, k
        assert RunFolder.open(out).leftovers() == []


def killed_at_the_end(config: RunConfig, out: Path, superseded: int) -> None:
    """Explore, SIGKILLed after the last commit, when the superseded checkpoint is about to be pruned."""
    original = Path.unlink

    def unlink(self: Path, missing_ok: bool = False) -> None:
        if self.name == f"{superseded:010d}.npz":
            os.kill(os.getpid(), signal.SIGKILL)
        original(self, missing_ok)

    Path.unlink = unlink  # type: ignore[method-assign]
    explore(config, out=out)


def test_a_kill_after_the_last_commit_is_completed_by_resume(
    tmp_path: Path, targets: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = short("gb", targets)
    explore(config, out=tmp_path / "reference")
    assert in_child(killed_at_the_end, config, tmp_path / "r", 400) == -signal.SIGKILL
    run = RunFolder.open(tmp_path / "r")
    assert run.n_samples == 600 and "throughput" in run.metrics()  # the end is one commit, metrics in it
    assert [p.name for p in run.leftovers()] == [f"{400:010d}.npz"] and not run.finished(600)
    from gbds.cli.main import main

    assert main(["explore", "--out", str(tmp_path / "r"), "--resume"]) == 0
    assert "nothing to do" not in capsys.readouterr().out
    assert finished_as(tmp_path / "r", 600) == digest(tmp_path / "reference")
    assert not (tmp_path / "r" / "checkpoints" / f"{400:010d}.npz").exists()


def a_long_run(config: RunConfig, out: Path) -> None:
    explore(config, out=out)


def test_a_reader_of_a_live_run_reads_one_commit(tmp_path: Path, targets: Path) -> None:
    """evaluate_run while the run commits a block (and prunes a checkpoint) every few milliseconds."""
    config = dataclasses.replace(
        short("ds", targets), samples=300_000, checkpoint_every=100, eval_every=20_000
    )
    writer = FORK.Process(target=a_long_run, args=(config, tmp_path / "live"))
    writer.start()
    try:
        reads = 0
        while writer.is_alive() and reads < 25:
            folder = tmp_path / "live"
            if not (folder / "progress.json").exists() or not RunFolder.open(folder).checkpoints:
                time.sleep(0.05)
                continue
            report = evaluate_run(folder, workspace=False)  # never "run file missing"
            assert report["n_prototypes"] > 0
            reads += 1
        assert reads == 25, "the run ended before 25 reads"
    finally:
        writer.kill()
        writer.join(30)


def test_a_leftover_of_a_dead_creation_is_removed_at_once(tmp_path: Path, targets: Path) -> None:
    dead = FORK.Process(target=os._exit, args=(0,))
    dead.start()
    dead.join(30)
    sibling = tmp_path / f".r.creating-{dead.pid}-abcd1234"
    (sibling / "samples").mkdir(parents=True)  # as a creation killed before its lock leaves it
    explore(dataclasses.replace(short("ds", targets), samples=100), out=tmp_path / "r")
    assert not sibling.exists()
    (sibling / "samples").mkdir(parents=True)
    resume(tmp_path / "r", samples=200)  # a resume of the name removes it too
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]
