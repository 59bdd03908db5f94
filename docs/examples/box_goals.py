"""An explorer of your own, in one file: goals drawn uniformly in a box around the home position.

Each goal is reached along a straight line of targets a step width apart. A new goal is drawn when the
target arrives, or when the robot lags far behind it (it cannot follow: the goal is given up and the next
one starts from where the robot is). Every ``home_period`` samples the home posture is commanded. Its state
is one record of named arrays, its algorithm two numba kernels, so it runs inside gbds's compiled loop.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from gbds.exploration import EVENT_HOME, EVENT_NEW_TARGET, REACH, ExplorerKernels, KernelExplorer


class BoxArrays(NamedTuple):
    """The explorer's state: what its kernels read and change."""

    x_home: NDArray[np.float64]  # the home position (k,) [m]
    x_star: NDArray[np.float64]  # the current target (k,) [m]
    goal: NDArray[np.float64]  # the goal the targets head for (k,) [m]
    t: NDArray[np.int64]  # [the samples proposed so far]
    half_width: float  # the box's half width [m]
    step_width: float  # the target step [m]
    home_period: int  # every this many samples the home posture


@numba.njit(cache=True)
def box_propose(a: BoxArrays, rng: np.random.Generator, x_star: NDArray[np.float64]) -> tuple[float, int]:
    """The next target into ``x_star``; returns the home fraction and the sample's event flags."""
    t = a.t[0]
    a.t[0] = t + 1
    if t % a.home_period == 0:
        a.x_star[:] = a.x_home
        a.goal[:] = a.x_home  # at the goal: the next sample draws a new one
        x_star[:] = a.x_home
        return 1.0, EVENT_HOME
    k = a.x_star.shape[0]
    event = 0
    if np.array_equal(a.goal, a.x_star):
        u = rng.random((k,))
        for j in range(k):
            a.goal[j] = a.x_home[j] + a.half_width * (2.0 * u[j] - 1.0)
        event = EVENT_NEW_TARGET
    distance = math.sqrt(np.sum((a.goal - a.x_star) ** 2))
    if distance <= a.step_width:
        a.x_star[:] = a.goal
    else:
        a.x_star[:] = a.x_star + (a.step_width / distance) * (a.goal - a.x_star)
    x_star[:] = a.x_star
    return REACH, event


@numba.njit(cache=True)
def box_observe(a: BoxArrays, x: NDArray[np.float64]) -> int:
    """See the position reached: a goal the robot lags far behind is given up; returns 0 (no error)."""
    if np.sum((x - a.x_star) ** 2) > (4.0 * a.step_width) ** 2:
        a.x_star[:] = x
        a.goal[:] = x
    return 0


class BoxGoals(KernelExplorer):
    """Goals uniform in a box of half width ``half_width`` [m] around the home position.

    Args:
        half_width: the box's half width [m].
        step_width: the target step [m] towards a goal.
        home_period: every this many samples the home posture is commanded.
    """

    name = "box"
    kernels = ExplorerKernels(box_propose, box_observe)

    def __init__(self, half_width: float = 0.5, step_width: float = 0.05, home_period: int = 100) -> None:
        if not (half_width > 0 and step_width > 0 and home_period >= 1):
            raise ValueError("half_width and step_width must be > 0 and home_period >= 1")
        self.half_width, self.step_width, self.home_period = half_width, step_width, int(home_period)

    def initial_arrays(self, x_home: NDArray[np.float64]) -> Any:
        """The state at the start of a run: every point at home."""
        t = np.zeros(1, np.int64)
        return BoxArrays(
            x_home, x_home.copy(), x_home.copy(), t, self.half_width, self.step_width, self.home_period
        )
