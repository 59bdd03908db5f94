"""Active Direction Sampling's state and kernels: Direction Sampling's steps, with new directions aimed
at the frontier's goal cells and a longer step through visited cells."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gbds._numba import entry
from gbds._typing import FloatArray, IntArray
from gbds.exploration._ds_kernels import DsArrays, advance, follow, start
from gbds.exploration._frontier_kernels import _OUT_OF_RANGE, FrontierArrays, known, needs_room, visit
from gbds.exploration._frontier_search import aim
from gbds.exploration.explorer import EVENT_NEW_DIRECTION, REACH
from gbds.exploration.kernel_explorer import NEED_ROOM

__all__ = ["OUT_OF_KEY_RANGE", "ActiveArrays", "active_observe", "active_propose"]

#: The observe kernel's code for a position that is not finite or lies outside the cells' key range.
OUT_OF_KEY_RANGE = 1


class ActiveArrays(NamedTuple):
    """Active Direction Sampling's state.

    Attributes:
        walk: Direction Sampling's arrays.
        frontier: the frontier's arrays (:class:`~gbds.exploration.frontier.Frontier`'s own).
        aim: [cell, p_random, spread, max_tries, choices], as the frontier's aim takes them.
        towards_goal: [1 while the direction heads for a goal cell].
        transit_step: the target step [m] through visited cells.
    """

    walk: DsArrays
    frontier: FrontierArrays
    aim: FloatArray
    towards_goal: IntArray
    transit_step: float


@entry
def active_propose(a: ActiveArrays, rng: np.random.Generator, x_star: FloatArray) -> tuple[float, int]:
    """The next target: Direction Sampling's, a new direction aimed at the goal cell, the transit step while
    the target and the point a transit step ahead are visited.

    Args:
        a: the explorer's and its frontier's arrays, updated (the goal's attempts among them).
        rng: k + 2 normals a new direction: whether it is uniform, which near cell, the spread.
        x_star: the target (k,) [m], written.

    Returns:
        The home fraction and the event flags, or ``NEED_ROOM`` before anything changed when the frontier
        must grow for the next visit.
    """
    w, f = a.walk, a.frontier
    home, event = start(w, x_star, needs_room(f))
    if home >= 0.0:
        return home, event
    if event == EVENT_NEW_DIRECTION:
        draws = rng.standard_normal((w.x_home.shape[0] + 2,))
        a.towards_goal[0] = aim(f, w.x_prev, draws, a.aim, w.direction) >= 0
    step = w.step_width
    # transit_step == step_width turns the transit off: no lookup on the hot path then
    if a.towards_goal[0] and a.transit_step > step and known(f, w.x_star, w.direction, a.transit_step):
        step = a.transit_step
    advance(w, step, x_star)
    return REACH, event


@entry
def active_observe(a: ActiveArrays, x: FloatArray) -> int:
    """Eq. 2, as Direction Sampling, and the cell of x visited (its unvisited neighbours join the frontier).

    Args:
        a: the explorer's and its frontier's arrays, updated.
        x: the position reached (k,) [m]; outside the cells' key range it is refused.

    Returns:
        0, ``NEED_ROOM`` before anything changed (the frontier must grow) or ``OUT_OF_KEY_RANGE``.
    """
    if needs_room(a.frontier):
        return NEED_ROOM
    follow(a.walk, x)
    if visit(a.frontier, x) == _OUT_OF_RANGE:
        return OUT_OF_KEY_RANGE
    return 0
