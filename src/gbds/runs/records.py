"""The commit record of a run folder (``progress.json``) and the checked reading of the files it names.

``progress.json`` records, with the run's id, every sample chunk as ``{"start", "stop", "bytes",
"sha256"}``, every checkpoint as ``{"samples", "bytes", "sha256"}`` and the learning curve
(``evaluations``); each chunk and checkpoint holds the run id too (a 0-d string array ``run_id``). A
reader checks the size, the SHA-256 and the run id of what it reads, and names the file that does not
belong (:class:`~gbds.exceptions.ForeignFile`) or has changed (:class:`~gbds.exceptions.CorruptRun`).

``progress.json`` records too, as ``files``, the SHA-256 of ``config.json`` and of every copy the folder
holds (the robot's URDF, the target files, the collision matrix, the obstacles file and its meshes: every
file but the records, the samples and the checkpoints); a reader refuses a folder where one of them has
changed (:func:`check_files`), naming it. While ``config.json`` is rewritten (a run extended) the record
names its next SHA-256 as ``pending`` too, so that a kill between the two writes leaves a folder that
opens. The record guards against edits and mix-ups, not against a sender who rewrites it as well.

Run folders written before these records (chunks as ``[start, stop]`` pairs, checkpoints as bare counts,
no run id, the learning curve in ``metrics.json`` only, no ``files``) stay readable; their files cannot be
verified beyond being complete archives of the right columns and lengths, and their ``config.json`` and
copies beyond the SHA-256 ``config.json`` gives each copy. Resuming one records its ``files`` as they are
then: from that commit on, an edit is refused.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds.exceptions import CorruptRun, ForeignFile

__all__ = [
    "RECORDS",
    "Checkpoint",
    "Chunk",
    "check_evaluations",
    "check_files",
    "check_size",
    "current_files",
    "parse_checkpoints",
    "parse_chunks",
    "parse_files",
    "parse_progress",
    "read_json",
    "read_metrics",
    "read_npz",
    "sha256",
    "with_run_id",
]


#: The files of a run folder that record it, or lock it: not under the ``files`` record.
RECORDS = ("progress.json", "metrics.json", "lock")
#: The folders of a run's samples and checkpoints, checked by their own records.
_DATA_FOLDERS = ("samples", "checkpoints")


def sha256(data: bytes) -> str:
    """The SHA-256 of ``data``.

    Args:
        data: the bytes.

    Returns:
        The hex digest.
    """
    return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class Chunk:
    """The record of one sample file: samples ``start`` .. ``stop`` - 1; ``size`` [B] and ``sha256`` are
    None in a run folder written before the records had them."""

    start: int
    stop: int
    size: int | None = None
    sha256: str | None = None

    def to_json(self) -> Any:
        """The record as ``progress.json`` holds it.

        Returns:
            ``{"start", "stop", "bytes", "sha256"}``, or ``[start, stop]`` for an old record.
        """
        if self.size is None:
            return [self.start, self.stop]
        return {"start": self.start, "stop": self.stop, "bytes": self.size, "sha256": self.sha256}


@dataclass(frozen=True)
class Checkpoint:
    """The record of one checkpoint file, after ``samples`` samples (``size``, ``sha256`` as for
    :class:`Chunk`)."""

    samples: int
    size: int | None = None
    sha256: str | None = None

    def to_json(self) -> Any:
        """The record as ``progress.json`` holds it.

        Returns:
            ``{"samples", "bytes", "sha256"}``, or the bare count for an old record.
        """
        if self.size is None:
            return self.samples
        return {"samples": self.samples, "bytes": self.size, "sha256": self.sha256}


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _is_digest(value: object) -> bool:
    return isinstance(value, str) and len(value) == 64 and all(c in "0123456789abcdef" for c in value)


def parse_chunks(entries: object, where: Path) -> list[Chunk]:
    """The chunk records of ``progress.json``, checked for types.

    Args:
        entries: its ``chunks`` value.
        where: the ``progress.json`` file, for the message.

    Returns:
        The records in order.
    """
    if not isinstance(entries, list):
        raise CorruptRun(f"{where}: 'chunks' must be a list, got {type(entries).__name__}")
    out = []
    for i, e in enumerate(entries):
        if isinstance(e, list) and len(e) == 2 and all(_is_int(v) for v in e):
            out.append(Chunk(e[0], e[1]))
        elif (
            isinstance(e, dict)
            and all(_is_int(e.get(k)) for k in ("start", "stop", "bytes"))
            and _is_digest(e.get("sha256"))
        ):
            out.append(Chunk(e["start"], e["stop"], e["bytes"], e["sha256"]))
        else:
            raise CorruptRun(
                f"{where}: chunks[{i}] is not a chunk record ({{start, stop, bytes, sha256}}): {e!r}"
            )
    return out


def parse_checkpoints(entries: object, where: Path) -> dict[int, Checkpoint]:
    """The checkpoint records of ``progress.json``, checked for types.

    Args:
        entries: its ``checkpoints`` value.
        where: the ``progress.json`` file, for the message.

    Returns:
        The records by sample count.
    """
    if not isinstance(entries, list):
        raise CorruptRun(f"{where}: 'checkpoints' must be a list, got {type(entries).__name__}")
    out = {}
    for i, e in enumerate(entries):
        if _is_int(e):
            record = Checkpoint(int(e))  # type: ignore[call-overload]
        elif (
            isinstance(e, dict)
            and _is_int(e.get("samples"))
            and _is_int(e.get("bytes"))
            and _is_digest(e.get("sha256"))
        ):
            record = Checkpoint(e["samples"], e["bytes"], e["sha256"])
        else:
            raise CorruptRun(
                f"{where}: checkpoints[{i}] is not a checkpoint record ({{samples, bytes, sha256}}): {e!r}"
            )
        out[record.samples] = record
    return out


def check_evaluations(entries: object, where: Path) -> list[dict[str, Any]]:
    """A learning curve as a file holds it, checked for types.

    Args:
        entries: its ``evaluations`` value.
        where: the file, for the message.

    Returns:
        The entries, each an object with an integer ``samples``.
    """
    if not isinstance(entries, list) or not all(
        isinstance(e, dict) and _is_int(e.get("samples")) for e in entries
    ):
        raise CorruptRun(f"{where}: 'evaluations' must be a list of objects with an integer 'samples'")
    return entries


def parse_progress(
    config: Mapping[str, Any], progress: Mapping[str, Any], folder: Path
) -> tuple[list[Chunk], dict[int, Checkpoint], list[dict[str, Any]] | None]:
    """A run folder's ``progress.json``, checked for types and against its ``config.json``'s run id.

    Args:
        config: what ``config.json`` holds.
        progress: what ``progress.json`` holds.
        folder: the run folder, for the messages.

    Returns:
        The chunk records, the checkpoint records by sample count, and the learning curve (None: an
        older run folder, whose curve is in ``metrics.json`` only).
    """
    where = folder / "progress.json"
    for key in ("samples", "chunks", "checkpoints"):
        if key not in progress:
            raise CorruptRun(f"{where} lacks {key!r}")
    if not _is_int(progress["samples"]):
        raise CorruptRun(f"{where}: 'samples' must be an integer >= 0, got {progress['samples']!r}")
    evaluations = check_evaluations(progress["evaluations"], where) if "evaluations" in progress else None
    own, recorded = config.get("run_id"), progress.get("run_id")
    if own is not None and not isinstance(own, str):
        raise CorruptRun(f"{folder / 'config.json'}: 'run_id' must be a string, got {own!r}")
    if own is not None and recorded is not None and recorded != own:
        raise ForeignFile(f"{where} belongs to another run (run id {recorded}; config.json says {own})")
    return (
        parse_chunks(progress["chunks"], where),
        parse_checkpoints(progress["checkpoints"], where),
        evaluations,
    )


def read_metrics(path: Path) -> dict[str, Any]:
    """A run folder's ``metrics.json``, checked for types.

    Args:
        path: the file.

    Returns:
        Its object (empty when the file does not exist yet).
    """
    if not path.exists():
        return {}
    data = read_json(path)
    if not isinstance(data, dict):
        raise CorruptRun(f"{path} must hold a JSON object")
    if "evaluations" in data:
        check_evaluations(data["evaluations"], path)
    return data


def read_json(path: Path) -> Any:
    """A run folder's JSON file.

    Args:
        path: the file.

    Returns:
        Its content.
    """
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        if path.name == "progress.json" and (path.parent / "config.json").is_file():
            raise CorruptRun(
                f"{path.parent} is an incomplete run folder (progress.json is missing: its creation was "
                "interrupted by an older gbds); remove it and start the run again"
            ) from None
        raise CorruptRun(f"{path.parent} is not a run folder: {path.name} is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CorruptRun(f"{path} is unreadable or not JSON: {exc}") from None
    except RecursionError:  # Python's parser recurses once per level of nesting
        raise CorruptRun(f"{path} is nested too deeply to be a run folder's file") from None


def _load(data: bytes, path: Path) -> dict[str, NDArray[Any]]:
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError, AttributeError):
        raise CorruptRun(
            f"run file corrupt: {path} is not a complete gbds archive (truncated or overwritten)"
        ) from None


def _run_id_of(data: bytes) -> str | None:
    """The run id an archive holds, or None when it has none or cannot be read."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            return str(npz["run_id"][()]) if "run_id" in npz.files else None
    except Exception:  # any damage: the caller reports the file as corrupt
        return None


