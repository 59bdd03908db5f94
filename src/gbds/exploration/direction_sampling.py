"""Direction Sampling (Rolf 2013; the paper's eqs. 1-2): targets advance by a step width eps along a
random direction, a new direction is drawn when the robot stops following it, and every
``home_period`` samples the home posture is the target, so that exploration does not drift."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._state import rng_state, set_rng_state
from gbds._typing import FloatArray
from gbds._validation import as_int, positive_float
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_DIRECTION, REACH, Proposal

__all__ = ["DirectionSampling"]


class DirectionSampling:
    """x*_t = x*_{t-1} + eps dx / ||dx|| (eq. 1); a new direction when
    (x*_t - x*_{t-1})^T (x_t - x_{t-1}) < 0 (eq. 2), continuing from the position reached.

    Subclasses change :meth:`new_direction` (how the next direction is chosen) and :meth:`step`.

    Args:
        step_width: eps [m], the target step along a direction.
        home_period: every this many samples (from the first) the home posture q_home is commanded.
    """

    name = "ds"

    def __init__(self, step_width: float = 0.05, home_period: int = 100) -> None:
        self.step_width = positive_float(step_width, "step_width", "m")
        self.home_period = as_int(home_period, "home_period", minimum=1)

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin a run at the home position.

        Args:
            x_home: the home position x_home (k,) [m].
            rng: the generator that draws the directions.
        """
        self.rng = rng
        self.x_home = np.array(x_home, dtype=np.float64)
        self._t = 0
        self._x_star = self.x_home.copy()
        self._x_star_prev = self.x_home.copy()
        self._x_prev = self.x_home.copy()
        self._direction = np.zeros_like(self.x_home)
        self._fresh = True  # the next step starts a new direction

    def new_direction(self, x: FloatArray) -> FloatArray:
        """A direction to explore from a position: uniform on the unit sphere.

        Args:
            x: the position the direction starts from (k,) [m].

        Returns:
            The unit direction (k,).
        """
        d = np.asarray(self.rng.standard_normal(x.shape[0]))
        # the squares summed in order, as the compiled loop sums them: np.linalg.norm's BLAS dot product
        # may fuse multiply and add on some processors and not on others, which made the bits a machine's
        norm = math.sqrt(sum(v * v for v in d.tolist()))
        return d / norm

    def propose(self) -> Proposal:
        """The next target: home every ``home_period`` samples, else a step along the direction.

        Returns:
            x*_t (eq. 1) with :data:`~gbds.exploration.explorer.REACH`, or x_home with the fraction 1
            (straight home); the event of a new direction or a return home.
        """
        t = self._t
        self._t += 1
        if t % self.home_period == 0:
            self._fresh = True
            self._x_star = self.x_home.copy()
            return Proposal(self._x_star, 1.0, EVENT_HOME)
        event = 0
        if self._fresh:
            self._direction = self.new_direction(self._x_prev)
            self._fresh = False
            event = EVENT_NEW_DIRECTION
        self._x_star_prev = self._x_star
        self._x_star = self._x_star + self.step() * self._direction
        return Proposal(self._x_star, REACH, event)

    def step(self) -> float:
        """The length of the next target step along the direction.

        Returns:
            eps [m].
        """
        return self.step_width

    def observe(self, x: FloatArray) -> None:
        """See where the robot went: a new direction from x when it stopped following (eq. 2).

        Args:
            x: the position reached (k,) [m].
        """
        moved = x - self._x_prev
        if not self._fresh and float(moved @ (self._x_star - self._x_star_prev)) < 0.0:
            # eq. 2: the robot no longer follows; go on from where it is, in a new direction
            self._fresh = True
            self._x_star = np.array(x, dtype=np.float64)
        elif self._fresh:
            self._x_star = np.array(x, dtype=np.float64)
        self._x_prev = np.array(x, dtype=np.float64)

    def config(self) -> dict[str, Any]:
        """The parameters, for the run's ``config.json``.

        Returns:
            ``method``, ``step_width`` (eps) [m] and ``home_period``.
        """
        return {"method": self.name, "step_width": self.step_width, "home_period": self.home_period}

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            The sample count ``t``, the targets ``x_star`` and ``x_star_prev`` (k,) [m], the last position
            ``x_prev`` [m], the unit ``direction``, whether the next step starts a new one (``fresh``) and
            the generator's state (``rng``).
        """
        return {
            "t": np.array(self._t),
            "x_star": self._x_star.copy(),
            "x_star_prev": self._x_star_prev.copy(),
            "x_prev": self._x_prev.copy(),
            "direction": self._direction.copy(),
            "fresh": np.array(self._fresh),
            "rng": rng_state(self.rng),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`).

        Args:
            state: what :meth:`state` returned.
        """
        self._t = int(state["t"])
        self._x_star = np.array(state["x_star"], dtype=np.float64)
        self._x_star_prev = np.array(state["x_star_prev"], dtype=np.float64)
        self._x_prev = np.array(state["x_prev"], dtype=np.float64)
        self._direction = np.array(state["direction"], dtype=np.float64)
        self._fresh = bool(state["fresh"])
        set_rng_state(self.rng, state["rng"])
