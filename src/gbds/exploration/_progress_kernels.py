"""The per-direction and per-sample arithmetic of learning-progress exploration, as numba kernels.

:class:`~gbds.exploration.progress.LearningProgress` calls :func:`_aim_kernel` once per new direction (a
region, a goal in it, the direction towards it), :func:`_track_kernel` once per sample (the box of
reached positions, the distance to the goal, whether the attempt ends), and
:class:`~gbds.exploration.regions.Regions` :func:`_record_kernel` once per attempt (the goal's competence
into its region): one call each instead of a dozen numpy calls on 3-vectors, each costing about 1 us.
"""

from __future__ import annotations

import math

from gbds._numba import entry
from gbds._typing import FloatArray, IntArray

# entries of the explorer's int array and of its parameters
_REGION, _STEPS_LEFT = 0, 1
_P_ANY, _SPREAD, _MARGIN, _EPS = 0, 1, 2, 3


@entry
def _aim_kernel(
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
    ints[_REGION] = region
    ints[_STEPS_LEFT] = max(1, math.ceil(distance / params[_EPS]))


@entry
def _track_kernel(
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
    if ints[_REGION] < 0:
        return False
    if not homing:
        d2 = 0.0
        for i in range(x.shape[0]):
            d2 += (x[i] - goal[i]) ** 2
        nearest[0] = min(nearest[0], math.sqrt(d2))
    return homing or fresh or ints[_STEPS_LEFT] <= 0


@entry
def _record_kernel(
    box: int,
    goal: FloatArray,
    competence: float,
    goals: FloatArray,
    competences: FloatArray,
    boxes: IntArray,
    n_goals: int,
    recent: FloatArray,
    counts: IntArray,
    interest: FloatArray,
) -> None:
    """Append a goal (row ``n_goals``, which must exist) and push its competence into its box's window;
    the box's interest becomes |mean of the newer half - mean of the older half| of the window."""
    goals[n_goals, :] = goal
    competences[n_goals] = competence
    boxes[n_goals] = box
    w = recent.shape[1]
    for j in range(w - 1):
        recent[box, j] = recent[box, j + 1]
    recent[box, w - 1] = competence
    counts[box] += 1
    interest[box] = _window_progress(recent[box], counts[box])


@entry
def _window_progress(window: FloatArray, count: int) -> float:
    """|mean of the newer half - mean of the older half| of the last min(count, w) values of a window
    (the newest last); 0 with fewer than 2."""
    w = window.shape[0]
    n = min(count, w)
    if n < 2:
        return 0.0
    h = n // 2
    older = 0.0
    newer = 0.0
    for j in range(h):
        older += window[w - n + j]
        newer += window[w - h + j]
    return abs(newer - older) / h
