"""The run folder: one writer at a time, atomic creation, the commit record (sizes, SHA-256, run id,
learning curve), folders of an older gbds, and a full disk."""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from gbds import _io
from gbds.exceptions import CorruptRun, DiskFull, RunError, RunLocked
from gbds.runs.config import RunConfig, build_robot, bytes_per_sample, estimate_bytes
from gbds.runs.folder import RunFolder
from gbds.runs.records import sha256
from gbds.runs.run import explore, resume


def small(**kw: object) -> RunConfig:
    opts: dict[str, object] = {"method": "ds", "samples": 2000, "checkpoint_every": 1000, "eval_every": 500}
    opts.update(kw)
    return RunConfig(**opts)  # type: ignore[arg-type]


def samples(n: int = 10) -> dict[str, np.ndarray]:
    return {
        "q": np.zeros((n, 2), np.float32),
        "x": np.zeros((n, 3), np.float32),
        "x_star": np.zeros((n, 3), np.float32),
        "weight": np.ones(n, np.float32),
        "event": np.zeros(n, np.uint8),
    }


def test_one_writer_at_a_time(tmp_path: Path) -> None:
    with RunFolder.create(tmp_path / "r", {"method": "ds"}) as run:
        with pytest.raises(RunLocked, match=f"being written by another process \\(pid {os.getpid()}\\)"):
            RunFolder.open(tmp_path / "r", write=True)
        reader = RunFolder.open(tmp_path / "r")  # reading needs no lock
        with pytest.raises(RunError, match="opened for reading"):
            reader.commit(samples(), None)
        run.commit(samples(), None)
    assert (tmp_path / "r" / "lock").read_text() == ""  # released, the holder's pid gone
    with RunFolder.open(tmp_path / "r", write=True) as again:
        assert again.n_samples == 10
        assert (tmp_path / "r" / "lock").read_text().strip() == str(os.getpid())


def test_creation_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "empty").mkdir()
    RunFolder.create(tmp_path / "empty", {}).close()  # an empty folder may be used
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(RunError, match="exists and is not empty"):
        RunFolder.create(tmp_path / "busy", {})
    with pytest.raises(RunError, match="already holds a run"):
        RunFolder.create(tmp_path / "empty", {})
    # a creation that fails half-way leaves nothing: no folder, no hidden sibling
    original = _io.atomic_write_bytes

    def fail_on_progress(path: Path, data: bytes) -> None:
        if path.name == "progress.json":
            raise OSError(errno.EIO, "I/O error")
        original(path, data)

    monkeypatch.setattr(_io, "atomic_write_bytes", fail_on_progress)
    with pytest.raises(OSError, match="I/O error"):
        RunFolder.create(tmp_path / "new", {}, {"robot.urdf": b"<robot/>"})
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["busy", "empty"]


def test_leftovers_of_killed_creations_are_removed_when_old(tmp_path: Path) -> None:
    old, young = tmp_path / ".r.creating-1-aa", tmp_path / ".r.creating-2-bb"
    for p in (old, young):
        (p / "samples").mkdir(parents=True)
    os.utime(old, (time.time() - 3600, time.time() - 3600))
    RunFolder.create(tmp_path / "r", {}).close()
    assert not old.exists() and young.exists()  # a young one may be a creation under way


def test_the_commit_record_names_sizes_hashes_and_the_run(tmp_path: Path) -> None:
    explore(small(), out=tmp_path / "r")
    run = RunFolder.open(tmp_path / "r")
    progress = json.loads((tmp_path / "r" / "progress.json").read_text())
    config = json.loads((tmp_path / "r" / "config.json").read_text())
    assert len(config["run_id"]) == 32 and progress["run_id"] == config["run_id"] == run.run_id
    for c in progress["chunks"]:
        data = run.chunk_path(c["start"], c["stop"]).read_bytes()
        assert c["bytes"] == len(data) and c["sha256"] == sha256(data)
        with np.load(run.chunk_path(c["start"], c["stop"])) as npz:
            assert str(npz["run_id"]) == run.run_id
    for c in progress["checkpoints"]:
        data = run.checkpoint_path(c["samples"]).read_bytes()
        assert c["bytes"] == len(data) and c["sha256"] == sha256(data)
        with np.load(run.checkpoint_path(c["samples"])) as npz:
            assert str(npz["run_id"]) == run.run_id
    assert "run_id" not in run.checkpoint() and "run_id" not in next(run.iter_chunks())
    # the learning curve is committed with the samples; metrics.json keeps the throughput and a copy
    assert [e["samples"] for e in progress["evaluations"]] == [500, 1000, 1500, 2000]
    metrics = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert metrics["evaluations"] == progress["evaluations"] and metrics["throughput"]["samples"] == 2000
    (tmp_path / "r" / "metrics.json").unlink()
    assert RunFolder.open(tmp_path / "r").metrics()["evaluations"] == progress["evaluations"]


