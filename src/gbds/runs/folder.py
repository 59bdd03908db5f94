"""The run folder on disk: config, samples, checkpoints and metrics, every write atomic.

Layout of a run folder::

    config.json                 what was run, enough to run it again (human-readable)
    progress.json               samples done, sample chunks and checkpoints written (the commit record)
    samples/S-E.npz             samples S..E-1: q (N,n), x (N,k), x_star (N,k), weight (N,), event (N,)
    checkpoints/N.npz           the whole state after N samples: learner, noise, explorer, random generator
    metrics.json                evaluations and throughput, appended by run and evaluate

A file is written to ``NAME.tmp``, flushed to disk and renamed over ``NAME``; ``progress.json`` is written
last, so a run killed at any moment leaves a folder whose ``progress.json`` names only complete files.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._io import atomic_write_bytes, atomic_write_json, npz_bytes
from gbds.exceptions import CorruptRun, RunError

__all__ = ["SAMPLE_COLUMNS", "RunFolder"]

#: The per-sample columns of a chunk; ``event`` holds the explorer's EVENT_* flags.
SAMPLE_COLUMNS = ("q", "x", "x_star", "weight", "event")


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CorruptRun(f"{path.parent} is not a run folder: {path.name} is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CorruptRun(f"{path} is unreadable or not JSON: {exc}") from None


def _read_npz(path: Path) -> dict[str, NDArray[Any]]:
    try:
        with np.load(path, allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except FileNotFoundError:
        raise CorruptRun(f"run file missing: {path}") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise CorruptRun(f"run file corrupt: {path}: {exc}") from None


class RunFolder:
    """One run's folder. ``create`` starts a new one, ``open`` reads (and resumes) an existing one."""

    def __init__(self, path: Path, config: dict[str, Any], progress: dict[str, Any]) -> None:
        self.path = path
        self.config = config
        self.progress = progress

    # -- opening --------------------------------------------------------------------------------------
    @classmethod
    def create(cls, path: str | Path, config: dict[str, Any]) -> RunFolder:
        """A new run folder.

        Args:
            path: the folder (created; it must not hold a run already).
            config: what ``config.json`` holds.

        Returns:
            The run folder, with no samples yet.
        """
        path = Path(path)
        if (path / "config.json").exists():
            raise RunError(f"{path} already holds a run: use --resume to continue it, or another --out")
        try:
            (path / "samples").mkdir(parents=True, exist_ok=True)
            (path / "checkpoints").mkdir(exist_ok=True)
        except OSError as exc:
            raise RunError(f"cannot create the run folder {path}: {exc}") from None
        progress: dict[str, Any] = {"samples": 0, "chunks": [], "checkpoints": []}
        atomic_write_json(path / "config.json", config)
        atomic_write_json(path / "progress.json", progress)
        return cls(path, config, progress)

    @classmethod
    def open(cls, path: str | Path) -> RunFolder:
        """An existing run folder, checked: :class:`CorruptRun` names what is missing or inconsistent.

        Args:
            path: the folder.

        Returns:
            The run folder.
        """
        path = Path(path)
        if not path.is_dir():
            raise RunError(f"no run folder at {path}")
        config = _read_json(path / "config.json")
        progress = _read_json(path / "progress.json")
        if not isinstance(config, dict) or not isinstance(progress, dict):
            raise CorruptRun(f"{path}: config.json and progress.json must hold JSON objects")
        for key in ("samples", "chunks", "checkpoints"):
            if key not in progress:
                raise CorruptRun(f"{path / 'progress.json'} lacks {key!r}")
        run = cls(path, config, progress)
        run._check()
        return run

    def _check(self) -> None:
        end = 0
        for start, stop in self.progress["chunks"]:
            if start != end or stop <= start:
                raise CorruptRun(f"{self.path}: sample chunks are not contiguous at {start}")
            if not self.chunk_path(start, stop).is_file():
                raise CorruptRun(f"{self.path}: sample file {self.chunk_path(start, stop).name} is missing")
            end = stop
        if end != self.progress["samples"]:
            raise CorruptRun(f"{self.path}: chunks end at {end} but progress says {self.progress['samples']}")
        for n in self.progress["checkpoints"]:
            if not self.checkpoint_path(n).is_file():
                raise CorruptRun(f"{self.path}: checkpoint {self.checkpoint_path(n).name} is missing")

    # -- paths ----------------------------------------------------------------------------------------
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
    def n_samples(self) -> int:
        """Samples committed to disk."""
        return int(self.progress["samples"])

    @property
    def checkpoints(self) -> list[int]:
        """Sample counts with a saved checkpoint, ascending."""
        return sorted(int(n) for n in self.progress["checkpoints"])

    # -- writing --------------------------------------------------------------------------------------
    def commit(
        self,
        samples: Mapping[str, NDArray[Any]],
        checkpoint: Mapping[str, NDArray[Any]] | None,
        drop_checkpoints: tuple[int, ...] = (),
    ) -> None:
        """Append a chunk of samples and, optionally, the checkpoint after it; then record both.

        Args:
            samples: the new samples by column (:data:`SAMPLE_COLUMNS`), each (N, ...).
            checkpoint: the loop's state after them, or None.
            drop_checkpoints: sample counts whose checkpoints are deleted once the new record is on disk
                (resume points no longer needed).
        """
        start = self.n_samples
        n = len(samples["weight"])
        stop = start + n
        if n:
            atomic_write_bytes(self.chunk_path(start, stop), npz_bytes(samples))
        progress: dict[str, Any] = {
            "samples": stop,
            "chunks": [*self.progress["chunks"], *([[start, stop]] if n else [])],
            "checkpoints": [c for c in self.progress["checkpoints"] if c not in drop_checkpoints],
        }
        if checkpoint is not None:
            atomic_write_bytes(self.checkpoint_path(stop), npz_bytes(checkpoint))
            if stop not in progress["checkpoints"]:
                progress["checkpoints"].append(stop)
        atomic_write_json(self.path / "progress.json", progress)
        self.progress = progress
        for c in drop_checkpoints:
            if c != stop:
                self.checkpoint_path(c).unlink(missing_ok=True)

    def truncate(self, n: int) -> None:
        """Forget every sample and checkpoint after sample ``n``, to resume from there.

        Args:
            n: a checkpoint's sample count (or 0).
        """
        if n not in self.checkpoints and n != 0:
            raise CorruptRun(f"{self.path}: no checkpoint at {n} to resume from")
        chunks = [c for c in self.progress["chunks"] if c[1] <= n]
        if (chunks[-1][1] if chunks else 0) != n:
            raise CorruptRun(f"{self.path}: checkpoint {n} does not fall on a sample chunk boundary")
        progress: dict[str, Any] = {
            "samples": n,
            "chunks": chunks,
            "checkpoints": [c for c in self.progress["checkpoints"] if c <= n],
        }
        atomic_write_json(self.path / "progress.json", progress)
        self.progress = progress
        for f in (self.path / "samples").glob("*.npz"):
            if [int(v) for v in f.stem.split("-")] not in chunks:
                f.unlink()
        for f in (self.path / "checkpoints").glob("*.npz"):
            if int(f.stem) not in progress["checkpoints"]:
                f.unlink()
        for f in self.path.rglob("*.tmp"):
            f.unlink()

    # -- reading --------------------------------------------------------------------------------------
    def iter_chunks(self) -> Iterator[dict[str, NDArray[Any]]]:
        """The committed sample chunks in order.

        Yields:
            Each chunk as a dict of the sample columns.
        """
        for start, stop in self.progress["chunks"]:
            chunk = _read_npz(self.chunk_path(start, stop))
            missing = [c for c in SAMPLE_COLUMNS if c not in chunk]
            if missing or any(len(chunk[c]) != stop - start for c in SAMPLE_COLUMNS if c in chunk):
                raise CorruptRun(f"{self.chunk_path(start, stop)}: wrong columns or lengths")
            yield chunk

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
        """A checkpoint.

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
        return _read_npz(self.checkpoint_path(n))

    # -- metrics --------------------------------------------------------------------------------------
    def metrics(self) -> dict[str, Any]:
        """The run's ``metrics.json``: the learning curve (``evaluations``) and the throughput.

        Returns:
            Its object, or an empty dict before the first write.
        """
        path = self.path / "metrics.json"
        if not path.exists():
            return {}
        data = _read_json(path)
        if not isinstance(data, dict):
            raise CorruptRun(f"{path} must hold a JSON object")
        return data

    def update_metrics(self, **entries: Any) -> None:
        """Set entries of ``metrics.json``, atomically.

        Args:
            entries: the keys to set and their JSON-ready values.
        """
        data = self.metrics()
        data.update(entries)
        atomic_write_json(self.path / "metrics.json", data)
