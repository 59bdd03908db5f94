"""The run folder on disk: config, samples, checkpoints and the learning curve, every write atomic.

Layout of a run folder::

    config.json                 what was run, enough to run it again (human-readable), with its run_id
    progress.json               the commit record: samples done, each chunk's and checkpoint's size and
                                SHA-256, the learning curve, the SHA-256 of config.json and of every
                                copy (see :mod:`gbds.runs.records`)
    samples/S-E.npz             samples S..E-1: q (N,n), x (N,k), x_star (N,k), weight (N,), event (N,)
    checkpoints/N.npz           the whole state after N samples: learner, noise, explorer, random generator
    metrics.json                the throughput, and a copy of the learning curve
    robot.urdf, targets/        the run's own copies of its robot and target files (gbds.runs.copies)
    lock                        the writer's lock (gbds.runs.lock), with its pid

A file is written to ``NAME.tmp``, flushed to disk and renamed over ``NAME``; ``progress.json`` is written
last, so a run killed at any moment leaves a folder whose ``progress.json`` names only complete files; a
new folder appears complete or not at all (:mod:`gbds.runs.creation`). One process writes a folder at a
time: ``create`` and ``open(write=True)`` hold its lock until :meth:`RunFolder.close`. The end of a run is
one commit: ``metrics.json`` is written just before the last record. A reader of a run being written
holds the checkpoints of the record it read open (a writer's pruning does not take them away) and reads
the record again while a commit makes what it read inconsistent: it sees one commit, never a live run as
broken.
"""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds import _io
from gbds.exceptions import CorruptRun, RunError
from gbds.runs.creation import new_folder, remove_leftovers
from gbds.runs.lock import FolderLock, is_locked
from gbds.runs.records import (
    Checkpoint,
    Chunk,
    check_evaluations,
    check_files,
    check_size,
    current_files,
    parse_files,
    parse_progress,
    read_json,
    read_metrics,
    read_npz,
    sha256,
    with_run_id,
)

__all__ = ["SAMPLE_COLUMNS", "RunFolder"]

#: Reads of a live run's commit record before a reader reports it inconsistent (about half a second).
SNAPSHOT_TRIES = 10
#: The per-sample columns of a chunk; ``event`` holds the explorer's EVENT_* flags.
SAMPLE_COLUMNS = ("q", "x", "x_star", "weight", "event")