def read_npz(
    path: Path, size: int | None, digest: str | None, run_id: str | None, fd: int | None = None
) -> dict[str, NDArray[Any]]:
    """A chunk or checkpoint, checked against its record and the run's id.

    Args:
        path: the file.
        size: its recorded size [B] (None: an old record, not verifiable).
        digest: its recorded SHA-256 (None: likewise).
        run_id: the run's id (None: an old run folder).
        fd: a descriptor of the file opened earlier (a reader's snapshot), read instead of ``path``.

    Returns:
        Its arrays, ``run_id`` removed.

    Raises:
        ForeignFile: the file belongs to another run.
        CorruptRun: it is missing, truncated, changed or unreadable.
    """
    try:
        data = path.read_bytes() if fd is None else _read_fd(fd)
    except FileNotFoundError:
        raise CorruptRun(f"run file missing: {path}") from None
    except OSError as exc:
        raise CorruptRun(f"cannot read the run file {path}: {exc.strerror}") from None
    if size is not None and (len(data) != size or sha256(data) != digest):
        other = _run_id_of(data)
        if other is not None and run_id is not None and other != run_id:
            raise ForeignFile(f"{path} belongs to another run (run id {other}; this run is {run_id})")
        if len(data) < size:
            raise CorruptRun(f"run file corrupt: {path} is truncated ({len(data)} of {size} bytes)")
        raise CorruptRun(f"run file corrupt: {path} has changed since the run wrote it (size or SHA-256)")
    arrays = _load(data, path)
    stored = arrays.pop("run_id", None)
    if stored is not None and run_id is not None and str(stored[()]) != run_id:
        raise ForeignFile(f"{path} belongs to another run (run id {stored[()]}; this run is {run_id})")
    return arrays


