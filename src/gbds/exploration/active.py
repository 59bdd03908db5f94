"""Active Direction Sampling: Direction Sampling whose new directions head for undiscovered workspace.

The paper's conclusion asks for "a more active choice of directions towards undiscovered areas". This
explorer keeps the :class:`~gbds.exploration.frontier.Frontier` of the positions it reached (cells of edge ``cell``
[m]): unvisited cells next to visited ones. It holds a *goal*, a frontier cell near where it is, and
every new direction points at that goal (with a little spread), until the goal is visited or has been
tried ``max_tries`` times without success (then it counts as unreachable and is dropped). With
probability ``p_random`` a direction is uniform, as in plain Direction Sampling. Eq. 2's stop rule and
the returns home are those of :class:`~gbds.exploration.direction_sampling.DirectionSampling`, unchanged.

While a direction heads for a goal and the target and the point ``transit_step`` [m] ahead both lie in
visited cells, the target advances by ``transit_step`` instead of eps: known space is crossed quickly
(the map is already good there) and the small steps are spent at the frontier. Otherwise every return
home costs the walk back out at eps, a third of an excursion on COMAN once the frontier is 1.5 m away.
Uniform directions keep eps, so that once the frontier is used up the explorer is plain Direction
Sampling again, sampling known space as densely. ``transit_step = step_width`` turns it off.

Cost: two numba calls per sample (mark the cell and extend the frontier; look up the cells of the next
step) and one per new direction (count the attempt; for a new goal, search the frontier's block index
outwards from the robot).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._state import nested, part
from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.frontier import Frontier

__all__ = ["ActiveDirectionSampling"]


class ActiveDirectionSampling(DirectionSampling):
    """Direction Sampling towards frontier cells of the visited task space.

    cell: occupancy cell edge [m]; p_random: probability of a uniform direction; spread: the standard
    deviation of the random part added to the unit direction towards the goal; max_tries: attempts
    (directions towards one goal that ended before reaching it) before the goal is dropped;
    choices: a new goal is drawn uniformly among this many nearest frontier cells; transit_step: the
    target step [m] through visited cells (>= step_width).
    """

    name = "active"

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
        if not (
            cell > 0
            and 0 <= p_random <= 1
            and spread >= 0
            and max_tries >= 1
            and choices >= 1
            and transit_step >= step_width
        ):
            raise InvalidInput(
                "need cell > 0, 0 <= p_random <= 1, spread >= 0, max_tries >= 1, choices >= 1, "
                f"transit_step >= step_width; got {cell}, {p_random}, {spread}, {max_tries}, {choices}, "
                f"{transit_step}"
            )
        self.cell, self.p_random, self.spread = float(cell), float(p_random), float(spread)
        self.max_tries, self.choices = int(max_tries), int(choices)
        self.transit_step = float(transit_step)
        self._params = np.array([self.cell, self.p_random, self.spread, self.max_tries, self.choices])

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        super().start(x_home, rng)
        k = x_home.shape[0]
        self.frontier = Frontier(self.cell, k)
        # per new direction k + 2 normals, drawn in one generator call into a buffer for the kernel
        self._draws = np.empty(k + 2)
        self._towards_goal = False
        self.frontier.visit_unchecked(self.x_home)

    # -- Direction Sampling's hooks ---------------------------------------------------------------------
    def observe(self, x: FloatArray) -> None:
        super().observe(x)
        self.frontier.visit_unchecked(x)

    def new_direction(self, x: FloatArray) -> FloatArray:
        """Towards the goal cell (chosen anew when visited or tried out); uniform with p_random."""
        self.rng.standard_normal(out=self._draws)
        out = np.empty(x.shape[0])
        self._towards_goal = self.frontier.aim(x, self._draws, self._params, out) >= 0
        return out

    def step(self) -> float:
        """The transit step through visited cells towards a goal, eps elsewhere."""
        # transit_step == step_width turns it off: no lookup on the hot path then
        if (
            self._towards_goal
            and self.transit_step > self.step_width
            and self.frontier.known(self._x_star, self._direction, self.transit_step)
        ):
            return self.transit_step
        return self.step_width

    # -- configuration and state ------------------------------------------------------------------------
    def config(self) -> dict[str, Any]:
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
        return {
            **super().state(),
            "towards_goal": np.array(self._towards_goal),
            **nested("frontier.", self.frontier.state()),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        super().set_state(state)
        self._towards_goal = bool(state["towards_goal"])
        self.frontier.set_state(part(state, "frontier."))
