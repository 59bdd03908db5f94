"""The size of a run: samples per block (and per sample chunk), bytes per stored sample, and a lower
bound of a run folder's size on disk, checked against the free space before a run starts."""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple, Protocol

from gbds.robot.model import Robot

__all__ = [
    "NPZ_OVERHEAD_PER_ARRAY",
    "Budget",
    "FolderBytes",
    "block_size",
    "bytes_per_prototype",
    "bytes_per_sample",
    "estimate_bytes",
    "folder_bytes",
    "kept_checkpoints",
]


class Budget(Protocol):
    """The fields of a :class:`~gbds.runs.config.RunConfig` that fix a run's size."""

    samples: int
    checkpoint_every: int
    eval_every: int
    keep: list[int]


def block_size(config: Budget) -> int:
    """Samples per block of the loop (and per sample chunk): every evaluation, checkpoint and kept count
    falls on a block boundary.

    Args:
        config: the run's config.

    Returns:
        The block size (at most ``config.samples``).
    """
    b = math.gcd(config.checkpoint_every, config.eval_every, *config.keep)
    return max(b, 1) if b <= config.samples else config.samples


#: Bytes of an npz archive beyond its arrays' data, per array (a lower bound: zip headers and npy header).
NPZ_OVERHEAD_PER_ARRAY = 200


def bytes_per_sample(n_joints: int, n_task: int) -> int:
    """The bytes one stored sample takes: q (n), x (k), x_star (k) and weight as float32, event as uint8.

    Args:
        n_joints: n, the learned joints.
        n_task: k, the task dimension.

    Returns:
        The bytes per sample [B].
    """
    return 4 * (n_joints + 2 * n_task + 1) + 1


def bytes_per_prototype(n_joints: int, n_task: int) -> int:
    """The bytes one prototype of the local linear map takes in a checkpoint: its centre (k), offset (n)
    and slopes (n, k), float64. A checkpoint is the learner's state and little else, and how many
    prototypes a run makes is known only as it runs, so the size of its checkpoints is this rate.

    Args:
        n_joints: n, the learned joints.
        n_task: k, the task dimension.

    Returns:
        The bytes per prototype [B].
    """
    return 8 * (n_task + n_joints + n_joints * n_task)


def kept_checkpoints(config: Budget, after: int = 0) -> int:
    """The checkpoints a finished run keeps: one at each kept count and one at its end (the periodic
    ones are pruned as the next is written).

    Args:
        config: the run's config.
        after: the samples the run has already (a resume's: only the checkpoints still to write).

    Returns:
        Their number.
    """
    return len({c for c in config.keep if after < c <= config.samples} | {config.samples})


def estimate_bytes(config: Budget, robot: Robot) -> int:
    """A lower bound of the size of a run folder on disk after ``config.samples`` samples: the sample
    chunks (their data and the archives' overhead), not counting checkpoints and metrics.

    Args:
        config: the run's config.
        robot: the run's robot (n joints, k task axes).

    Returns:
        The bytes [B].
    """
    chunks = -(-config.samples // block_size(config))
    per_chunk = 6 * NPZ_OVERHEAD_PER_ARRAY  # q, x, x_star, weight, event and the run id
    return config.samples * bytes_per_sample(robot.n_joints, robot.n_task) + chunks * per_chunk


class FolderBytes(NamedTuple):
    """What a run folder holds on disk [B]: its sample chunks, its checkpoints and the rest (config,
    progress, metrics, the robot's copies)."""

    samples: int
    checkpoints: int
    other: int

    @property
    def total(self) -> int:
        """All of it [B]."""
        return self.samples + self.checkpoints + self.other


def folder_bytes(run_dir: str | Path) -> FolderBytes:
    """The bytes a run folder holds, measured on disk: what :func:`estimate_bytes` bounds before a run
    (its samples) beside what only the run decides (its checkpoints: the map's prototypes).

    Args:
        run_dir: the run folder.

    Returns:
        Its bytes by part (symlinks are not followed; a run folder holds none).
    """
    parts = {"samples": 0, "checkpoints": 0, "other": 0}
    root = Path(run_dir)
    for path in root.rglob("*"):
        if path.is_file() and not path.is_symlink():
            where = path.relative_to(root).parts
            parts[where[0] if len(where) > 1 and where[0] in parts else "other"] += path.lstat().st_size
    return FolderBytes(**parts)
