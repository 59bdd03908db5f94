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

The algorithm is :mod:`gbds.exploration._progress_kernels` over Direction Sampling's steps and the
regions' kernels.
"""

from __future__ import annotations

import inspect
import math
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from gbds._state import nested, part, restore
from gbds._typing import FloatArray
from gbds._validation import as_float, as_int, probability
from gbds.exceptions import CorruptRun, InvalidInput
from gbds.exploration._ds_kernels import ds_arrays
from gbds.exploration._progress_kernels import REGION, ProgressArrays, progress_observe, progress_propose
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling, refuse_poses
from gbds.exploration.kernel_explorer import ExplorerKernels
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
    kernels: ClassVar[ExplorerKernels] = ExplorerKernels(progress_propose, progress_observe)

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

    def initial_arrays(self, x_home: FloatArray) -> Any:
        """Direction Sampling's arrays, one unbounded region, no goal yet.

        Args:
            x_home: the home position (k,) [m].

        Returns:
            The :class:`~gbds.exploration._progress_kernels.ProgressArrays`.
        """
        k = x_home.shape[0]
        refuse_poses(k, MAX_REGION_DIM, "learning-progress exploration splits regions of task space")
        self.regions = Regions(k, self.max_goals, self.progress_window)
        return ProgressArrays(
            ds_arrays(x_home, self.step_width, self.home_period),
            self.regions.arrays,
            np.array([x_home, x_home]),
            np.zeros(k),
            np.array([-1, 0], dtype=np.int64),
            np.array([math.inf]),
            np.array([self.p_any_region, self.spread, self.goal_margin, self.step_width]),
            self.p_random,
        )

    @property
    def arrays(self) -> Any:
        """The kernels' arrays, with the regions' current ones."""
        return self._arrays._replace(regions=self.regions.arrays)

    def make_room(self) -> None:
        """Grow the regions for the next goal."""
        self.regions.grow()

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
        a = self._arrays
        return {
            **super().state(),
            "bounds": a.bounds.copy(),
            "goal": a.goal.copy(),
            "ints": a.ints.copy(),
            "nearest": a.nearest.copy(),
            **nested("regions.", self.regions.state()),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`).

        Args:
            state: what :meth:`state` returned.
        """
        super().set_state(state)
        a = self._arrays
        for name in ("bounds", "goal", "ints", "nearest"):
            restore(getattr(a, name), state[name], name)
        self.regions.set_state(part(state, "regions."))
        if not -1 <= a.ints[REGION] < len(self.regions):
            raise CorruptRun(f"learning-progress state names region {a.ints[REGION]} of {len(self.regions)}")
