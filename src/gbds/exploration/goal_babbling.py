"""Online Goal Babbling over a given target set (Algorithm 1): straight paths of L steps between
targets chosen at random, and now and then a return home."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._state import rng_state, set_rng_state
from gbds._typing import FloatArray
from gbds._validation import as_matrix
from gbds.exceptions import InvalidInput
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_TARGET, Proposal

__all__ = ["GoalBabbling"]


class GoalBabbling:
    """Paths of ``steps`` (L) targets from the current goal to a random other goal of ``targets`` (M, k);
    after each path, with probability ``p_home``, a return home of L steps (joint-space interpolation)."""

    name = "gb"

    def __init__(self, targets: ArrayLike, steps: int = 10, p_home: float = 0.1) -> None:
        self.targets = as_matrix(targets, np.asarray(targets).shape[-1], "targets")
        if len(self.targets) < 1:
            raise InvalidInput("Goal Babbling needs at least one target")
        if steps < 1 or not 0.0 <= p_home <= 1.0:
            raise InvalidInput(f"need steps >= 1 and 0 <= p_home <= 1, got {steps}, {p_home}")
        self.steps, self.p_home = int(steps), float(p_home)

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        if x_home.shape != self.targets.shape[1:]:
            raise InvalidInput(
                f"targets have {self.targets.shape[1]} axes but the task space has {x_home.size}"
            )
        self.rng = rng
        self.x_home = np.array(x_home, dtype=np.float64)
        # The first sample is the home posture itself: the learner's first prototype sits there.
        self._from = self.x_home.copy()
        self._to = self.x_home.copy()
        self._goal = -1
        self._k = self.steps
        self._homing = True

    def _next_path(self) -> None:
        self._from = self._to
        if not self._homing and self.rng.random() < self.p_home:
            self._homing = True
            self._to = self.x_home
        else:
            self._homing = False
            m = len(self.targets)
            goal = int(self.rng.integers(m - 1)) if m > 1 else 0
            if m > 1 and goal >= self._goal >= 0:
                goal += 1  # never the goal just reached
            self._goal = goal
            self._to = self.targets[goal]
        self._k = 0

    def propose(self) -> Proposal:
        event = 0
        if self._k == self.steps:
            self._next_path()
            event = EVENT_HOME if self._homing else EVENT_NEW_TARGET
        self._k += 1
        frac = self._k / self.steps
        x_star = (1.0 - frac) * self._from + frac * self._to
        return Proposal(x_star, frac if self._homing else -1.0, event)

    def observe(self, x: FloatArray) -> None:
        """Goal Babbling follows its paths whatever the robot reached."""

    def config(self) -> dict[str, Any]:
        return {
            "method": self.name,
            "steps": self.steps,
            "p_home": self.p_home,
            "targets": self.targets.tolist(),
        }

    def state(self) -> dict[str, NDArray[Any]]:
        return {
            "from": self._from.copy(),
            "to": np.array(self._to, dtype=np.float64),
            "goal": np.array(self._goal),
            "k": np.array(self._k),
            "homing": np.array(self._homing),
            "rng": rng_state(self.rng),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        self._from = np.array(state["from"], dtype=np.float64)
        self._to = np.array(state["to"], dtype=np.float64)
        self._goal = int(state["goal"])
        self._k = int(state["k"])
        self._homing = bool(state["homing"])
        set_rng_state(self.rng, state["rng"])
