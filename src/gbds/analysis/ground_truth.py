"""The reachable workspace's ground truth: motor babbling, and its points computed once and cached on disk.

Motor babbling maps uniform random configurations through FK. Every analysis measures against the
same cloud, drawn with :data:`TRUTH_SEED`; :func:`ground_truth_points` keeps it in a cache folder keyed
by what fixes it (the robot's URDF, learned joints and their limits, end-effector, task axes, locked
joint values and home posture; the count; the seed; with collision checks, the checker's mode, matrix and
obstacles), so it is computed once per robot. With a collision checker motor babbling keeps only the
collision-free configurations of the same draw: the collision-free workspace, fewer points than drawn.
"""

from __future__ import annotations

import hashlib
import json
import logging
import re
from pathlib import Path
from typing import Protocol

import numpy as np

from gbds._io import CACHE_ENV, atomic_write_npy, cache_folder
from gbds._typing import FloatArray
from gbds._validation import as_int, as_matrix
from gbds.exceptions import ShapeError
from gbds.robot.collision import CollisionChecker
from gbds.robot.model import Robot

__all__ = [
    "CACHE_ENV",
    "TRUTH_SEED",
    "SamplingRobot",
    "ground_truth_cache",
    "ground_truth_key",
    "ground_truth_points",
    "motor_babbling",
]

_log = logging.getLogger(__name__)

TRUTH_SEED = 12345
"""The seed of the ground truth's motor babbling, for every analysis and experiment."""
# Part of every key: bump it when what a key names changes meaning (e.g. how motor babbling draws).
_KEY_VERSION = 1


class SamplingRobot(Protocol):
    """What motor babbling needs of a robot (:class:`gbds.robot.model.Robot` provides it)."""

    @property
    def n_task(self) -> int:
        """Task-space dimension k."""
        ...

    def sample(self, n: int, rng: np.random.Generator) -> FloatArray:
        """Joint configurations drawn uniformly within the limits.

        Args:
            n: how many.
            rng: the generator to draw from.

        Returns:
            The configurations (n, n_joints) [m, rad].
        """
        ...

    def fk_batch(self, Q: FloatArray) -> FloatArray:
        """Task positions of configurations.

        Args:
            Q: configurations (N, n_joints) [m, rad].

        Returns:
            Their positions (N, k) [m].
        """
        ...


def motor_babbling(
    robot: SamplingRobot,
    n: int = 3_000_000,
    rng: np.random.Generator | int | None = None,
    chunk: int = 200_000,
    checker: CollisionChecker | None = None,
) -> FloatArray:
    """Ground truth of the reachable workspace: FK of uniform random configurations.

    Configurations are drawn and mapped ``chunk`` at a time, so memory beyond the result stays bounded;
    the chunk size does not change the points.

    Args:
        robot: what to babble with (its ``sample`` and ``fk_batch``).
        n: number of configurations, >= 1.
        rng: a generator, or a seed for a new one (None: fresh entropy).
        chunk: configurations per batch, >= 1.
        checker: collision checks of the robot's configurations: only the collision-free ones are kept
            (None: all).

    Returns:
        The positions (n, k) [m] (with a checker (m, k), m <= n: those of the free configurations, in
        the draw's order).
    """
    count = as_int(n, "n", minimum=1)
    step = as_int(chunk, "chunk", minimum=1)
    gen = np.random.default_rng(rng)
    k = int(robot.n_task)
    out = np.empty((count, k))
    free = np.ones(count, dtype=bool)
    for start in range(0, count, step):
        m = min(step, count - start)
        Q = robot.sample(m, gen)
        x = as_matrix(robot.fk_batch(Q), k, "robot.fk_batch output")
        if len(x) != m:
            raise ShapeError(f"robot.fk_batch returned {len(x)} rows for {m} configurations")
        out[start : start + m] = x
        if checker is not None:
            free[start : start + m] = ~checker.in_collision_batch(Q)
    return out if checker is None else out[free]


