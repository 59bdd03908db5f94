"""The built-in explorers' propose and observe as numba helpers, for the compiled exploration loop.

:mod:`gbds.runs.loop` runs whole blocks of samples in one kernel when the run is made of built-in parts.
The kernel calls the helpers here in place of :meth:`~gbds.exploration.explorer.Explorer.propose` and
``observe``; they repeat the Python explorers' arithmetic operation by operation and draw from the same
:class:`numpy.random.Generator` (numba's draws are numpy's, and advance the same state), so the samples
are the generic loop's bit for bit. The explorers' state travels as small arrays: :func:`ds_arrays` /
:func:`gb_arrays` read it from an explorer before a kernel call, :func:`set_ds_arrays` /
:func:`set_gb_arrays` write it back after. The Python explorers stay the reference (tests hold the two
equal).
"""

from __future__ import annotations

import math

import numpy as np

from gbds._numba import inlined
from gbds._typing import FloatArray, IntArray
from gbds.exploration._frontier_kernels import _known_kernel, _needs_room, _visit_kernel
from gbds.exploration._frontier_search import _aim_kernel
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_DIRECTION, EVENT_NEW_TARGET, REACH, Explorer
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.exploration.pose_targets import pose_path_into
from gbds.robot.task_space import KIND_POSITION

__all__ = [
    "DsArrays",
    "GbArrays",
    "built_in",
    "ds_arrays",
    "ds_observe",
    "ds_propose",
    "ds_room",
    "gb_arrays",
    "gb_propose",
    "grow_frontier",
    "set_ds_arrays",
    "set_gb_arrays",
]

# Direction Sampling's rows of S (k,) [m] and entries of C
_HOME, _STAR, _STAR_PREV, _PREV, _DIR = 0, 1, 2, 3, 4
_T, _FRESH, _TOWARDS, _PERIOD, _ACTIVE = 0, 1, 2, 3, 4
# Goal Babbling's rows of G (k,) [m] and entries of GI
_FROM, _TO, _GB_HOME = 0, 1, 2
_GOAL, _K, _HOMING, _STEPS, _KIND = 0, 1, 2, 3, 4

#: (S (5, k) [m], C (5,), [eps, transit_step] [m], aim params (5,), the frontier's table, blocks, meta,
#: centres, status and neighbour offsets, and its cell edge [m]); plain Direction Sampling has a dummy
#: frontier.
DsArrays = tuple[
    FloatArray,
    IntArray,
    FloatArray,
    FloatArray,
    IntArray,
    IntArray,
    IntArray,
    FloatArray,
    IntArray,
    IntArray,
    float,
]
#: (G (3, k) [m], GI (5,), the path (L, k) [m], the targets (M, k) [m], p_home, the orientation scale s
#: [m/rad]); GI's last entry is the task space's kind (its paths turn the orientation unless KIND_POSITION).
GbArrays = tuple[FloatArray, IntArray, FloatArray, FloatArray, float, float]


def built_in(explorer: Explorer) -> bool:
    """Whether the compiled loop can stand in for an explorer: its class is a built-in one exactly (a
    subclass may change any method, so it takes the generic loop).

    Args:
        explorer: the run's explorer.

    Returns:
        True for :class:`DirectionSampling`, :class:`ActiveDirectionSampling` and :class:`GoalBabbling`.
    """
    return type(explorer) in (DirectionSampling, ActiveDirectionSampling, GoalBabbling)


def ds_arrays(explorer: DirectionSampling) -> DsArrays:
    """Direction Sampling's (or the active one's) state as the kernels take it (copies).

    Args:
        explorer: a started :class:`DirectionSampling` or :class:`ActiveDirectionSampling`.

    Returns:
        See :data:`DsArrays`.
    """
    e = explorer
    S = np.array([e.x_home, e._x_star, e._x_star_prev, e._x_prev, e._direction], dtype=np.float64)
    if isinstance(e, ActiveDirectionSampling):
        f = e.frontier
        C = np.array([e._t, e._fresh, e._towards_goal, e.home_period, True], dtype=np.int64)
        steps = np.array([e.step_width, e.transit_step])
        return (
            S,
            C,
            steps,
            e._params,
            f._table,
            f._blocks,
            f._meta,
            f._centres,
            f._status,
            f._deltas,
            f.cell,
        )
    k = S.shape[1]
    C = np.array([e._t, e._fresh, False, e.home_period, False], dtype=np.int64)
    none = np.zeros((2, k + 1), dtype=np.int64)  # plain DS: an empty frontier that no helper reads
    steps = np.array([e.step_width, e.step_width])
    return (S, C, steps, np.zeros(5), none, none, np.zeros(1, np.int64), np.zeros((1, k)), none, none, 1.0)