def _read_fd(fd: int) -> bytes:
    with os.fdopen(os.dup(fd), "rb") as fh:
        fh.seek(0)
        return fh.read()


def with_run_id(arrays: Mapping[str, NDArray[Any]], run_id: str) -> dict[str, NDArray[Any]]:
    """``arrays`` with the run's id, as every chunk and checkpoint stores it.

    Args:
        arrays: the arrays by name.
        run_id: the run's id.

    Returns:
        A new dict with ``run_id`` (a 0-d string array) added.
    """
    return {**arrays, "run_id": np.array(run_id)}


def check_size(
    path: Path, record: Chunk | Checkpoint, run_id: str | None, what: str, fd: int | None = None
) -> None:
    """A recorded file is there with its recorded size (a cheap check; the file is read only when its
    size differs, to tell a file of another run from a damaged one).

    Args:
        path: the file.
        record: its record (an old record has no size: only the file's presence is checked).
        run_id: the run's id.
        what: what it is, for the message ("sample file", "checkpoint").
        fd: a descriptor of the file opened earlier (a reader's snapshot), checked instead of ``path``.
    """
    try:
        actual = path.stat().st_size if fd is None else os.fstat(fd).st_size
    except FileNotFoundError:
        raise CorruptRun(f"{path.parent.parent}: {what} {path.name} is missing") from None
    except OSError as exc:
        raise CorruptRun(f"cannot read {path}: {exc.strerror}") from None
    if record.size is not None and actual != record.size:
        read_npz(path, record.size, record.sha256, run_id, fd)  # raises ForeignFile or CorruptRun
        raise CorruptRun(f"run file corrupt: {path} has changed since the run wrote it")  # pragma: no cover


