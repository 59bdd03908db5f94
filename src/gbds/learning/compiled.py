"""The local linear map and the exploratory noise as the compiled exploration loop drives them.

The kernel of :mod:`gbds.runs.loop`'s compiled path calls the same numba helpers as
:class:`~gbds.learning.local_linear_map.LocalLinearMap` and :class:`~gbds.learning.noise.ExplorationNoise`
(prediction, update, noise step, sample weight), so it learns bit for bit what the generic loop learns.
The kernels work on the parts' own arrays (:meth:`LocalLinearMap.kernel_arrays`,
:meth:`ExplorationNoise.kernel_arrays`); the counts and the refilled draws they return go back through
:meth:`LocalLinearMap.set_counts` and :meth:`ExplorationNoise.set_draws`, and the map is grown before a call
(:meth:`LocalLinearMap.reserve`).
"""

from __future__ import annotations

import numpy as np

from gbds._numba import helper, inlined
from gbds._typing import FloatArray
from gbds.learning._llm_codes import _INSERTED_NEW_CELL, _raise_for
from gbds.learning._llm_forest import LEAF, build_tree
from gbds.learning._llm_grid import Padded, grid_dim, pad_of, with_padded
from gbds.learning._llm_predict import _linear, _predict_row
from gbds.learning._llm_search import Work, new_work
from gbds.learning._llm_update import _update_row
from gbds.learning.local_linear_map import LlmArrays, LocalLinearMap
from gbds.learning.noise import _BLOCK, NoiseArrays, _perturb

__all__ = [
    "INSERTED_NEW_CELL",
    "TREE_LEAF",
    "LlmArrays",
    "NoiseArrays",
    "Work",
    "build_tree",
    "llm_buffers",
    "llm_local",
    "llm_predict",
    "llm_update",
    "noise_perturb",
    "pad_of",
    "raise_update_error",
]

#: An update's code when it inserted a prototype in a new grid cell (> 0: a prototype, < 0: an error).
INSERTED_NEW_CELL = _INSERTED_NEW_CELL
#: The rows of a k-d tree's leaf (:func:`build_tree`): a node of at most this many rows is not split.
TREE_LEAF = LEAF


def raise_update_error(model: LocalLinearMap, code: int, x: FloatArray, q: FloatArray, weight: float) -> None:
    """Raise what :meth:`LocalLinearMap.update_unchecked` raises for a kernel's error code.

    Args:
        model: the map.
        code: the negative code.
        x: the position (k,) [m] of the failed update.
        q: its command (n,).
        weight: its weight.
    """
    _raise_for(code, x, model.n_task, model.n_joints, model.radius, model.cutoff, q=q, weight=weight)


@inlined
def llm_buffers(k: int, n: int) -> Work:
    """Work buffers of :func:`llm_predict` and :func:`llm_update` (for kernels).

    Args:
        k: the task dimension.
        n: the joints.

    Returns:
        The buffers, grown by the kernels (each returns them, a new record if they grew).
    """
    return new_work(grid_dim(k), n)


@inlined
def llm_predict(x: FloatArray, out: FloatArray, m: LlmArrays, P: int, cells: int, work: Work) -> Work:
    """out = g(x), as :meth:`LocalLinearMap.predict_into` (q_home with no prototype yet).

    Args:
        x: the target (k,) [m].
        out: written with g(x) (n,).
        m: the map's arrays.
        P: its prototypes.
        cells: its grid cells.
        work: the work buffers (:func:`llm_buffers`).

    Returns:
        The work buffers.
    """
    if P == 0:
        for j in range(out.shape[0]):  # element by element: see gbds.learning._llm_grid._copy_row
            out[j] = m[0][j]
        return work
    p = m[2]
    return with_padded(_predict_row, m[4], x, (out, m[1], P, cells, p[0], p[1], work))


@helper
def _local_row(
    x: FloatArray, xs: Padded, out: FloatArray, C: FloatArray, F: FloatArray, p: int, inv_d: float
) -> None:
    """:func:`llm_local` on the padded query."""
    _linear(xs, C, F, p, inv_d, out)


@inlined
def llm_local(x: FloatArray, out: FloatArray, m: LlmArrays, p: int) -> None:
    """out = W_p (x - c_p) / d + o_p, prototype p's linear model alone: the map's answer where p is the
    only prototype near x.

    Args:
        x: the target (k,) [m].
        out: written with the answer (n,).
        m: the map's arrays.
        p: the prototype (< P).
    """
    with_padded(_local_row, m[4], x, (out, m[1][0], m[1][1], p, 1.0 / m[2][0]))


@inlined
def llm_update(
    x: FloatArray, q: FloatArray, w: float, m: LlmArrays, P: int, cells: int, work: Work
) -> tuple[int, Work]:
    """:meth:`LocalLinearMap.update_unchecked`: ``_update_kernel``'s body, one copy for both.

    Args:
        x: the position reached (k,) [m].
        q: the command (n,).
        w: the sample weight.
        m: the map's arrays (room for one more prototype and cell, see :meth:`LocalLinearMap.reserve`).
        P: its prototypes.
        cells: its grid cells.
        work: the work buffers (:func:`llm_buffers`).

    Returns:
        The update's code (> 0: a prototype inserted, INSERTED_NEW_CELL in a new cell, < 0: a bad
        argument) and the work buffers.
    """
    p = m[2]
    return _update_row(x, q, w, m[3][0], m[4], m[0], m[1], P, cells, p[0], p[1], p[2], work)


@inlined
def noise_perturb(
    q: FloatArray, x_star: FloatArray, e: NoiseArrays, normals: FloatArray, rng: np.random.Generator
) -> FloatArray:
    """:meth:`ExplorationNoise.perturb_into`: q <- clip(q + E(x*) w), E drifts; refills the normals.

    Args:
        q: the command g(x*) (n,), perturbed in place.
        x_star: the target (k,) [m].
        e: the noise's arrays (its next row e[5][0] advances).
        normals: the current pre-drawn normals (rows, n k + n).
        rng: the noise's generator.

    Returns:
        The normals, a new draw of ``_BLOCK`` rows if the old ones were used up.
    """
    if e[5][0] == normals.shape[0]:
        normals = rng.standard_normal((_BLOCK, normals.shape[1]))
        e[5][0] = 0
    _perturb(q, x_star, e[0], e[1], e[2], e[3], normals[e[5][0]])
    e[5][0] += 1
    return normals
