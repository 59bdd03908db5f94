"""Goal Babbling's state and kernels: straight paths of L targets between goals drawn from the target set,
now and then a return home; in a task space with orientation the path turns the orientation on SO(3)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gbds._numba import entry
from gbds._typing import FloatArray, IntArray
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_TARGET, REACH
from gbds.robot.task_kernels import path_into

__all__ = ["GOAL", "HOMING", "STEP", "GbArrays", "gb_arrays", "gb_observe", "gb_path", "gb_propose"]

#: Entries of ``GbArrays.ints``: the goal's row (-1: none yet), the step on the path, a return home.
GOAL, STEP, HOMING = 0, 1, 2


class GbArrays(NamedTuple):
    """Goal Babbling's state.

    Attributes:
        x_home: the home position (k,) [m].
        start: the path's start (k,) [m].
        end: the path's end, a goal or x_home (k,) [m].
        path: its L targets, start excluded, end included (L, k) [m].
        targets: the target set X* (M, k) [m].
        ints: [goal, step, homing] (see ``GOAL``, ``STEP``, ``HOMING``).
        p_home: the probability of a return home after a path to a goal.
        kind: the task space's kind, as the path kernel takes it (``TaskSpace.path_arguments``).
        scale: the orientation's scale s [m/rad].
    """

    x_home: FloatArray
    start: FloatArray
    end: FloatArray
    path: FloatArray
    targets: FloatArray
    ints: IntArray
    p_home: float
    kind: int
    scale: float


def gb_arrays(
    x_home: FloatArray, targets: FloatArray, steps: int, p_home: float, kind: int, scale: float
) -> GbArrays:
    """The arrays at the start of a run: as if a return home had just ended at x_home, where the learner's
    first prototype sits, so the first proposal starts a path to a goal (a return home never follows one).

    Args:
        x_home: the home position (k,) [m].
        targets: the target set (M, k) [m].
        steps: L.
        p_home: the probability of a return home.
        kind: the task space's kind.
        scale: its orientation scale [m/rad].

    Returns:
        The arrays.
    """
    x = np.array(x_home, dtype=np.float64)
    ints = np.array([-1, steps, 1], dtype=np.int64)
    path = np.zeros((steps, x.shape[0]))
    return GbArrays(x, x.copy(), x.copy(), path, np.ascontiguousarray(targets), ints, p_home, kind, scale)


@entry
def gb_path(a: GbArrays) -> None:
    """The path's L targets from ``start`` (excluded) to ``end`` (included), into ``a.path``.

    Args:
        a: the arrays.
    """
    path_into(a.start, a.end, a.path.shape[0], a.kind, a.scale, a.path)


@entry
def gb_propose(a: GbArrays, rng: np.random.Generator, x_star: FloatArray) -> tuple[float, int]:
    """The next target on the path; after L of them a new path: home with probability ``p_home`` (never
    twice in a row), else to a random goal other than the last.

    Args:
        a: the arrays, updated.
        rng: the explorer's generator.
        x_star: written with the target (k,) [m].

    Returns:
        The home fraction (k/L on a return home, else REACH) and the sample's event flags.
    """
    ints = a.ints
    steps = a.path.shape[0]
    event = 0
    if ints[STEP] == steps:
        a.start[:] = a.end
        if not ints[HOMING] and rng.random() < a.p_home:
            ints[HOMING] = 1
            a.end[:] = a.x_home
        else:
            ints[HOMING] = 0
            m = a.targets.shape[0]
            goal = rng.integers(0, m - 1) if m > 1 else 0
            if m > 1 and goal >= ints[GOAL] >= 0:
                goal += 1  # never the goal just reached
            ints[GOAL] = goal
            a.end[:] = a.targets[goal]
        ints[STEP] = 0
        gb_path(a)
        event = EVENT_HOME if ints[HOMING] else EVENT_NEW_TARGET
    ints[STEP] += 1
    x_star[:] = a.path[ints[STEP] - 1]
    return (ints[STEP] / steps if ints[HOMING] else REACH), event


@entry
def gb_observe(a: GbArrays, x: FloatArray) -> int:
    """Nothing: Goal Babbling follows its paths whatever the robot reached.

    Args:
        a: the arrays.
        x: the position reached (k,) [m].

    Returns:
        0.
    """
    return 0
