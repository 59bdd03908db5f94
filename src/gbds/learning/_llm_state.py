"""The local linear map's checkpoint state: its keys, their checks, and the prototype rows F they fill.

The state holds the centres, offsets and slopes in insertion order with k columns (not the zero-padded
rows of F) and no grid: the grid is rebuilt from the centres in index order, which reproduces its
iteration order (see :mod:`gbds.learning._llm_grid`, also for the prototype arrays C and F).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._hashgrid import new_table
from gbds._typing import FloatArray, IntArray
from gbds._validation import as_matrix
from gbds.exceptions import InvalidInput
from gbds.learning._llm_forest import build_forest, new_forest, uses_forest
from gbds.learning._llm_grid import _INSERT_LIMIT, _build_grid, axes_of, compacted_lists, grid_dim

_STATE_VERSION = 1
_KEYS = (
    "model",
    "version",
    "q_home",
    "n_inputs",
    "radius",
    "learning_rate",
    "cutoff",
    "centres",
    "offsets",
    "slopes",
)
#: The scalars of the state, 0-d arrays.
_SCALARS = ("version", "n_inputs", "radius", "learning_rate", "cutoff")
#: Hash slots of a new grid (it doubles as cells are added).
_INITIAL_TABLE = 16
#: Spare prototype rows allocated when a map is restored (the kernels need room for one more).
_SPARE = 16


def _state_arrays(
    q_home: FloatArray, k: int, d: float, eta: float, cutoff: float, C: FloatArray, F: FloatArray, P: int
) -> dict[str, NDArray[Any]]:
    """Copies of the state of a map with home posture q_home, P prototypes in rows C, F, k, d, eta, cutoff."""
    n = q_home.shape[0]
    a = axes_of(k)
    return {
        "model": np.array("LocalLinearMap"),
        "version": np.array(_STATE_VERSION, dtype=np.int64),
        "q_home": q_home.copy(),
        "n_inputs": np.array(k, dtype=np.int64),
        "radius": np.array(d),
        "learning_rate": np.array(eta),
        "cutoff": np.array(cutoff),
        "centres": C[:P, :k].copy(),
        "offsets": F[:P, :n].copy(),
        "slopes": F[:P, n:].reshape(P, n, a)[:, :, :k].copy(),
    }


def _checked_scalars(state: Mapping[str, ArrayLike]) -> dict[str, Any]:
    """The scalars of ``state`` (Python numbers by key), after checking its keys, model and version."""
    missing = [key for key in _KEYS if key not in state]
    if missing:
        raise InvalidInput(f"model state lacks {', '.join(missing)}")
    if str(np.asarray(state["model"])) != "LocalLinearMap":
        raise InvalidInput(f"model state is for {np.asarray(state['model'])!s}, not LocalLinearMap")
    scalars = {}
    for key in _SCALARS:
        value = np.asarray(state[key])
        if value.shape != () or value.dtype.kind not in "iuf":
            raise InvalidInput(f"model state {key} must be a number, got {value!r}")
        scalars[key] = value.item()
    if scalars["version"] != _STATE_VERSION:
        raise InvalidInput(
            f"model state version {scalars['version']} is not supported (expected {_STATE_VERSION})"
        )
    return scalars


def _checked_rows(
    state: Mapping[str, ArrayLike], n: int, k: int, cell: float
) -> tuple[FloatArray, FloatArray, int]:
    """Prototype rows C, F filled from the centres, offsets and slopes of ``state``, and their number P.

    n joints, k task axes, grid cells ``cell`` [m] wide; C and F have room for more prototypes (zero rows).
    """
    try:
        C = as_matrix(state["centres"], k, "centres")
        P = C.shape[0]
        offsets = as_matrix(state["offsets"], n, "offsets")
        slopes = np.asarray(state["slopes"], dtype=np.float64)
    except (InvalidInput, TypeError, ValueError) as exc:
        raise InvalidInput(f"model state: {exc}") from None
    if offsets.shape[0] != P or slopes.shape != (P, n, k):
        raise InvalidInput(
            f"model state arrays disagree: centres {C.shape}, offsets {offsets.shape}, slopes "
            f"{slopes.shape} (expected ({P}, {n}, {k}))"
        )
    if not np.isfinite(slopes).all():
        raise InvalidInput("model state slopes hold NaN or inf")
    if P and not (np.abs(C[:, : grid_dim(k)]) / cell < _INSERT_LIMIT).all():
        raise InvalidInput("model state centres lie too far from the origin for the radius")
    cap = P + max(_SPARE, P // 2)
    a = axes_of(k)
    rows_c = np.zeros((cap, a))
    rows_c[:P, :k] = C
    F = np.zeros((cap, n + n * a))
    F[:P, :n] = offsets
    padded = np.zeros((P, n, a))
    padded[:, :, :k] = slopes
    F[:P, n:] = padded.reshape(P, n * a)
    return rows_c, F, P


def _indexed(
    C: FloatArray, P: int, k: int, cell: float
) -> tuple[IntArray, FloatArray, IntArray, int, IntArray, FloatArray]:
    """The grid and the forest over the first P centres (rows of C) of a map with task dimension k, built
    in index order, the lists laid out cell by cell: (links, slots, table, cells, kd_order, kd_rows), cells
    ``cell`` [m] wide."""
    links, slots, table, cells = _build_grid(C, P, cell, new_table(_INITIAL_TABLE, grid_dim(k)))
    links, slots = compacted_lists(links, slots, table, cells)
    kd_order, kd_rows = new_forest(C.shape[0], k)
    if uses_forest(k):
        build_forest(C, kd_order, kd_rows, P)
    return links, slots, table, cells, kd_order, kd_rows