def ground_truth_cache(cache_dir: str | Path | None = None) -> Path:
    """The folder of cached ground truths.

    Args:
        cache_dir: the folder itself; None: ``$GBDS_CACHE_DIR/ground_truth``, else
            ``$XDG_CACHE_HOME/gbds/ground_truth``, else ``~/.cache/gbds/ground_truth``.

    Returns:
        The folder (not created).
    """
    return Path(cache_dir) if cache_dir is not None else cache_folder("ground_truth")


def ground_truth_key(robot: Robot, n: int, seed: int, checker: CollisionChecker | None = None) -> str:
    """What names a ground truth: the SHA-256 of everything that fixes its points.

    Args:
        robot: the robot: its URDF, learned joints and limits [m, rad], end-effector, task axes, locked
            joint values and reference configuration [m, rad], home posture q_home [m, rad].
        n: number of motor-babbling samples.
        seed: the seed of the draw.
        checker: the collision checks that keep the free configurations (their mode, matrix and
            obstacles: :meth:`CollisionChecker.key`); None: none.

    Returns:
        The hex digest.
    """
    fixed = {
        "version": _KEY_VERSION,
        "urdf_sha256": hashlib.sha256(robot.urdf.encode()).hexdigest(),
        "joints": list(robot.joint_names),
        "lower": robot.lower.tolist(),
        "upper": robot.upper.tolist(),
        "end_effector": robot.end_effector,
        "task_axes": robot.task_axes,
        "locked": sorted(robot.locked.items()),
        "reference": robot.reference_configuration.tolist(),
        "home": robot.home.tolist(),
        "n": int(n),
        "seed": int(seed),
    }
    if checker is not None:  # absent without checks: the keys of the caches made before stay valid
        fixed["collisions"] = checker.key()
    return hashlib.sha256(json.dumps(fixed, sort_keys=True).encode()).hexdigest()


def _load(path: Path, n: int, k: int, exact: bool) -> FloatArray | None:
    """The cached points, or None when the file is missing or is not an (n, k) float64 array (not exact:
    at most n rows)."""
    try:
        points = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError):
        return None
    # a zip archive loads as an NpzFile, not an array
    if not isinstance(points, np.ndarray) or points.dtype != np.float64 or points.ndim != 2:
        return None
    if points.shape[1] != k or (points.shape[0] != n if exact else points.shape[0] > n):
        return None
    return points


def ground_truth_points(
    robot: Robot,
    n: int,
    seed: int = TRUTH_SEED,
    cache_dir: str | Path | None = None,
    checker: CollisionChecker | None = None,
) -> FloatArray:
    """The motor-babbling ground truth, computed once per (robot, n, seed, checks) and cached on disk.

    The points are bit-identical to ``motor_babbling(robot, n, rng=seed)``. A cache file that cannot be
    read (missing, truncated, corrupt) is recomputed; a cache that cannot be written is skipped with a
    warning.

    Args:
        robot: the robot to babble with.
        n: number of configurations, >= 1.
        seed: the seed of the draw (default :data:`TRUTH_SEED`).
        cache_dir: the cache folder (default: see :func:`ground_truth_cache`).
        checker: keep only the collision-free configurations (None: all).

    Returns:
        The positions (n, k) [m] (with a checker, those of the free configurations).
    """
    count = as_int(n, "n", minimum=1)
    draw = as_int(seed, "seed", minimum=0)
    folder = ground_truth_cache(cache_dir)
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", robot.name)
    free = "" if checker is None else f"-free-{checker.mode}"
    key = ground_truth_key(robot, count, draw, checker)
    path = folder / f"{name}-n{count}-seed{draw}{free}-{key}.npy"
    cached = _load(path, count, robot.n_task, exact=checker is None)
    if cached is not None:
        return cached
    points = motor_babbling(robot, count, rng=draw, checker=checker)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_npy(path, points)
    except OSError as exc:
        _log.warning("cannot cache the ground truth in %s: %s", folder, exc)
    return points
