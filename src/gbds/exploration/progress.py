"""Learning-progress goal exploration (SAGG-RIAC, Baranes & Oudeyer 2013) on Direction Sampling's moves.

Each new direction heads for a *goal*: a point drawn uniformly in a region of task space
(:class:`~gbds.exploration.regions.Regions`) chosen with probability proportional to its interest, the
absolute progress of the competence on its recent goals; with probability ``p_any_region`` the region is
uniform instead, and with probability ``p_random`` the direction is uniform with no goal, as in plain
Direction Sampling. A goal is followed with eq. 1's target steps of step width eps until the target has
covered the distance to it; the attempt ends there, at eq. 2 or at a return home, and its competence is
minus the distance [m] from the goal to the nearest position reached on the way. The returns home and
eq. 2 are :class:`~gbds.exploration.direction_sampling.DirectionSampling`'s, unchanged.

The explorer never sees the robot, so its regions are unbounded; goals are drawn in a region intersected
with the box of the positions reached so far, widened by ``goal_margin`` [m] on every side: space next to
what is known is offered, space far beyond it is not (where no competence could be measured).

Cost: one region choice and goal per new direction (a cumulative sum over the regions), a distance and
the box's update per sample, a split when a region fills up (a pass over the goals).
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._state import nested, part
from gbds._typing import FloatArray
from gbds._validation import as_float, as_int, probability
from gbds.exceptions import InvalidInput
from gbds.exploration._progress_kernels import _REGION, _STEPS_LEFT, _aim_kernel, _track_kernel
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.regions import MAX_REGION_DIM, Regions

__all__ = ["LearningProgress"]

# the share of uniform directions and the spread around a goal's direction mean what they mean for
# active Direction Sampling: one default for both
_ACTIVE = inspect.signature(ActiveDirectionSampling).parameters


class LearningProgress(DirectionSampling):
    """Direction Sampling towards goals in the regions where competence progresses fastest.

    Args:
        step_width: eps [m], the target step along a direction.
        home_period: every this many samples the home posture q_home is commanded.
        max_goals: a region holding more goals than this is split in two at their median.
        progress_window: the recent goals per region whose competence progress is its interest.
        p_any_region: the probability that a goal's region is uniform rather than chosen by interest.
        p_random: the probability of a uniform direction without a goal.
        spread: the standard deviation of the random part added to the unit direction towards the goal.
        goal_margin: goals lie within this distance [m] of the box of the positions reached.
    """

    name = "progress"

    def __init__(
        self,
        step_width: float = 0.05,
        home_period: int = 100,
        max_goals: int = 40,
        progress_window: int = 20,
        p_any_region: float = 0.2,
        p_random: float = _ACTIVE["p_random"].default,
        spread: float = _ACTIVE["spread"].default,
        goal_margin: float = 0.3,
    ) -> None:
        super().__init__(step_width, home_period)
        self.max_goals = as_int(max_goals, "max_goals", minimum=2)
        self.progress_window = as_int(progress_window, "progress_window", minimum=2)
        self.p_any_region = probability(p_any_region, "p_any_region")
        self.p_random = probability(p_random, "p_random")
        self.spread = as_float(spread, "spread")
        self.goal_margin = as_float(goal_margin, "goal_margin", "m")
        if not (self.spread >= 0.0 and self.goal_margin >= 0.0):
            raise InvalidInput(f"spread and goal_margin must be >= 0, got {spread!r} and {goal_margin!r}")

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin a run at the home position: one unbounded region, no goal yet.

        Args:
            x_home: the home position x_home (k,) [m].
            rng: the generator that draws the directions, the regions and the goals.
        """
        k = x_home.shape[0]
        if k > MAX_REGION_DIM:
            raise InvalidInput(
                f"learning-progress exploration splits regions of task space of at most {MAX_REGION_DIM} "
                f"dimensions, but the task space has k = {k}: use Direction Sampling ('ds') or Goal Babbling "
                "('gb') for poses"
            )
        super().start(x_home, rng)
        self.regions = Regions(k, self.max_goals, self.progress_window)
        self._bounds = np.array([self.x_home, self.x_home])  # the box of reached positions (2, k) [m]
        self._goal = np.zeros(k)
        # the current goal's region (-1: no goal, a uniform direction) and the target steps left until
        # the target has covered the distance to the goal
        self._ints = np.array([-1, 0], dtype=np.int64)
        self._nearest = np.array([math.inf])  # the distance [m] from the goal to the nearest position reached
        self._normals = np.empty(k)
        self._params = np.array([self.p_any_region, self.spread, self.goal_margin, self.step_width])

    # -- Direction Sampling's hooks ---------------------------------------------------------------------
    def new_direction(self, x: FloatArray) -> FloatArray:
        """A direction towards a new goal in a region chosen by interest; uniform with probability
        ``p_random``.

        Args:
            x: the position the direction starts from (k,) [m].

        Returns:
            The unit direction (k,).
        """
        u = self.rng.random(3 + x.shape[0])  # uniform direction, uniform region, the region, the goal
        if u[0] < self.p_random:
            self._ints[_REGION] = -1
            return super().new_direction(x)
        self.rng.standard_normal(out=self._normals)
        r = self.regions
        out = np.empty(x.shape[0])
        _aim_kernel(
            x,
            u[1:],
            self._normals,
            r.lo,
            r.hi,
            r.interest,
            self._bounds,
            self._params,
            self._goal,
            self._ints,
            out,
        )
        self._nearest[0] = math.inf
        return out

    def step(self) -> float:
        """The length of the next target step along the direction, counted against the goal's distance.

        Returns:
            eps [m].
        """
        self._ints[_STEPS_LEFT] -= 1
        return self.step_width

    def observe(self, x: FloatArray) -> None:
        """See where the robot went (eq. 2, as Direction Sampling); end the goal's attempt when the target
        reached the goal, eq. 2 fired or the robot returns home, and record its competence.

        Args:
            x: the position reached (k,) [m].
        """
        homing = self._fresh  # set by propose for a return home: x is no attempt at the goal
        super().observe(x)
        if _track_kernel(x, homing, self._fresh, self._bounds, self._goal, self._ints, self._nearest):
            if self._nearest[0] < math.inf:
                self.regions.add(int(self._ints[_REGION]), self._goal, -float(self._nearest[0]))
            self._ints[_REGION] = -1
            if not self._fresh:  # the goal is reached: a new direction from where the robot is
                self._fresh = True
                self._x_star = np.array(x, dtype=np.float64)

    # -- configuration and state ------------------------------------------------------------------------
    def config(self) -> dict[str, Any]:
        """The parameters, for the run's ``config.json``.

        Returns:
            Direction Sampling's, with ``method`` ``"progress"`` and the regions' and goals' parameters.
        """
        return {
            **super().config(),
            "method": self.name,
            "max_goals": self.max_goals,
            "progress_window": self.progress_window,
            "p_any_region": self.p_any_region,
            "p_random": self.p_random,
            "spread": self.spread,
            "goal_margin": self.goal_margin,
        }

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            Direction Sampling's state, the box of reached positions ``bounds`` (2, k) [m], the ``goal``
            (k,) [m], its ``region`` and ``steps_left`` (``ints``), the ``nearest`` distance [m] to it,
            and the regions' state under ``regions.``.
        """
        return {
            **super().state(),
            "bounds": self._bounds.copy(),
            "goal": self._goal.copy(),
            "ints": self._ints.copy(),
            "nearest": self._nearest.copy(),
            **nested("regions.", self.regions.state()),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`).

        Args:
            state: what :meth:`state` returned.
        """
        super().set_state(state)
        k = self.x_home.shape[0]
        self._bounds = np.array(state["bounds"], dtype=np.float64).reshape(2, k)
        self._goal = np.array(state["goal"], dtype=np.float64).reshape(k)
        self._ints = np.array(state["ints"], dtype=np.int64).reshape(2)
        self._nearest = np.array(state["nearest"], dtype=np.float64).reshape(1)
        self.regions.set_state(part(state, "regions."))