def set_ds_arrays(explorer: DirectionSampling, arrays: DsArrays) -> None:
    """Write the state a kernel left in ``arrays`` back into the explorer.

    Args:
        explorer: the explorer :func:`ds_arrays` read.
        arrays: what it returned, after the kernel call (the frontier's arrays are the explorer's own).
    """
    S, C = arrays[0], arrays[1]
    e = explorer
    e._x_star, e._x_star_prev, e._x_prev, e._direction = (
        S[r].copy() for r in (_STAR, _STAR_PREV, _PREV, _DIR)
    )
    e._t, e._fresh = int(C[_T]), bool(C[_FRESH])
    if isinstance(e, ActiveDirectionSampling):
        e._towards_goal = bool(C[_TOWARDS])


def grow_frontier(explorer: ActiveDirectionSampling) -> None:
    """Make room in the active explorer's frontier for the next visit (see :func:`ds_room`).

    Args:
        explorer: the active explorer.
    """
    explorer.frontier._grow()


def gb_arrays(explorer: GoalBabbling) -> GbArrays:
    """Goal Babbling's state as the kernels take it (copies).

    Args:
        explorer: a started :class:`GoalBabbling`.

    Returns:
        See :data:`GbArrays`.
    """
    e = explorer
    space = e.task_space
    kind, scale = (KIND_POSITION, 1.0) if space is None else (space.kind, space.scale)
    G = np.array([e._from, e._to, e.x_home], dtype=np.float64)
    GI = np.array([e._goal, e._k, e._homing, e.steps, kind], dtype=np.int64)
    path = np.array(e._path if hasattr(e, "_path") else np.zeros((e.steps, G.shape[1])), dtype=np.float64)
    return G, GI, path, np.ascontiguousarray(e.targets), e.p_home, scale


def set_gb_arrays(explorer: GoalBabbling, arrays: GbArrays) -> None:
    """Write the state a kernel left in ``arrays`` back into the explorer.

    Args:
        explorer: the explorer :func:`gb_arrays` read.
        arrays: what it returned, after the kernel call.
    """
    G, GI, path = arrays[0], arrays[1], arrays[2]
    e = explorer
    e._from, e._to, e._path = G[_FROM].copy(), G[_TO].copy(), path.copy()
    e._goal, e._k, e._homing = int(GI[_GOAL]), int(GI[_K]), bool(GI[_HOMING])


@inlined
def ds_room(a: DsArrays) -> bool:
    """Whether the next sample's visit can go ahead without growing the frontier (always, for plain DS).

    Args:
        a: the explorer's :data:`DsArrays`.

    Returns:
        False when :func:`grow_frontier` must run first.
    """
    return not (a[1][_ACTIVE] and _needs_room(a[4], a[5], a[6], a[7], a[9].shape[0]))


