"""Direction Sampling's state and kernels (the paper's eqs. 1-2), and the steps its variants share.

:class:`~gbds.exploration.direction_sampling.DirectionSampling` runs :func:`ds_propose` and
:func:`ds_observe` over its :class:`DsArrays`; the active and learning-progress explorers hold a
:class:`DsArrays` too and build their kernels from the same steps: :func:`start` (every
``home_period`` samples the home posture, then a new direction), :func:`uniform_direction`,
:func:`advance` (eq. 1) and :func:`follow` (eq. 2).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gbds._numba import entry, inlined
from gbds._typing import FloatArray, IntArray
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_DIRECTION, REACH
from gbds.exploration.kernel_explorer import NEED_ROOM

__all__ = [
    "DsArrays",
    "advance",
    "ds_arrays",
    "ds_observe",
    "ds_propose",
    "follow",
    "start",
    "uniform_direction",
]


class DsArrays(NamedTuple):
    """Direction Sampling's state: the targets, the last position, the direction and two counters.

    Attributes:
        x_home: the home position (k,) [m].
        x_star: the current target x*_t (k,) [m].
        x_star_prev: the previous target x*_{t-1} (k,) [m].
        x_prev: the last position reached (k,) [m].
        direction: the unit direction (k,).
        t: [the samples proposed so far].
        fresh: [1 when the next step starts a new direction].
        step_width: eps [m].
        home_period: every this many samples, from the first, the home posture.
    """

    x_home: FloatArray
    x_star: FloatArray
    x_star_prev: FloatArray
    x_prev: FloatArray
    direction: FloatArray
    t: IntArray
    fresh: IntArray
    step_width: float
    home_period: int


def ds_arrays(x_home: FloatArray, step_width: float, home_period: int) -> DsArrays:
    """The arrays at the start of a run: every point at home, a new direction due.

    Args:
        x_home: the home position (k,) [m].
        step_width: eps [m].
        home_period: the home period [samples].

    Returns:
        The arrays.
    """
    x = np.array(x_home, dtype=np.float64)
    counters = (np.zeros(1, np.int64), np.ones(1, np.int64))
    return DsArrays(x, x.copy(), x.copy(), x.copy(), np.zeros_like(x), *counters, step_width, home_period)


@inlined
def start(a: DsArrays, x_star: FloatArray, full: bool) -> tuple[float, int]:
    """A sample's start: count it; every ``home_period`` samples (from the first) x* is home and a new
    direction due, which the next sample that is not a return home takes.

    Args:
        a: the arrays, updated.
        x_star: written with x_home (k,) [m] when the home posture is due.
        full: whether the explorer's arrays must grow first (nothing changes then).

    Returns:
        (0, ``NEED_ROOM``) when full; (1, ``EVENT_HOME``) when the home posture is due; else (``REACH``,
        ``EVENT_NEW_DIRECTION``) when a new direction is due (for the caller to draw), or (``REACH``, 0).
    """
    if full:
        return 0.0, NEED_ROOM
    t = a.t[0]
    a.t[0] = t + 1
    if t % a.home_period == 0:
        a.fresh[0] = 1
        for j in range(x_star.shape[0]):  # element by element: see gbds.learning._llm_grid._copy_row
            a.x_star[j] = a.x_home[j]
            x_star[j] = a.x_home[j]
        return 1.0, EVENT_HOME
    if a.fresh[0]:
        a.fresh[0] = 0
        return REACH, EVENT_NEW_DIRECTION
    return REACH, 0


@inlined
def uniform_direction(rng: np.random.Generator, out: FloatArray) -> None:
    """A direction uniform on the unit sphere, into ``out`` (k,).

    The squares are summed in order: ``np.linalg.norm``'s BLAS dot product may fuse multiply and add on
    some processors and not on others, which would make the bits a machine's.

    Args:
        rng: the generator (k standard normals drawn).
        out: written with the unit direction (k,).
    """
    k = out.shape[0]
    d = rng.standard_normal((k,))
    norm = 0.0
    for j in range(k):
        norm += d[j] * d[j]
    norm = math.sqrt(norm)
    for j in range(k):
        out[j] = d[j] / norm


@inlined
def advance(a: DsArrays, step: float, x_star: FloatArray) -> None:
    """Eq. 1: x*_t = x*_{t-1} + step * direction.

    Args:
        a: the arrays, updated.
        step: the step [m].
        x_star: written with the new target (k,) [m].
    """
    for j in range(a.x_star.shape[0]):
        a.x_star_prev[j] = a.x_star[j]
        a.x_star[j] = a.x_star[j] + step * a.direction[j]
        x_star[j] = a.x_star[j]


@inlined
def follow(a: DsArrays, x: FloatArray) -> None:
    """Eq. 2: a new direction from x when the robot stopped following,
    (x*_t - x*_{t-1})^T (x_t - x_{t-1}) < 0; a new direction (due already) starts from x too.

    Args:
        a: the arrays, updated.
        x: the position reached (k,) [m].
    """
    dot = 0.0
    for j in range(x.shape[0]):
        dot += (x[j] - a.x_prev[j]) * (a.x_star[j] - a.x_star_prev[j])
    if not a.fresh[0] and dot < 0.0:
        a.fresh[0] = 1
    # the copies element by element: see gbds.learning._llm_grid._copy_row
    if a.fresh[0]:
        for j in range(x.shape[0]):
            a.x_star[j] = x[j]
    for j in range(x.shape[0]):
        a.x_prev[j] = x[j]


@entry
def ds_propose(a: DsArrays, rng: np.random.Generator, x_star: FloatArray) -> tuple[float, int]:
    """Direction Sampling's next target: home every period, else a step of eps along the direction (a new,
    uniform one when due).

    Args:
        a: the arrays, updated.
        rng: the explorer's generator.
        x_star: written with the target (k,) [m].

    Returns:
        The home fraction (1 on a return home, else REACH) and the sample's event flags.
    """
    home, event = start(a, x_star, False)
    if home >= 0.0:
        return home, event
    if event == EVENT_NEW_DIRECTION:
        uniform_direction(rng, a.direction)
    advance(a, a.step_width, x_star)
    return REACH, event


@entry
def ds_observe(a: DsArrays, x: FloatArray) -> int:
    """Direction Sampling's observation: eq. 2.

    Args:
        a: the arrays, updated.
        x: the position reached (k,) [m].

    Returns:
        0.
    """
    follow(a, x)
    return 0