def test_metrics_json_of_wrong_types_is_named(tmp_path: Path) -> None:
    explore(small(samples=500), out=tmp_path / "r")
    (tmp_path / "r" / "metrics.json").write_text(json.dumps({"evaluations": {"samples": "x"}}))
    with pytest.raises(CorruptRun, match="metrics.json"):
        RunFolder.open(tmp_path / "r").metrics()
    (tmp_path / "r" / "progress.json").write_text(
        json.dumps({"samples": 0, "chunks": [[0, "a"]], "checkpoints": []})
    )
    with pytest.raises(CorruptRun, match=r"progress.json: chunks\[0\]"):
        RunFolder.open(tmp_path / "r")


def as_old_folder(path: Path) -> None:
    """Rewrite a run folder as an older gbds wrote it: [start, stop] chunks, bare checkpoint counts, no
    run id, the learning curve in metrics.json only."""
    progress = json.loads((path / "progress.json").read_text())
    old = {
        "samples": progress["samples"],
        "chunks": [[c["start"], c["stop"]] for c in progress["chunks"]],
        "checkpoints": [c["samples"] for c in progress["checkpoints"]],
    }
    (path / "progress.json").write_text(json.dumps(old))
    config = json.loads((path / "config.json").read_text())
    del config["run_id"]
    (path / "config.json").write_text(json.dumps(config))
    for f in [*(path / "samples").glob("*.npz"), *(path / "checkpoints").glob("*.npz")]:
        with np.load(f) as npz:
            arrays = {k: npz[k] for k in npz.files if k != "run_id"}
        f.write_bytes(_io.npz_bytes(arrays))


def test_a_folder_of_an_older_gbds_is_read_and_resumed(tmp_path: Path) -> None:
    explore(small(samples=3000), out=tmp_path / "full")
    explore(small(samples=2000), out=tmp_path / "old")
    as_old_folder(tmp_path / "old")
    run = RunFolder.open(tmp_path / "old")
    assert run.run_id is None and run.n_samples == 2000
    run.verify()  # complete archives of the right columns: all an old record can tell
    full = RunFolder.open(tmp_path / "full")
    assert np.array_equal(run.samples()["q"], full.samples(stop=2000)["q"])
    assert [e["samples"] for e in run.metrics()["evaluations"]] == [500, 1000, 1500, 2000]
    resume(tmp_path / "old", samples=3000)
    run = RunFolder.open(tmp_path / "old")
    assert run.run_id is not None  # given an id when first written again; new records in the new format
    assert isinstance(run.progress["chunks"][0], list) and isinstance(run.progress["chunks"][-1], dict)
    for key in ("q", "x"):
        assert np.array_equal(run.samples()[key], full.samples()[key])
    assert run.metrics()["evaluations"] == full.metrics()["evaluations"]


