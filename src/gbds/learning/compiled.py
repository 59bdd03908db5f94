"""The local linear map and the exploratory noise as the compiled exploration loop drives them.

The kernel of :mod:`gbds.runs.loop`'s compiled path calls the same numba helpers as
:class:`~gbds.learning.local_linear_map.LocalLinearMap` and :class:`~gbds.learning.noise.ExplorationNoise`
(prediction, update, noise step, sample weight), so it learns bit for bit what the generic loop learns.
Between kernel calls the arrays travel out of and back into the objects: :func:`llm_arrays` /
:func:`set_llm_counts` and :func:`noise_arrays` / :func:`set_noise_arrays`. The map's arrays are grown in
Python before a call (:func:`llm_reserve`), since their size never changes a result.
"""

from __future__ import annotations

import numpy as np

from gbds._numba import inlined
from gbds._typing import FloatArray, IntArray
from gbds.learning._llm_codes import _INSERTED_NEW_CELL, _raise_for
from gbds.learning._llm_grid import MapArrays, grid_dim, with_padded
from gbds.learning._llm_predict import _predict_row
from gbds.learning._llm_search import _BUFFER
from gbds.learning._llm_update import _update_row
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.noise import _BLOCK, ExplorationNoise, _perturb

__all__ = [
    "INSERTED_NEW_CELL",
    "LlmArrays",
    "NoiseArrays",
    "llm_arrays",
    "llm_buffers",
    "llm_predict",
    "llm_reserve",
    "llm_update",
    "noise_arrays",
    "noise_perturb",
    "raise_update_error",
    "set_llm_counts",
    "set_noise_arrays",
]

#: An update's code when it inserted a prototype in a new grid cell (> 0: a prototype, < 0: an error).
INSERTED_NEW_CELL = _INSERTED_NEW_CELL
#: (q_home (n,), the map's arrays (``MapArrays``), [d, cutoff, eta], [k]).
LlmArrays = tuple[FloatArray, MapArrays, FloatArray, IntArray]
#: (A (n, k), b (n,), vectors, params, normals (rows, n k + n), [next row]).
NoiseArrays = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, IntArray]


def llm_reserve(model: LocalLinearMap, extra: int) -> None:
    """Grow the map's arrays so that ``extra`` updates can each insert a prototype in a new cell.

    Args:
        model: the map.
        extra: the updates to make room for.
    """
    model._reserve(extra)


def llm_arrays(model: LocalLinearMap) -> tuple[LlmArrays, int, int]:
    """The map's arrays as the kernels take them (its own: the kernels change them in place).

    Args:
        model: the map.

    Returns:
        The arrays, the number of prototypes P and of grid cells.
    """
    params = np.array([model._d, model._cutoff, model._eta])
    dims = np.array([model._k], dtype=np.int64)
    arrays = (model._q_home, model._arguments()[0], params, dims)
    return arrays, model._n, model._cells


def set_llm_counts(model: LocalLinearMap, P: int, cells: int) -> None:
    """Record the prototypes and cells a kernel added.

    Args:
        model: the map whose arrays the kernel changed.
        P: its prototypes now.
        cells: its grid cells now.
    """
    model._n, model._cells = int(P), int(cells)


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


def noise_arrays(noise: ExplorationNoise) -> NoiseArrays:
    """The noise's arrays as the kernels take them (A and b its own, changed in place).

    Args:
        noise: the noise.

    Returns:
        See :data:`NoiseArrays`.
    """
    nxt = np.array([noise._next], dtype=np.int64)
    return noise.A, noise.b, noise._vectors, noise._params, noise._normals, nxt


def set_noise_arrays(noise: ExplorationNoise, normals: FloatArray, nxt: int) -> None:
    """Record the pre-drawn normals a kernel left (possibly a refill) and the next row.

    Args:
        noise: the noise.
        normals: the rows of normal variates (rows, n k + n).
        nxt: the next row to use.
    """
    noise._normals, noise._next = normals, int(nxt)


@inlined
def llm_buffers(k: int, n: int) -> tuple[IntArray, IntArray, IntArray, FloatArray, FloatArray]:
    """Work buffers of :func:`llm_predict` and :func:`llm_update` (for kernels).

    Args:
        k: the task dimension.
        n: the joints.

    Returns:
        (cell_x, key (min(k, 3),) for the grid's cells, idx, bw (neighbour buffers, grown by the kernels),
        g (n,)).
    """
    return (
        np.empty(grid_dim(k), np.int64),
        np.empty(grid_dim(k), np.int64),
        np.empty(_BUFFER, np.int64),
        np.empty(_BUFFER),
        np.empty(n),
    )


@inlined
def llm_predict(
    x: FloatArray,
    out: FloatArray,
    m: LlmArrays,
    P: int,
    cells: int,
    cell_x: IntArray,
    key: IntArray,
    idx: IntArray,
    bw: FloatArray,
) -> tuple[IntArray, FloatArray]:
    """out = g(x), as :meth:`LocalLinearMap.predict_into` (q_home with no prototype yet).

    Args:
        x: the target (k,) [m].
        out: written with g(x) (n,).
        m: the map's arrays.
        P: its prototypes.
        cells: its grid cells.
        cell_x: work buffer (:func:`llm_buffers`).
        key: work buffer.
        idx: neighbour buffer.
        bw: neighbour buffer.

    Returns:
        The (possibly grown) neighbour buffers.
    """
    if P == 0:
        out[:] = m[0]
        return idx, bw
    p = m[2]
    return with_padded(_predict_row, x.shape[0], x, (out, m[1], P, cells, p[0], p[1], cell_x, key, idx, bw))


@inlined
def llm_update(
    x: FloatArray,
    q: FloatArray,
    w: float,
    m: LlmArrays,
    P: int,
    cells: int,
    cell_x: IntArray,
    key: IntArray,
    idx: IntArray,
    bw: FloatArray,
    g: FloatArray,
) -> tuple[int, IntArray, FloatArray]:
    """:meth:`LocalLinearMap.update_unchecked`: ``_update_kernel``'s body, one copy for both.

    Args:
        x: the position reached (k,) [m].
        q: the command (n,).
        w: the sample weight.
        m: the map's arrays (room for one more prototype and cell, see :func:`llm_reserve`).
        P: its prototypes.
        cells: its grid cells.
        cell_x: work buffer (:func:`llm_buffers`).
        key: work buffer.
        idx: neighbour buffer.
        bw: neighbour buffer.
        g: work buffer (n,).

    Returns:
        The update's code (> 0: a prototype inserted, INSERTED_NEW_CELL in a new cell, < 0: a bad
        argument) and the (possibly grown) neighbour buffers.
    """
    p = m[2]
    return _update_row(x, q, w, m[3][0], m[0], m[1], P, cells, p[0], p[1], p[2], cell_x, key, idx, bw, g)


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