@inlined
def ds_propose(a: DsArrays, rng: np.random.Generator, x_star: FloatArray) -> tuple[float, int]:
    """:meth:`DirectionSampling.propose` (or the active explorer's): the next target, into ``x_star``.

    Args:
        a: the explorer's :data:`DsArrays`, updated in place.
        rng: the explorer's generator.
        x_star: written with the target (k,) [m].

    Returns:
        The home fraction (1 on a return home, else REACH) and the sample's event flags.
    """
    S, C, steps, aim, table, blocks, meta, centres, status = (
        a[0],
        a[1],
        a[2],
        a[3],
        a[4],
        a[5],
        a[6],
        a[7],
        a[8],
    )
    k = S.shape[1]
    t = C[_T]
    C[_T] = t + 1
    if t % C[_PERIOD] == 0:
        C[_FRESH] = 1
        S[_STAR, :] = S[_HOME, :]
        x_star[:] = S[_HOME, :]
        return 1.0, EVENT_HOME
    event = 0
    if C[_FRESH]:
        if C[_ACTIVE]:
            draws = rng.standard_normal((k + 2,))
            C[_TOWARDS] = (
                _aim_kernel(S[_PREV], draws, table, blocks, meta, centres, status, aim, S[_DIR]) >= 0
            )
        else:
            d = rng.standard_normal((k,))
            norm = 0.0
            for j in range(k):
                norm += d[j] * d[j]
            norm = math.sqrt(norm)
            for j in range(k):
                S[_DIR, j] = d[j] / norm
        C[_FRESH] = 0
        event = EVENT_NEW_DIRECTION
    step = steps[0]
    if C[_TOWARDS] and steps[1] > steps[0] and _known_kernel(S[_STAR], S[_DIR], steps[1], a[10], table):
        step = steps[1]
    for j in range(k):
        S[_STAR_PREV, j] = S[_STAR, j]
        S[_STAR, j] = S[_STAR, j] + step * S[_DIR, j]
        x_star[j] = S[_STAR, j]
    return REACH, event


@inlined
def ds_observe(a: DsArrays, x: FloatArray) -> int:
    """:meth:`DirectionSampling.observe` (eq. 2; the active explorer also visits the cell of x).

    Args:
        a: the explorer's :data:`DsArrays`, updated in place.
        x: the position reached (k,) [m].

    Returns:
        The frontier's visit code (< 0: x lies outside its key range), 0 for plain DS.
    """
    S, C = a[0], a[1]
    k = S.shape[1]
    dot = 0.0
    for j in range(k):
        dot += (x[j] - S[_PREV, j]) * (S[_STAR, j] - S[_STAR_PREV, j])
    if not C[_FRESH] and dot < 0.0:
        C[_FRESH] = 1
        S[_STAR, :] = x
    elif C[_FRESH]:
        S[_STAR, :] = x
    S[_PREV, :] = x
    if C[_ACTIVE]:
        return int(_visit_kernel(x, a[10], a[4], a[5], a[6], a[7], a[8], a[9]))
    return 0


@inlined
def gb_propose(a: GbArrays, rng: np.random.Generator, x_star: FloatArray) -> tuple[float, int]:
    """:meth:`GoalBabbling.propose`: the next target on the path, a new path after L of them.

    Args:
        a: the explorer's :data:`GbArrays`, updated in place.
        rng: the explorer's generator.
        x_star: written with the target (k,) [m].

    Returns:
        The home fraction (k/L on a return home, else REACH) and the sample's event flags.
    """
    G, GI, path, targets, p_home = a[0], a[1], a[2], a[3], a[4]
    steps = GI[_STEPS]
    event = 0
    if GI[_K] == steps:
        G[_FROM, :] = G[_TO, :]
        if not GI[_HOMING] and rng.random() < p_home:
            GI[_HOMING] = 1
            G[_TO, :] = G[_GB_HOME, :]
        else:
            GI[_HOMING] = 0
            m = targets.shape[0]
            goal = rng.integers(0, m - 1) if m > 1 else 0
            if m > 1 and goal >= GI[_GOAL] >= 0:
                goal += 1  # never the goal just reached
            GI[_GOAL] = goal
            G[_TO, :] = targets[goal]
        GI[_K] = 0
        if GI[_KIND] != KIND_POSITION:
            pose_path_into(G[_FROM], G[_TO], steps, GI[_KIND], a[5], path)
        else:
            for r in range(steps):  # targets.path_unchecked's arithmetic
                f = (r + 1) / steps
                for j in range(G.shape[1]):
                    path[r, j] = (1 - f) * G[_FROM, j] + f * G[_TO, j]
        event = EVENT_HOME if GI[_HOMING] else EVENT_NEW_TARGET
    GI[_K] += 1
    x_star[:] = path[GI[_K] - 1]
    return (GI[_K] / steps if GI[_HOMING] else REACH), event