def test_a_full_disk_names_the_file_and_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "file.bin"
    path.write_bytes(b"old")

    def no_space(fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(_io.os, "fsync", no_space)
    with pytest.raises(DiskFull, match=r"no space left to write .*file\.bin: it needs 5\.0 kB, .* are free"):
        _io.atomic_write_bytes(path, b"x" * 5000)
    assert path.read_bytes() == b"old" and not list(tmp_path.glob("*.tmp"))
    assert isinstance(DiskFull("x"), OSError)


def test_a_run_on_a_full_disk_resumes_once_space_is_freed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    explore(small(), out=tmp_path / "full")
    real_create = _io._create_exclusive

    def filling(tmp: Path) -> int:
        if tmp.name.startswith("0000001000-"):  # the disk is full at the third chunk
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_create(tmp)

    monkeypatch.setattr(_io, "_create_exclusive", filling)
    with pytest.raises(DiskFull, match="0000001000-"):
        explore(small(), out=tmp_path / "r")
    assert not list((tmp_path / "r").rglob("*.tmp"))
    monkeypatch.undo()
    resume(tmp_path / "r")
    a, b = RunFolder.open(tmp_path / "full"), RunFolder.open(tmp_path / "r")
    for key in ("q", "x", "weight"):
        assert np.array_equal(a.samples()[key], b.samples()[key])
    assert a.metrics()["evaluations"] == b.metrics()["evaluations"]


def test_a_run_too_large_for_the_disk_is_refused_before_it_starts(tmp_path: Path) -> None:
    assert bytes_per_sample(9, 3) == 4 * (9 + 3 + 3 + 1) + 1
    config = small(samples=10**12, checkpoint_every=10**6, eval_every=10**6)
    with pytest.raises(DiskFull, match=r"the run needs at least 6[45]\.\d TB on the disk of .* are free"):
        explore(config, out=tmp_path / "huge")
    assert not (tmp_path / "huge").exists()
    # the estimate is a lower bound of what a run writes
    explore(small(), out=tmp_path / "r")
    written = sum(f.stat().st_size for f in (tmp_path / "r" / "samples").iterdir())
    estimate = estimate_bytes(small(), build_robot(small()))
    assert 0.9 * written < estimate <= written
    assert estimate_bytes(dataclasses.replace(small(), samples=4000), build_robot(small())) > estimate


def test_writes_never_follow_a_planted_link(tmp_path: Path) -> None:
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    explore(small(samples=1000), out=tmp_path / "r")
    for name in ("progress.json.tmp", "config.json.tmp", "metrics.json.tmp"):
        (tmp_path / "r" / name).symlink_to(victim)
    resume(tmp_path / "r", samples=2000)  # rewrites config.json, progress.json and metrics.json
    model = tmp_path / "MODEL.npz"
    (tmp_path / "MODEL.npz.tmp").symlink_to(victim)
    _io.atomic_write_bytes(model, b"model")
    link = tmp_path / "link.bin"
    link.symlink_to(victim)
    _io.atomic_write_bytes(link, b"new")  # the link is replaced, not its target
    assert victim.read_text() == "precious" and model.read_bytes() == b"model" and link.read_bytes() == b"new"
    assert not link.is_symlink() and not list(tmp_path.rglob("*.tmp"))
    lock = tmp_path / "r" / "lock"
    lock.unlink()
    lock.symlink_to(victim)
    with pytest.raises(RunError, match=r"lock is a symbolic link: gbds never writes through one"):
        resume(tmp_path / "r", samples=3000)
    lock.unlink()
    os.link(victim, lock)  # a hard link: truncating it would truncate the victim
    with pytest.raises(RunError, match=r"lock is not a plain file of its own"):
        resume(tmp_path / "r", samples=3000)
    assert victim.read_text() == "precious"


def test_an_edited_config_or_copy_is_refused_naming_the_file(tmp_path: Path) -> None:
    from gbds.analysis.report import evaluate_run

    explore(small(samples=1000), out=tmp_path / "ref")
    progress = json.loads((tmp_path / "ref" / "progress.json").read_text())
    assert sorted(progress["files"]) == ["config.json", "robot.urdf"]
    edits = {
        "config.json": lambda text: json.dumps({**json.loads(text), "sigma": 0.5}),
        "robot.urdf": lambda text: text.replace("<robot", "<robot ", 1),
    }
    for name, edit in edits.items():
        folder = tmp_path / name
        shutil.copytree(tmp_path / "ref", folder)
        text = (folder / name).read_text()
        assert edit(text) != text
        (folder / name).write_text(edit(text))
        message = rf"{name.replace('.', '[.]')} has changed since the run wrote it"
        with pytest.raises(CorruptRun, match=message):
            RunFolder.open(folder)
        with pytest.raises(CorruptRun, match=message):
            resume(folder, samples=2000)
        with pytest.raises(CorruptRun, match=message):
            evaluate_run(folder, workspace=False)
        (folder / name).write_text(text)
        assert RunFolder.open(folder).n_samples == 1000  # as it was: it opens again
    (tmp_path / "ref" / "robot.urdf").rename(tmp_path / "ref" / "robot.bak")
    (tmp_path / "ref" / "robot.urdf").symlink_to(tmp_path / "ref" / "robot.bak")
    with pytest.raises(CorruptRun, match=r"robot\.urdf is a symbolic link: .* gbds does not follow"):
        RunFolder.open(tmp_path / "ref")


def killed_at_config(original: Callable[[Path, bytes], None], written: bool) -> Callable[[Path, bytes], None]:
    """``atomic_write_bytes`` that ends the process at the write of config.json (after it, if ``written``)."""

    def write(path: Path, data: bytes) -> None:
        if path.name == "config.json":
            if written:
                original(path, data)
            raise KeyboardInterrupt  # the process ends here: no later write
        original(path, data)

    return write


def test_a_kill_while_config_json_is_rewritten_leaves_a_folder_that_opens(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An extension from 1200 (its curve has a point at 1200, off the longer run's grid) killed before or
    after the config's rewrite: the folder opens, and the run ends as the one made with 2000."""
    explore(small(), out=tmp_path / "full")
    for written in (False, True):
        out = tmp_path / str(written)
        explore(small(samples=1200), out=out)
        monkeypatch.setattr(_io, "atomic_write_bytes", killed_at_config(_io.atomic_write_bytes, written))
        with pytest.raises(KeyboardInterrupt):
            resume(out, samples=2000)
        monkeypatch.undo()
        run = RunFolder.open(out)  # the record names the config's next SHA-256 as pending
        assert json.loads((out / "progress.json").read_text())["pending"]
        assert json.loads((out / "config.json").read_text())["samples"] == (2000 if written else 1200)
        assert [e["samples"] for e in run.evaluations] == [500, 1000, 1200]
        resume(out, samples=2000)
        a, b = RunFolder.open(tmp_path / "full"), RunFolder.open(out)
        assert a.evaluations == b.evaluations and a.checkpoints == b.checkpoints and a.chunks == b.chunks
        assert "pending" not in json.loads((out / "progress.json").read_text())
