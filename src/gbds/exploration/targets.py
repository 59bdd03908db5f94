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

A robot whose task space holds an orientation (``task_axes`` ``"pose"``, ``"xyz+z"``, ...) takes these
positions at its home orientation, the named pose sets (``poses81``, ``reachableN``,
:mod:`gbds.exploration.pose_targets`) and the target files its task space reads (pose files of six
columns, :meth:`OrientationSpace.targets <gbds.robot.task_space_orientation.OrientationSpace.targets>`); a
path between two of its targets is the space's (:meth:`TaskSpace.path
<gbds.robot.task_space.TaskSpace.path>`: the orientation turns on SO(3)).
"""

from __future__ import annotations

import array
import io
import itertools
import math
import os
import re
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_int, as_matrix, as_vector
from gbds.exceptions import InvalidInput, NonFiniteError, ShapeError, TargetSetNotFound
from gbds.exploration.pose_targets import POSE_SETS, is_pose_set, pose_set
from gbds.robot.model import Robot
from gbds.robot.task_kernels import STRAIGHT_PATH, task_path
from gbds.robot.task_space import TaskSpace

__all__ = [
    "NAMED_SETS",
    "TABLE2_SETS",
    "grid",
    "is_named_set",
    "load_postures",
    "load_targets",
    "path",
    "path_unchecked",
    "target_set",
]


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


def is_named_set(name: str) -> bool:
    """Whether ``name`` names a set that :func:`load_targets` builds rather than reads.

    Args:
        name: a target set's name or file.

    Returns:
        True for :data:`NAMED_SETS` and the named pose sets (``poses81``, ``reachableN``).
    """
    return name in NAMED_SETS or is_pose_set(name)


def load_targets(
    spec: str | Path, home: ArrayLike | Robot, n_task: int | None = None, task_axes: str | None = None
) -> FloatArray:
    """The targets of a named set or a file.

    Args:
        spec: a name of :data:`NAMED_SETS` or a named pose set (:func:`is_named_set`), a CSV file (one
            column per task axis, separated by commas, semicolons, tabs or spaces; a header line
            optional; ``#`` starts a comment line) or a ``.npy`` file (N, k) [m]; for a robot whose task
            space holds an orientation, six columns: x, y, z [m], rx, ry, rz [rad] (world rotation
            vectors log3(R), at most pi long).
        home: the robot (its home pose, task space and FK), or only its home position x_home (3,) [m]
            that named sets are placed around (then no pose set and no pose file).
        n_task: the task dimension k the targets must have (default: the robot's).
        task_axes: the robot's task axes (e.g. ``"xyz"``), to name them when a file's columns do not fit
            (default: the robot's).

    Returns:
        The targets (N, k) [m], finite.

    Raises:
        TargetSetNotFound: for a name that is neither a set nor a path.
        InvalidInput: naming the file (and its line and column) that cannot be read as targets.
    """
    robot = home if isinstance(home, Robot) else None
    space = robot.task_space if robot is not None else None
    if robot is not None:
        x_home, n_task, task_axes = robot.home_position, robot.n_task, robot.task_axes
    else:
        x_home = np.asarray(home, dtype=np.float64)
    if n_task is None:
        raise InvalidInput("load_targets needs the task dimension n_task, or the robot")
    text = str(spec)
    if text in NAMED_SETS:
        if space is not None:  # positions, at the home task vector's other coordinates
            return _at_home(target_set(text, x_home[: len(space.position_index)]), x_home)
        return as_matrix(target_set(text, x_home), n_task, f"targets from {text}")
    if is_pose_set(text):
        if robot is None:
            raise InvalidInput(f"the pose set {text} is built from the robot: give the robot, not its home")
        return pose_set(text, robot)
    p = Path(text).expanduser()
    if not p.is_file():
        if p.is_dir():
            raise InvalidInput(f"{text} is a folder, not a targets file")
        if isinstance(spec, Path) or p.suffix or "/" in text or os.sep in text:
            raise InvalidInput(f"targets file not found: {text}")
        raise TargetSetNotFound(text, (*NAMED_SETS, *POSE_SETS))
    targets = _read_npy(p) if p.suffix.lower() == ".npy" else _read_csv(p)
    if space is not None:
        return space.targets(targets, str(p))
    if targets.shape[1] != n_task:
        need = f"the robot's task axes {task_axes} need" if task_axes else "the robot's task space needs"
        raise ShapeError(f"{p} has {targets.shape[1]} columns; {need} {n_task}")
    return targets


def _at_home(positions: FloatArray, home: FloatArray) -> FloatArray:
    """Target positions (N, p) [m] as task vectors (N, k) with the home task vector's coordinates after
    the position (its orientation part; none for a position task)."""
    n = positions.shape[1]
    return np.hstack([positions, np.broadcast_to(home[n:], (len(positions), home.size - n))])


class _Rows(NamedTuple):
    """What a file's rows are, for its messages: the plural, one row, and one column."""

    plural: str
    one: str
    column: str


_TARGETS = _Rows("targets", "target", "task axis")
_POSTURES = _Rows("postures", "posture", "joint")


def load_postures(path: str | Path, joint_names: tuple[str, ...]) -> FloatArray:
    """Postures from a file: a CSV (a header of the joint names optional) or a ``.npy`` file (N, n).

    Args:
        path: the file.
        joint_names: the robot's learned joints, one column each, in this order.

    Returns:
        The postures (N, n) [m, rad], finite.

    Raises:
        InvalidInput: naming the file (and its line and column) that cannot be read as postures.
    """
    p = Path(path).expanduser()
    if not p.is_file():
        raise InvalidInput(f"{p} is a folder, not a postures file" if p.is_dir() else f"no postures file {p}")
    Q = _read_npy(p, _POSTURES) if p.suffix.lower() == ".npy" else _read_csv(p, _POSTURES)
    if Q.shape[1] != len(joint_names):
        raise ShapeError(
            f"{p} has {Q.shape[1]} columns; the robot's {len(joint_names)} joints need one each "
            f"({', '.join(joint_names)})"
        )
    return Q


#: Column separators a targets file may use, in the order they are looked for (None: white space).
_SEPARATORS = (";", "\t", ",")
_NAMES = {";": "semicolons", "\t": "tabs", ",": "commas", None: "spaces"}


def _read_csv(p: Path, rows_are: _Rows = _TARGETS) -> FloatArray:
    """Rows from a text file: one target (or posture) per line, one number per column."""
    what, one, column = rows_are
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InvalidInput(f"cannot read {what} file {p}: {exc.strerror or exc}") from None
    if data.startswith(b"PK\x03\x04"):
        raise InvalidInput(f"{p} is a zip (.npz) archive: {what} files are CSV text or .npy arrays")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InvalidInput(
            f"{p} is not a text file (byte {exc.start + 1} is not UTF-8): {what} files are "
            f"CSV text (one {one} per line) or .npy arrays"
        ) from None
    if "\x00" in text:
        raise InvalidInput(f"{p} is not a text file (it holds NUL bytes): {what} files are CSV text or .npy")
    # line by line, the numbers packed as they come: a list of every line's cells took 1 GB at 10^6 rows
    lines = ((i, line) for i, raw in enumerate(io.StringIO(text, newline=None), 1) if (line := raw.strip()))
    lines = ((i, line) for i, line in lines if not line.startswith("#"))
    i, line = next(lines, (0, ""))
    if not line:
        raise InvalidInput(f"{p} is empty: a {what} file holds one {one} per line, one column per {column}")
    sep = next((c for c in _SEPARATORS if c in line), None)
    cells = _cells(line, sep)
    if not any(_is_number(c) for c in cells):  # a header: no cell of the first line is a number
        header = line
        i, line = next(lines, (0, ""))
        if not line:
            raise InvalidInput(f"{p} holds a header line ({header}) but no {what}")
        cells = _cells(line, sep)
    first, width = i, len(cells)
    values = array.array("d")
    rows = itertools.chain([(first, cells)], ((n, _cells(entry, sep)) for n, entry in lines))
    for n, row in rows:
        if len(row) != width:
            raise InvalidInput(
                f"{p}: line {n} has {len(row)} columns, line {first} has {width} "
                f"(columns separated by {_NAMES[sep]})"
            )
        for c, cell in enumerate(row):
            values.append(_number(p, n, c + 1, cell))
    return np.frombuffer(values, dtype=np.float64).reshape(-1, width).copy()


def _cells(line: str, sep: str | None) -> list[str]:
    """The cells of a line, stripped of spaces and quotes; a trailing separator adds no cell."""
    parts = line.split(sep)
    if sep is not None and len(parts) > 1 and not parts[-1].strip():
        parts = parts[:-1]
    return [part.strip().strip('"').strip("'").strip() for part in parts]


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _number(p: Path, line: int, column: int, cell: str) -> float:
    """The number in a cell, or an error naming its line and column (both 1-based)."""
    try:
        value = float(cell)
    except ValueError:
        if not cell:
            raise InvalidInput(f"{p}: line {line}, column {column} is empty") from None
        hint = " (write decimals with a point)" if re.fullmatch(r"[+-]?\d*,\d+", cell) else ""
        raise InvalidInput(f"{p}: line {line}, column {column}: {cell!r} is not a number{hint}") from None
    if not math.isfinite(value):
        raise NonFiniteError(f"{p}: line {line}, column {column} holds {'NaN' if value != value else cell}")
    return value


def _read_npy(p: Path, rows_are: _Rows = _TARGETS) -> FloatArray:
    """Rows from a ``.npy`` array file (N, k) [m] (postures: (N, n) [m, rad])."""
    what, one, _ = rows_are
    try:
        with p.open("rb") as f:
            magic = f.read(6)
    except OSError as exc:
        raise InvalidInput(f"cannot read {what} file {p}: {exc.strerror or exc}") from None
    if magic != b"\x93NUMPY":
        raise InvalidInput(f"{p} is not a .npy array file (save {what} with numpy.save, or write a CSV)")
    try:
        arr = np.load(p, allow_pickle=False)
    except ValueError as exc:
        held = "Python objects, not numbers" if "bject" in str(exc) else "a damaged array"
        raise InvalidInput(f"{p} holds {held}: {what} are an array of numbers (N, k)") from None
    except (OSError, EOFError):
        raise InvalidInput(f"{p} is a damaged .npy array file (it ends early)") from None
    if arr.dtype.kind not in "iuf":
        raise InvalidInput(
            f"{p} holds {_KINDS.get(arr.dtype.kind, 'values that are not numbers')}: "
            f"{what} are an array of numbers (N, k)"
        )
    if arr.ndim != 2 or not arr.shape[0]:
        if arr.ndim == 2:
            raise InvalidInput(f"{p} holds no {what} (an array of shape {arr.shape})")
        raise ShapeError(f"{p} holds an array of shape {arr.shape}: {what} are (N, k), one row per {one}")
    arr = np.asarray(arr, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
    if bad.size:
        raise NonFiniteError(f"{p}: row {bad[0] + 1} (of {len(arr)}) holds NaN or inf")
    return arr


_KINDS = {
    "b": "true/false values",
    "c": "complex numbers",
    "U": "text",
    "S": "bytes",
    "O": "Python objects",
    "V": "records",
    "M": "dates",
    "m": "time spans",
}


def path(start: ArrayLike, end: ArrayLike, steps: int, task_space: TaskSpace | None = None) -> FloatArray:
    """The path of Goal Babbling from one target to the next.

    Args:
        start: the path's start x_start (k,) [m] (excluded).
        end: its end x_end (k,) [m] (included).
        steps: L, the number of targets (>= 1).
        task_space: the task space of the targets (None, or one without orientation: a straight line).

    Returns:
        The targets x*_k = (1 - k/L) x_start + (k/L) x_end, k = 1..L, as (L, k) [m]; with orientation, the
        position part so and the orientation on SO(3) (:meth:`TaskSpace.path
        <gbds.robot.task_space.TaskSpace.path>`).
    """
    start = as_vector(start, np.asarray(start).size, "start")
    end = as_vector(end, start.size, "end")
    if task_space is not None and start.size != task_space.k:
        raise ShapeError(f"a path's ends must have {task_space.k} values, got {start.size}")
    return path_unchecked(start, end, as_int(steps, "a path's steps", minimum=1), task_space)


def path_unchecked(
    start: FloatArray, end: FloatArray, steps: int, task_space: TaskSpace | None = None
) -> FloatArray:
    """:func:`path` without input checks, for Goal Babbling's valid arrays (once per path).

    Args:
        start: x_start, a finite float64 array (k,) [m].
        end: x_end, a finite float64 array (k,) [m].
        steps: L >= 1.
        task_space: the targets' task space (None: position).

    Returns:
        The targets (L, k) [m].
    """
    if task_space is not None:
        return task_space.path(start, end, steps)
    out = np.empty((steps, start.size))
    task_path(np.ascontiguousarray(start), np.ascontiguousarray(end), steps, *STRAIGHT_PATH, out)
    return out
