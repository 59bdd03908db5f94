"""Direction Sampling (Rolf 2013; the paper's eqs. 1-2): targets advance by a step width eps along a
random direction, a new direction is drawn when the robot stops following it, and every
``home_period`` samples the home posture is the target, so that exploration does not drift."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._state import rng_state, set_rng_state
from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_DIRECTION, Proposal

__all__ = ["DirectionSampling"]


class DirectionSampling:
    """x*_t = x*_{t-1} + eps dx / ||dx|| (eq. 1); a new direction when
    (x*_t - x*_{t-1})^T (x_t - x_{t-1}) < 0 (eq. 2), continuing from the position reached.

    step_width: eps [m]; home_period: every this many samples the home posture q_home is commanded.
    Subclasses change :meth:`new_direction` (how the next direction is chosen) and :meth:`step`.
    """

    name = "ds"

    def __init__(self, step_width: float = 0.05, home_period: int = 100) -> None:
        if not step_width > 0 or home_period < 1:
            raise InvalidInput(f"need step_width > 0 and home_period >= 1, got {step_width}, {home_period}")
        self.step_width, self.home_period = float(step_width), int(home_period)

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        self.rng = rng
        self.x_home = np.array(x_home, dtype=np.float64)
        self._t = 0
        self._x_star = self.x_home.copy()
        self._x_star_prev = self.x_home.copy()
        self._x_prev = self.x_home.copy()
        self._direction = np.zeros_like(self.x_home)
        self._fresh = True  # the next step starts a new direction

    def new_direction(self, x: FloatArray) -> FloatArray:
        """A unit direction (k,) to explore from the position x: uniform on the sphere."""
        d = self.rng.standard_normal(x.shape[0])
        return np.asarray(d / float(np.linalg.norm(d)))

    def propose(self) -> Proposal:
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
        return Proposal(self._x_star, -1.0, event)

    def step(self) -> float:
        """Length [m] of the next target step along the direction: eps."""
        return self.step_width

    def observe(self, x: FloatArray) -> None:
        moved = x - self._x_prev
        if not self._fresh and float(moved @ (self._x_star - self._x_star_prev)) < 0.0:
            # eq. 2: the robot no longer follows; go on from where it is, in a new direction
            self._fresh = True
            self._x_star = np.array(x, dtype=np.float64)
        elif self._fresh:
            self._x_star = np.array(x, dtype=np.float64)
        self._x_prev = np.array(x, dtype=np.float64)

    def config(self) -> dict[str, Any]:
        return {"method": self.name, "step_width": self.step_width, "home_period": self.home_period}

    def state(self) -> dict[str, NDArray[Any]]:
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
        self._t = int(state["t"])
        self._x_star = np.array(state["x_star"], dtype=np.float64)
        self._x_star_prev = np.array(state["x_star_prev"], dtype=np.float64)
        self._x_prev = np.array(state["x_prev"], dtype=np.float64)
        self._direction = np.array(state["direction"], dtype=np.float64)
        self._fresh = bool(state["fresh"])
        set_rng_state(self.rng, state["rng"])