class RunFolder:
    """One run's folder. ``create`` starts a new one, ``open`` reads (and, with ``write``, resumes) one.

    Args:
        path: the folder.
        config: what its ``config.json`` holds.
        progress: what its ``progress.json`` holds.
        lock: the folder's lock, when this object is its writer.
    """

    def __init__(
        self, path: Path, config: dict[str, Any], progress: dict[str, Any], lock: FolderLock | None = None
    ) -> None:
        self.path = path
        self.config = config
        self.progress = progress
        self._lock = lock
        self._chunks, self._checkpoints, self._evaluations = parse_progress(config, progress, path)
        self._files, self._pending = parse_files(progress, path / "progress.json")
        self._held: dict[int, int] = {}  # a reader's open checkpoints, by sample count

    # -- opening --------------------------------------------------------------------------------------
    @classmethod
    def create(
        cls, path: str | Path, config: dict[str, Any], files: Mapping[str, bytes] | None = None
    ) -> RunFolder:
        """A new run folder, built in a hidden sibling and renamed into place; its lock is held.

        Args:
            path: the folder (it must not exist, or be an empty folder).
            config: what ``config.json`` holds; a ``run_id`` (uuid4 hex) is added unless it has one.
            files: further files by path relative to the folder (the run's copies), written before it
                appears.

        Returns:
            The run folder, with no samples yet, holding its lock until :meth:`close`.
        """
        path = Path(path)
        config, progress, lock = new_folder(path, config, files or {})
        return cls(path, config, progress, lock)

    @classmethod
    def open(cls, path: str | Path, write: bool = False) -> RunFolder:
        """An existing run folder, checked: :class:`CorruptRun` names what is missing or inconsistent.

        Args:
            path: the folder.
            write: take the folder's lock, to continue the run (:class:`~gbds.exceptions.RunLocked`
                names the pid of a live writer); release it with :meth:`close`.

        Returns:
            The run folder.
        """
        path = Path(path)
        if not path.is_dir():
            raise RunError(f"no run folder at {path}")
        if not (path / "config.json").is_file():
            raise CorruptRun(f"{path} is not a run folder: config.json is missing")
        lock = FolderLock.acquire(path) if write else None
        if lock is not None:
            remove_leftovers(path)
        try:
            run = cls._snapshot(path, lock)
            if write and run.run_id is None:  # a run folder of an older gbds: it gets an id now
                run.update_config(run_id=uuid.uuid4().hex)
        except BaseException:
            if lock is not None:
                lock.release()
            raise
        return run

    @classmethod
    def _snapshot(cls, path: Path, lock: FolderLock | None) -> RunFolder:
        """The folder as one commit record names it, checked; a reader holds its checkpoints open, so
        that a live writer's pruning does not take them away, and reads again while a live writer's
        commit makes what it read inconsistent (a moment: a commit is a few renames)."""
        for attempt in range(SNAPSHOT_TRIES):
            config = read_json(path / "config.json")
            progress = read_json(path / "progress.json")
            if not isinstance(config, dict) or not isinstance(progress, dict):
                raise CorruptRun(f"{path}: config.json and progress.json must hold JSON objects")
            run = cls(path, config, progress, lock)
            try:
                if lock is None:
                    run._hold()
                run._check()
                return run
            except CorruptRun:
                run._let_go()
                if lock is not None or attempt == SNAPSHOT_TRIES - 1 or not is_locked(path):
                    raise
            time.sleep(0.01 * (attempt + 1))
        raise AssertionError("unreachable")  # pragma: no cover

    def _hold(self) -> None:
        """Open the recorded checkpoints (a reader's snapshot of them)."""
        for n in self._checkpoints:
            path = self.checkpoint_path(n)
            try:
                self._held[n] = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
            except FileNotFoundError:
                raise CorruptRun(f"{self.path}: checkpoint {path.name} is missing") from None
            except OSError as exc:
                raise CorruptRun(f"cannot read {path}: {exc.strerror}") from None

    def _let_go(self) -> None:
        held = getattr(self, "_held", {})
        while held:
            os.close(held.popitem()[1])

    def _check(self) -> None:
        """The record is consistent, every file it names is there with its recorded size, and
        ``config.json`` and the copies have their recorded SHA-256."""
        if self._files is not None:
            self._files = check_files(self.path, self._files, self._pending)
            self._pending = {}
        end = 0
        for c in self._chunks:
            if c.start != end or c.stop <= c.start:
                raise CorruptRun(f"{self.path}: sample chunks are not contiguous at {c.start}")
            check_size(self.chunk_path(c.start, c.stop), c, self.run_id, "sample file")
            end = c.stop
        if end != self.n_samples:
            raise CorruptRun(f"{self.path}: chunks end at {end} but progress says {self.n_samples}")
        for n, record in self._checkpoints.items():
            check_size(self.checkpoint_path(n), record, self.run_id, "checkpoint", self._held.get(n))

    def close(self) -> None:
        """Release the folder's lock, if this object holds it, and the checkpoints a reader holds open
        (again: nothing happens)."""
        self._let_go()
        lock = getattr(self, "_lock", None)
        if lock is not None:
            lock.release()
            self._lock = None

    def __enter__(self) -> RunFolder:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

    # -- paths and records ----------------------------------------------------------------------------
    def chunk_path(self, start: int, stop: int) -> Path:
        """The file of samples ``start`` .. ``stop`` - 1.

        Args:
            start: the first sample.
            stop: one past the last sample.

        Returns:
            ``samples/START-STOP.npz`` in the folder.
        """
        return self.path / "samples" / f"{start:010d}-{stop:010d}.npz"

    def checkpoint_path(self, n: int) -> Path:
        """The file of the checkpoint after ``n`` samples.

        Args:
            n: the sample count.

        Returns:
            ``checkpoints/N.npz`` in the folder.
        """
        return self.path / "checkpoints" / f"{n:010d}.npz"

    @property
    def run_id(self) -> str | None:
        """The run's id (uuid4 hex); None for a run folder of an older gbds, opened for reading."""
        value = self.config.get("run_id")
        return value if isinstance(value, str) else None

    @property
    def n_samples(self) -> int:
        """Samples committed to disk."""
        return int(self.progress["samples"])

    @property
    def checkpoints(self) -> list[int]:
        """Sample counts with a saved checkpoint, ascending."""
        return sorted(self._checkpoints)

    @property
    def chunks(self) -> list[tuple[int, int]]:
        """The committed sample chunks as (start, stop), in order."""
        return [(c.start, c.stop) for c in self._chunks]

    @property
    def evaluations(self) -> list[dict[str, Any]]:
        """The learning curve as committed with the samples (older run folders: from ``metrics.json``)."""
        if self._evaluations is not None:
            return list(self._evaluations)
        return list(self._metrics_file().get("evaluations", []))

    # -- writing --------------------------------------------------------------------------------------
    def _writer(self) -> None:
        if self._lock is None:
            raise RunError(
                f"{self.path} was opened for reading: RunFolder.open(path, write=True) to write it"
            )

    def _commit(
        self,
        n: int,
        chunks: list[Chunk],
        checkpoints: dict[int, Checkpoint],
        evaluations: list[Any],
        pending: Mapping[str, str] | None = None,
    ) -> None:
        """Write the commit record ``progress.json`` (the one write that makes the others count)."""
        progress: dict[str, Any] = {
            "format": 2,
            "run_id": self.run_id,
            "samples": n,
            "chunks": [c.to_json() for c in chunks],
            "checkpoints": [checkpoints[k].to_json() for k in sorted(checkpoints)],
            "evaluations": list(evaluations),
        }
        if self._files is None:  # a run folder of an older gbds: its files recorded as they are now
            self._files = current_files(self.path)
        progress["files"] = dict(self._files)
        if pending:
            progress["pending"] = dict(pending)
        _io.atomic_write_json(self.path / "progress.json", progress)
        self.progress, self._chunks, self._checkpoints = progress, chunks, checkpoints
        self._evaluations = progress["evaluations"]

    def _write_npz(self, path: Path, arrays: Mapping[str, NDArray[Any]]) -> tuple[int, str]:
        data = _io.npz_bytes(with_run_id(arrays, str(self.run_id)))
        _io.atomic_write_bytes(path, data)
        return len(data), sha256(data)

    def commit(
        self,
        samples: Mapping[str, NDArray[Any]],
        checkpoint: Mapping[str, NDArray[Any]] | None,
        drop_checkpoints: tuple[int, ...] = (),
        evaluations: list[dict[str, Any]] | None = None,
        metrics: Mapping[str, Any] | None = None,
    ) -> None:
        """Append a chunk of samples and, optionally, the checkpoint after it; then record both.

        Args:
            samples: the new samples by column (:data:`SAMPLE_COLUMNS`), each (N, ...).
            checkpoint: the loop's state after them, or None.
            drop_checkpoints: sample counts whose checkpoints are deleted once the new record is on disk
                (resume points no longer needed).
            evaluations: the learning curve so far, committed in the same record (None: unchanged).
            metrics: entries of ``metrics.json`` to set before the record is written (the end of a run,
                so that it is one commit: a kill before the record redoes the block, metrics included).
        """
        self._writer()
        start = self.n_samples
        n = len(samples["weight"])
        stop = start + n
        chunks = list(self._chunks)
        if n:
            size, digest = self._write_npz(self.chunk_path(start, stop), samples)
            chunks.append(Chunk(start, stop, size, digest))
        checkpoints = {k: v for k, v in self._checkpoints.items() if k not in drop_checkpoints}
        if checkpoint is not None:
            size, digest = self._write_npz(self.checkpoint_path(stop), checkpoint)
            checkpoints[stop] = Checkpoint(stop, size, digest)
        curve = self.evaluations if evaluations is None else evaluations
        if metrics is not None:
            self._write_metrics({**metrics, "evaluations": curve})
        self._commit(stop, chunks, checkpoints, curve)
        for c in drop_checkpoints:
            if c != stop:
                self.checkpoint_path(c).unlink(missing_ok=True)

    def leftovers(self) -> list[Path]:
        """What a writer killed after a commit left behind: sample and checkpoint files the record does not
        name (a superseded checkpoint not yet pruned), and temporary files.

        Returns:
            The files, none of which a reader of the record reads.
        """
        keep = {self.chunk_path(c.start, c.stop).name for c in self._chunks}
        keep |= {self.checkpoint_path(k).name for k in self._checkpoints}
        files = [*(self.path / "samples").glob("*.npz"), *(self.path / "checkpoints").glob("*.npz")]
        return [f for f in files if f.name not in keep] + sorted(self.path.rglob("*.tmp"))

    def finished(self, samples: int) -> bool:
        """Whether the run has ended with ``samples`` samples: all of them committed, its metrics written
        and nothing left behind (else :func:`~gbds.runs.run.resume` completes it).

        Args:
            samples: the run's sample count.

        Returns:
            True when there is nothing to do.
        """
        return self.n_samples >= samples and "throughput" in self._metrics_file() and not self.leftovers()

    def truncate(self, n: int) -> None:
        """Forget every sample, checkpoint and evaluation after sample ``n``, to resume from there.

        Args:
            n: a checkpoint's sample count (or 0).
        """
        self._writer()
        if n not in self._checkpoints and n != 0:
            raise CorruptRun(f"{self.path}: no checkpoint at {n} to resume from")
        chunks = [c for c in self._chunks if c.stop <= n]
        if (chunks[-1].stop if chunks else 0) != n:
            raise CorruptRun(f"{self.path}: checkpoint {n} does not fall on a sample chunk boundary")
        checkpoints = {k: v for k, v in self._checkpoints.items() if k <= n}
        self._commit(n, chunks, checkpoints, [e for e in self.evaluations if e["samples"] <= n])
        for f in self.leftovers():
            f.unlink()

    def _recommit(self, pending: Mapping[str, str] | None = None) -> None:
        """Write the commit record again as it is (with a new ``files`` or ``pending`` record)."""
        self._commit(self.n_samples, self._chunks, self._checkpoints, self.evaluations, pending)

    def update_config(self, **changes: Any) -> None:
        """Set entries of ``config.json`` (a larger sample budget when a run is extended), atomically,
        and record its new SHA-256: named as pending before the write, as the file's after it.

        Args:
            changes: the keys to set and their JSON-ready values.
        """
        self._writer()
        config = {**self.config, **changes}
        text = _io.json_bytes(config)
        digest = sha256(text)
        if self._files is not None:
            self._recommit(pending={"config.json": digest})
        _io.atomic_write_bytes(self.path / "config.json", text)
        self.config = config
        if self._files is not None:
            self._files["config.json"] = digest
            self._recommit()

    # -- reading --------------------------------------------------------------------------------------
    def _chunk(self, c: Chunk) -> dict[str, NDArray[Any]]:
        path = self.chunk_path(c.start, c.stop)
        chunk = read_npz(path, c.size, c.sha256, self.run_id)
        missing = [k for k in SAMPLE_COLUMNS if k not in chunk]
        if missing or any(len(chunk[k]) != c.stop - c.start for k in SAMPLE_COLUMNS):
            raise CorruptRun(f"run file corrupt: {path} has wrong columns or lengths")
        return {k: chunk[k] for k in SAMPLE_COLUMNS}

    def iter_chunks(self) -> Iterator[dict[str, NDArray[Any]]]:
        """The committed sample chunks in order, each checked (size, SHA-256, run id, columns).

        Yields:
            Each chunk as a dict of the sample columns.
        """
        for c in self._chunks:
            yield self._chunk(c)

    def samples(self, stop: int | None = None) -> dict[str, NDArray[Any]]:
        """The committed samples as one dict of arrays.

        Args:
            stop: only the first ``stop`` samples (default: all).

        Returns:
            The sample columns: q (N, n), x (N, k), x_star (N, k), weight (N,), event (N,).
        """
        parts = list(self.iter_chunks())
        if not parts:
            raise CorruptRun(f"{self.path}: the run has no samples yet")
        out = {c: np.concatenate([p[c] for p in parts]) for c in SAMPLE_COLUMNS}
        return out if stop is None else {c: v[:stop] for c, v in out.items()}

    def checkpoint(self, n: int | None = None) -> dict[str, NDArray[Any]]:
        """A checkpoint, checked (size, SHA-256, run id).

        Args:
            n: its sample count (default: the last checkpoint).

        Returns:
            The loop's state after ``n`` samples.
        """
        cps = self.checkpoints
        if not cps:
            raise CorruptRun(f"{self.path}: the run has no checkpoint")
        if n is None:
            n = cps[-1]
        if n not in cps:
            raise RunError(f"{self.path}: no checkpoint at {n} samples; checkpoints: {cps}")
        record = self._checkpoints[n]
        path = self.checkpoint_path(n)
        return read_npz(path, record.size, record.sha256, self.run_id, self._held.get(n))

    def verify(self) -> None:
        """Check every recorded chunk and checkpoint: its size, SHA-256 and run id (a run folder of an
        older gbds records none: its files are checked for being complete archives only).

        Raises:
            ForeignFile: a file belongs to another run; the message names it.
            CorruptRun: a file is missing, truncated, changed or unreadable; the message names it.
        """
        self._check()
        for c in self._chunks:
            self._chunk(c)
        for n in self.checkpoints:
            self.checkpoint(n)

    # -- metrics --------------------------------------------------------------------------------------
    def _metrics_file(self) -> dict[str, Any]:
        return read_metrics(self.path / "metrics.json")

    def metrics(self) -> dict[str, Any]:
        """The run's metrics: the learning curve (``evaluations``, from the commit record) and the
        throughput (``metrics.json``).

        Returns:
            Its object; ``{"evaluations": []}`` before the first evaluation.
        """
        data = self._metrics_file()
        data["evaluations"] = self.evaluations
        return data

    def update_metrics(self, **entries: Any) -> None:
        """Set entries of ``metrics.json``, atomically; a learning curve (``evaluations``) is committed to
        ``progress.json`` first, the place it is read from.

        Args:
            entries: the keys to set and their JSON-ready values.
        """
        self._writer()
        if "evaluations" in entries:
            curve = check_evaluations(list(entries["evaluations"]), self.path / "metrics.json")
            if curve != self._evaluations:
                self._commit(self.n_samples, self._chunks, self._checkpoints, curve)
        self._write_metrics(entries)

    def _write_metrics(self, entries: Mapping[str, Any]) -> None:
        data = self._metrics_file()
        data.update(entries)
        _io.atomic_write_json(self.path / "metrics.json", data)
