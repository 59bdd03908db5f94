"""Learning-progress exploration's state and kernels: Direction Sampling's steps, with new directions
aimed at goals drawn in regions by their interest, and each goal's attempt tracked until it ends.

Per new direction :func:`_aim` picks a region, a goal in it and the direction towards it; per sample
:func:`_track` widens the box of reached positions, measures the distance to the goal and says whether the
attempt ends, when its competence goes into its region (:mod:`gbds.exploration._regions_kernels`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds.exploration._ds_kernels import DsArrays, advance, follow, start, uniform_direction
from gbds.exploration._regions_kernels import BOXES, RegionArrays, regions_add, regions_full
from gbds.exploration.explorer import EVENT_NEW_DIRECTION, REACH
from gbds.exploration.kernel_explorer import NEED_ROOM

__all__ = ["REGION", "STEPS_LEFT", "ProgressArrays", "progress_observe", "progress_propose"]

#: Entries of ``ProgressArrays.ints``: the current goal's region (-1: no goal, a uniform direction) and
#: the target steps left until the target has covered the distance to the goal.
REGION, STEPS_LEFT = 0, 1
# entries of the parameters
_P_ANY, _SPREAD, _MARGIN, _EPS = 0, 1, 2, 3


class ProgressArrays(NamedTuple):
    """Learning-progress exploration's state.

    Attributes:
        walk: Direction Sampling's arrays.
        regions: the regions' arrays (:class:`~gbds.exploration.regions.Regions`' own).
        bounds: the box of the positions reached (2, k) [m].
        goal: the current goal (k,) [m].
        ints: [region, steps left] (see ``REGION``, ``STEPS_LEFT``).
        nearest: [the distance [m] from the goal to the nearest position reached].
        params: [p_any_region, spread, goal_margin [m], step_width [m]].
        p_random: the probability of a uniform direction without a goal.
    """

    walk: DsArrays
    regions: RegionArrays
    bounds: FloatArray
    goal: FloatArray
    ints: IntArray
    nearest: FloatArray
    params: FloatArray
    p_random: float


@helper
def _aim(
    x: FloatArray,
    u: FloatArray,
    normals: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    interest: FloatArray,
    bounds: FloatArray,
    params: FloatArray,
    goal: FloatArray,
    ints: IntArray,
    out: FloatArray,
) -> None:
    """A region (uniform, or by interest), a goal uniform in it within the widened box of reached
    positions, and the unit direction from x towards the goal plus ``spread`` times the normals.

    u holds 2 + k uniforms: uniform region or not, the region, the goal's k coordinates. Writes the goal,
    ``ints`` (the region, the target steps to cover the distance) and ``out`` (the direction)."""
    k = x.shape[0]
    n = interest.shape[0]
    total = 0.0
    for r in range(n):
        total += interest[r]
    if u[0] < params[_P_ANY] or not total > 0.0:
        region = min(int(u[1] * n), n - 1)
    else:
        # the first region whose cumulative interest exceeds u * total (np.searchsorted, side right)
        level = u[1] * total
        region = n - 1
        acc = 0.0
        for r in range(n):
            acc += interest[r]
            if acc > level:
                region = r
                break
    distance2 = 0.0
    for i in range(k):
        a = max(lo[region, i], bounds[0, i] - params[_MARGIN])
        b = min(hi[region, i], bounds[1, i] + params[_MARGIN])
        goal[i] = a + u[2 + i] * max(b - a, 0.0)
        out[i] = goal[i] - x[i]
        distance2 += out[i] * out[i]
    distance = math.sqrt(distance2)
    scale = 1.0 / max(distance, 1e-12)
    norm2 = 0.0
    for i in range(k):
        out[i] = out[i] * scale + params[_SPREAD] * normals[i]
        norm2 += out[i] * out[i]
    norm = math.sqrt(norm2)
    for i in range(k):
        out[i] /= norm
    ints[REGION] = region
    ints[STEPS_LEFT] = max(1, math.ceil(distance / params[_EPS]))


@helper
def _track(
    x: FloatArray,
    homing: bool,
    fresh: bool,
    bounds: FloatArray,
    goal: FloatArray,
    ints: IntArray,
    nearest: FloatArray,
) -> bool:
    """Widen the box of reached positions by x; with a goal, the nearest distance to it (a return home
    is no attempt at it). Returns whether the goal's attempt ends: the target covered the distance,
    eq. 2 fired (``fresh``) or the robot returns home."""
    for i in range(x.shape[0]):
        bounds[0, i] = min(bounds[0, i], x[i])
        bounds[1, i] = max(bounds[1, i], x[i])
    if ints[REGION] < 0:
        return False
    if not homing:
        d2 = 0.0
        for i in range(x.shape[0]):
            d2 += (x[i] - goal[i]) ** 2
        nearest[0] = min(nearest[0], math.sqrt(d2))
    return homing or fresh or ints[STEPS_LEFT] <= 0


@entry
def progress_propose(a: ProgressArrays, rng: np.random.Generator, x_star: FloatArray) -> tuple[float, int]:
    """The next target: Direction Sampling's; a new direction heads for a new goal, or is uniform with
    probability ``p_random``; each step counts against the goal's distance.

    Args:
        a: the explorer's and its regions' arrays, updated (the goal and its steps left among them).
        rng: 3 + k uniforms a new direction (uniform or not, uniform region or by interest, the region,
            the goal), then k normals for the spread (or the uniform direction).
        x_star: the target (k,) [m], written.

    Returns:
        The home fraction and the event flags, or ``NEED_ROOM`` before anything changed when the regions
        must grow for the next goal's record.
    """
    w, r = a.walk, a.regions
    home, event = start(w, x_star, regions_full(r))
    if home >= 0.0:
        return home, event
    if event == EVENT_NEW_DIRECTION:
        k = w.x_home.shape[0]
        u = rng.random(3 + k)  # uniform direction, uniform region, the region, the goal
        if u[0] < a.p_random:
            a.ints[REGION] = -1
            uniform_direction(rng, w.direction)
        else:
            normals = rng.standard_normal((k,))
            n = r.sizes[BOXES]
            _aim(
                w.x_prev,
                u[1:],
                normals,
                r.lo[:n],
                r.hi[:n],
                r.interest[:n],
                a.bounds,
                a.params,
                a.goal,
                a.ints,
                w.direction,
            )
            a.nearest[0] = math.inf
    a.ints[STEPS_LEFT] -= 1
    advance(w, w.step_width, x_star)
    return REACH, event


@entry
def progress_observe(a: ProgressArrays, x: FloatArray) -> int:
    """Eq. 2, as Direction Sampling; the goal's attempt ends when the target reached the goal, eq. 2 fired
    or the robot returns home, and its competence goes into its region.

    Args:
        a: the arrays, updated.
        x: the position reached (k,) [m].

    Returns:
        0, or ``NEED_ROOM`` (nothing changed: the regions must grow).
    """
    w = a.walk
    if regions_full(a.regions):
        return NEED_ROOM
    homing = w.fresh[0] != 0  # set by propose for a return home: x is no attempt at the goal
    follow(w, x)
    if _track(x, homing, w.fresh[0] != 0, a.bounds, a.goal, a.ints, a.nearest):
        if a.nearest[0] < math.inf:
            regions_add(a.regions, a.ints[REGION], a.goal, -a.nearest[0])
        a.ints[REGION] = -1
        if not w.fresh[0]:  # the goal is reached: a new direction from where the robot is
            w.fresh[0] = 1
            w.x_star[:] = x
    return 0
