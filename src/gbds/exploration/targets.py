"""Target sets X*: the paper's grids, regular grids, files; and straight paths between targets (Goal
Babbling's).

Named sets are placed relative to the end-effector's home position x_home = FK(q_home), with +x the
robot's forward direction (the paper's "front"; its Table 2 writes front as negative distances).

- ``grid45``: the 45 training targets of the paper: planes at +0.3 m (front), 0 (coronal), -0.3 m
  (behind) along x, each 3 lateral x 5 vertical targets, 5 cm apart in y and z.
- ``front1``, ``front05``, ``coronal``, ``behind05``, ``behind1``: the Table 2 test grids, planes at
  +1, +0.5, 0, -0.5, -1 m along x, each 5 x 5 targets 10 cm apart in y and z (the coronal grid reaches
  0.2 m across the body, so some targets need the base to move).
- ``cube27``: 3 x 3 x 3 targets 10 cm apart around x_home (for arms without a base).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_int, as_matrix, as_vector
from gbds.exceptions import InvalidInput, TargetSetNotFound

__all__ = ["NAMED_SETS", "TABLE2_SETS", "grid", "load_targets", "path", "path_unchecked", "target_set"]


TABLE2_SETS = ("front1", "front05", "coronal", "behind05", "behind1")
_PLANES = {"front1": 1.0, "front05": 0.5, "coronal": 0.0, "behind05": -0.5, "behind1": -1.0}
NAMED_SETS = ("grid45", *TABLE2_SETS, "cube27")


def grid(centre: ArrayLike, spacing: ArrayLike, counts: tuple[int, ...]) -> FloatArray:
    """A regular grid of targets.

    Args:
        centre: the grid's centre (k,) [m].
        spacing: the distance between neighbours [m], per axis (k,) or one for all.
        counts: the number of targets along each axis (k positive integers).

    Returns:
        The targets (prod(counts), k) [m], the last axis varying fastest.
    """
    centre = np.asarray(centre, dtype=np.float64)
    k = centre.shape[0]
    if len(counts) != k or min(counts) < 1:
        raise InvalidInput(f"counts must be {k} positive integers, got {counts}")
    spacing = np.broadcast_to(np.asarray(spacing, dtype=np.float64), (k,))
    axes = [c + s * (np.arange(n) - (n - 1) / 2) for c, s, n in zip(centre, spacing, counts, strict=True)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def target_set(name: str, home_position: ArrayLike) -> FloatArray:
    """A named target set (see the module's list).

    Args:
        name: one of :data:`NAMED_SETS`.
        home_position: the home position x_home (3,) [m] the set is placed around.

    Returns:
        The targets (N, 3) [m].
    """
    if name not in NAMED_SETS:
        raise TargetSetNotFound(name, NAMED_SETS)
    home = np.asarray(home_position, dtype=np.float64)
    if home.shape != (3,):
        raise InvalidInput(f"the named target sets are 3-D; this robot's task space has {home.size} axes")
    if name == "grid45":
        planes = [grid(home + [dx, 0, 0], [0, 0.05, 0.05], (1, 3, 5)) for dx in (0.3, 0.0, -0.3)]
        return np.concatenate(planes)
    if name == "cube27":
        return grid(home, 0.1, (3, 3, 3))
    return grid(home + [_PLANES[name], 0, 0], [0, 0.1, 0.1], (1, 5, 5))


def load_targets(spec: str | Path, home_position: ArrayLike, n_task: int) -> FloatArray:
    """The targets of a named set or a file.

    Args:
        spec: a name of :data:`NAMED_SETS`, a CSV file (one column per task axis, header optional) or a
            ``.npy`` file (N, k) [m].
        home_position: the home position x_home (3,) [m] that named sets are placed around.
        n_task: the task dimension k the targets must have.

    Returns:
        The targets (N, k) [m], finite.
    """
    text = str(spec)
    if text in NAMED_SETS:
        targets = target_set(text, home_position)
    else:
        p = Path(text)
        if not p.is_file():
            raise TargetSetNotFound(text, NAMED_SETS)
        targets = _read_file(p)
    return as_matrix(targets, n_task, f"targets from {text}")


def _read_file(p: Path) -> FloatArray:
    if p.suffix == ".npy":
        try:
            return np.asarray(np.load(p, allow_pickle=False), dtype=np.float64)
        except (OSError, ValueError) as exc:
            raise InvalidInput(f"cannot read targets from {p}: {exc}") from None
    try:
        rows = [r for r in csv.reader(p.read_text(encoding="utf-8").splitlines()) if r and any(r)]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InvalidInput(f"cannot read targets from {p}: {exc}") from None
    if rows:
        try:
            [float(v) for v in rows[0]]
        except ValueError:
            rows = rows[1:]  # a header
    try:
        return np.array([[float(v) for v in r] for r in rows], dtype=np.float64).reshape(len(rows), -1)
    except ValueError as exc:
        raise InvalidInput(f"targets in {p} must be numbers, one column per task axis: {exc}") from None


def path(start: ArrayLike, end: ArrayLike, steps: int) -> FloatArray:
    """The straight path of Goal Babbling from one target to the next.

    Args:
        start: the path's start x_start (k,) [m] (excluded).
        end: its end x_end (k,) [m] (included).
        steps: L, the number of targets (>= 1).

    Returns:
        The targets x*_k = (1 - k/L) x_start + (k/L) x_end, k = 1..L, as (L, k) [m].
    """
    start = as_vector(start, np.asarray(start).size, "start")
    end = as_vector(end, start.size, "end")
    return path_unchecked(start, end, as_int(steps, "a path's steps", minimum=1))


def path_unchecked(start: FloatArray, end: FloatArray, steps: int) -> FloatArray:
    """:func:`path` without input checks, for Goal Babbling's valid arrays (once per path).

    Args:
        start: x_start, a finite float64 array (k,) [m].
        end: x_end, a finite float64 array (k,) [m].
        steps: L >= 1.

    Returns:
        The targets (L, k) [m].
    """
    frac = np.arange(1, steps + 1)[:, None] / steps
    return (1 - frac) * start + frac * end