def parse_files(progress: Mapping[str, Any], where: Path) -> tuple[dict[str, str] | None, dict[str, str]]:
    """The ``files`` record of ``progress.json`` and its ``pending`` entries, checked for types.

    Args:
        progress: what ``progress.json`` holds.
        where: the ``progress.json`` file, for the message.

    Returns:
        The SHA-256 of each covered file by its path in the folder (None: a folder of an older gbds, with
        no record), and the next SHA-256 of the files being rewritten.
    """
    out: list[dict[str, str]] = []
    for key in ("files", "pending"):
        record = progress.get(key, {})
        if not isinstance(record, dict) or not all(
            isinstance(k, str) and _inside(k) and _is_digest(v) for k, v in record.items()
        ):
            raise CorruptRun(f"{where}: {key!r} must map paths inside the folder to SHA-256 digests")
        out.append(record)
    return (out[0] if "files" in progress else None), out[1]


def _inside(rel: str) -> bool:
    """Whether ``rel`` names a file inside the folder (relative, with no ``..``)."""
    parts = Path(rel).parts
    return bool(parts) and not Path(rel).is_absolute() and ".." not in parts


def _read_own(path: Path) -> bytes:
    """A run folder's file, never through a symbolic link (a received folder's link may name any file)."""
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
    with os.fdopen(fd, "rb") as fh:
        return fh.read()


def check_files(folder: Path, files: Mapping[str, str], pending: Mapping[str, str]) -> dict[str, str]:
    """Every file of the ``files`` record is there, a file of the folder's own, with its SHA-256.

    Args:
        folder: the run folder.
        files: the recorded SHA-256 by path in the folder.
        pending: the next SHA-256 of files being rewritten (either is accepted).

    Returns:
        The record as the files are now (a pending SHA-256 where the file holds it).

    Raises:
        CorruptRun: a file is missing, a link, or has changed; the message names it.
    """
    now = {}
    for rel, digest in files.items():
        path = folder / rel
        try:
            actual = sha256(_read_own(path))
        except FileNotFoundError:
            raise CorruptRun(f"{folder}: {rel} is missing (progress.json records it)") from None
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise CorruptRun(
                    f"{path} is a symbolic link: a run folder's copies are its own files, and gbds does "
                    "not follow a link a received folder holds"
                ) from None
            raise CorruptRun(f"cannot read {path}: {exc.strerror}") from None
        if actual not in (digest, pending.get(rel)):
            raise CorruptRun(
                f"{path} has changed since the run wrote it (its SHA-256 is not the one progress.json "
                "records): gbds refuses an edited run folder; explore the run anew"
            )
        now[rel] = actual
    return now


def current_files(folder: Path) -> dict[str, str]:
    """The ``files`` record of a folder as its files are now: ``config.json`` and every copy.

    Args:
        folder: the run folder.

    Returns:
        The SHA-256 of each file but the records, the samples and the checkpoints, by path in the folder.
    """
    out, root = {}, folder.resolve()
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder)
        if rel.parts[0] in _DATA_FOLDERS or str(rel) in RECORDS or path.name.endswith(".tmp"):
            continue
        if path.is_file() and not path.is_symlink() and path.resolve().is_relative_to(root):
            out[rel.as_posix()] = sha256(path.read_bytes())  # never a file outside the folder
    return out
