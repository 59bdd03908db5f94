"""Target sets X*: the paper's grids, regular grids, files; and straight paths between targets.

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
from gbds._validation import as_matrix, as_vector
from gbds.exceptions import InvalidInput, TargetSetNotFound

__all__ = ["NAMED_SETS", "TABLE2_SETS", "grid", "load_targets", "path", "target_set"]


TABLE2_SETS = ("front1", "front05", "coronal", "behind05", "behind1")
_PLANES = {"front1": 1.0, "front05": 0.5, "coronal": 0.0, "behind05": -0.5, "behind1": -1.0}
NAMED_SETS = ("grid45", *TABLE2_SETS, "cube27")


def grid(centre: ArrayLike, spacing: ArrayLike, counts: tuple[int, ...]) -> FloatArray:
    """A regular grid (prod(counts), k) centred on ``centre`` (k,) [m] with ``spacing`` (k,) or scalar [m]."""
    centre = np.asarray(centre, dtype=np.float64)
    k = centre.shape[0]
    if len(counts) != k or min(counts) < 1:
        raise InvalidInput(f"counts must be {k} positive integers, got {counts}")
    spacing = np.broadcast_to(np.asarray(spacing, dtype=np.float64), (k,))
    axes = [c + s * (np.arange(n) - (n - 1) / 2) for c, s, n in zip(centre, spacing, counts, strict=True)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def target_set(name: str, home_position: ArrayLike) -> FloatArray:
    """A named target set (N, 3) [m] around the home position x_home (3,)."""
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
    """A named set, a CSV file (one column per task axis, header optional) or a ``.npy`` file (N, k)."""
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
    """The L = ``steps`` targets x*_k = (k/L) end + (1 - k/L) start, k = 1..L (start excluded) (L, k)."""
    start = as_vector(start, np.asarray(start).size, "start")
    end = as_vector(end, start.size, "end")
    if steps < 1:
        raise InvalidInput(f"a path needs at least one step, got {steps}")
    frac = np.arange(1, steps + 1)[:, None] / steps
    return (1 - frac) * start + frac * end
