"""Active Direction Sampling: Direction Sampling whose new directions head for undiscovered workspace.

The paper's conclusion asks for "a more active choice of directions towards undiscovered areas". This
explorer keeps the :class:`~gbds.exploration.frontier.Frontier` of the positions it reached (cells of
edge ``cell`` [m]): unvisited cells next to visited ones. It holds a *goal*, a frontier cell near where
it is, and every new direction points at that goal (with a little spread), until the goal is visited or
has been tried ``max_tries`` times without success (then it counts as unreachable and is dropped). With
probability ``p_random`` a direction is uniform, as in plain Direction Sampling. Eq. 2's stop rule and
the returns home are those of :class:`~gbds.exploration.direction_sampling.DirectionSampling`, unchanged.

While a direction heads for a goal and the target and the point ``transit_step`` [m] ahead both lie in
visited cells, the target advances by ``transit_step`` instead of eps: known space is crossed quickly
(the map is already good there) and the small steps are spent at the frontier. Otherwise every return
home costs the walk back out at eps, a third of an excursion on COMAN once the frontier is 1.5 m away.
Uniform directions keep eps, so that once the frontier is used up the explorer is plain Direction
Sampling again, sampling known space as densely. ``transit_step = step_width`` turns it off.

The algorithm is :mod:`gbds.exploration._active_kernels` over Direction Sampling's steps and the
frontier's kernels.
"""

from __future__ import annotations

from typing import Any, ClassVar, NoReturn

import numpy as np
from numpy.typing import NDArray

from gbds._state import nested, part, restore
from gbds._typing import FloatArray
from gbds._validation import as_float, as_int, positive_float, probability
from gbds.exceptions import InvalidInput
from gbds.exploration._active_kernels import ActiveArrays, active_observe, active_propose
from gbds.exploration._ds_kernels import ds_arrays
from gbds.exploration.direction_sampling import DirectionSampling, refuse_poses
from gbds.exploration.frontier import MAX_FRONTIER_DIM, Frontier
from gbds.exploration.kernel_explorer import ExplorerKernels

__all__ = ["ActiveDirectionSampling"]


class ActiveDirectionSampling(DirectionSampling):
    """Direction Sampling towards frontier cells of the visited task space.

    Args:
        step_width: eps [m], the target step along a direction (outside the transit).
        home_period: every this many samples the home posture q_home is commanded.
        cell: the edge [m] of the cells of visited task space.
        p_random: the probability of a uniform direction.
        spread: the standard deviation of the random part added to the unit direction towards the goal.
        max_tries: attempts (directions towards one goal that ended before reaching it) before the goal
            is dropped as unreachable.
        choices: a new goal is drawn uniformly among this many nearest frontier cells.
        transit_step: the target step [m] through visited cells (>= step_width; equal turns it off).
    """

    name = "active"
    kernels: ClassVar[ExplorerKernels] = ExplorerKernels(active_propose, active_observe)

    def __init__(
        self,
        step_width: float = 0.05,
        home_period: int = 100,
        cell: float = 0.1,
        p_random: float = 0.05,
        spread: float = 0.2,
        max_tries: int = 2,
        choices: int = 1,
        transit_step: float = 0.4,
    ) -> None:
        super().__init__(step_width, home_period)
        self.cell = positive_float(cell, "cell", "m")
        self.p_random = probability(p_random, "p_random")
        self.spread = as_float(spread, "spread")
        if not self.spread >= 0.0:
            raise InvalidInput(f"spread must be a number >= 0, got {spread!r}")
        self.max_tries = as_int(max_tries, "max_tries", minimum=1)
        self.choices = as_int(choices, "choices", minimum=1)
        self.transit_step = as_float(transit_step, "transit_step", "m")
        if not self.transit_step >= self.step_width:
            raise InvalidInput(
                f"transit_step must be >= step_width ({self.step_width} m), got {transit_step!r}"
            )
        self._params = np.array([self.cell, self.p_random, self.spread, self.max_tries, self.choices])

    def initial_arrays(self, x_home: FloatArray) -> Any:
        """Direction Sampling's arrays, and a frontier whose home cell is visited.

        Args:
            x_home: the home position (k,) [m].

        Returns:
            The :class:`~gbds.exploration._active_kernels.ActiveArrays`.
        """
        k = x_home.shape[0]
        what = "active Direction Sampling steers by cells (a 6-D cell has 728 neighbours) of task space"
        refuse_poses(k, MAX_FRONTIER_DIM, what)
        self.frontier = Frontier(self.cell, k)
        self.frontier.visit_unchecked(x_home)
        walk = ds_arrays(x_home, self.step_width, self.home_period)
        towards_goal = np.zeros(1, np.int64)
        return ActiveArrays(walk, self.frontier.arrays, self._params, towards_goal, self.transit_step)

    @property
    def arrays(self) -> Any:
        """The kernels' arrays, with the frontier's current ones."""
        return self._arrays._replace(frontier=self.frontier.arrays)

    def make_room(self) -> None:
        """Grow the frontier for the next visit."""
        self.frontier.grow()

    def raise_for(self, code: int, x: FloatArray) -> NoReturn:
        """Raise the error of a position the frontier cannot hold.

        Args:
            code: ``OUT_OF_KEY_RANGE``.
            x: the position (k,) [m].

        Returns:
            Never: it raises :class:`~gbds.exceptions.InvalidInput`.
        """
        raise InvalidInput(f"x {x} is not finite or lies outside the cell key range at cell {self.cell} m")

    # -- configuration and state ------------------------------------------------------------------------
    def config(self) -> dict[str, Any]:
        """The parameters, for the run's ``config.json``.

        Returns:
            Direction Sampling's, with ``method`` ``"active"`` and the frontier's parameters.
        """
        return {
            **super().config(),
            "method": self.name,
            "cell": self.cell,
            "p_random": self.p_random,
            "spread": self.spread,
            "max_tries": self.max_tries,
            "choices": self.choices,
            "transit_step": self.transit_step,
        }

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            Direction Sampling's state, ``towards_goal``, and the frontier's under ``frontier.``.
        """
        return {
            **super().state(),
            "towards_goal": np.array(bool(self.arrays.towards_goal[0])),
            **nested("frontier.", self.frontier.state()),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`).

        Args:
            state: what :meth:`state` returned.
        """
        super().set_state(state)
        restore(self.arrays.towards_goal, np.reshape(state["towards_goal"], 1), "towards_goal")
        self.frontier.set_state(part(state, "frontier."))
