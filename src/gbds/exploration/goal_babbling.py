"""Online Goal Babbling over a given target set (Algorithm 1): straight paths of L steps between
targets chosen at random, and now and then a return home. In a task space with orientation a path turns
the orientation on SO(3) (:func:`~gbds.exploration.targets.path_unchecked`)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._state import rng_state, set_rng_state
from gbds._typing import FloatArray
from gbds._validation import as_int, as_matrix, probability
from gbds.exceptions import InvalidInput
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_TARGET, REACH, Proposal
from gbds.exploration.targets import path_unchecked
from gbds.robot.task_space import TaskSpace

__all__ = ["GoalBabbling"]


class GoalBabbling:
    """Paths of L targets from the current goal to a random other goal of the target set; after each
    path, with probability ``p_home``, a return home of L steps (joint-space interpolation).

    Args:
        targets: the target set X* (M, k) [m], M >= 1.
        steps: L, the targets per path (>= 1).
        p_home: the probability of a return home after a path to a goal.
        task_space: the targets' task space, when it holds an orientation (None: straight lines).
    """

    name = "gb"

    def __init__(
        self, targets: ArrayLike, steps: int = 5, p_home: float = 0.1, task_space: TaskSpace | None = None
    ) -> None:
        self.targets = as_matrix(targets, np.asarray(targets).shape[-1], "targets")
        if len(self.targets) < 1:
            raise InvalidInput("Goal Babbling needs at least one target")
        if task_space is not None and task_space.k != self.targets.shape[1]:
            raise InvalidInput(
                f"targets have {self.targets.shape[1]} axes but the task space {task_space.describe()} "
                f"has {task_space.k}"
            )
        self.steps = as_int(steps, "steps", minimum=1)
        self.p_home = probability(p_home, "p_home")
        self.task_space = task_space

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin a run at the home position.

        Args:
            x_home: the home position x_home (k,) [m], k as the targets'.
            rng: the generator that chooses goals and returns home.
        """
        if x_home.shape != self.targets.shape[1:]:
            raise InvalidInput(
                f"targets have {self.targets.shape[1]} axes but the task space has {x_home.size}"
            )
        self.rng = rng
        self.x_home = np.array(x_home, dtype=np.float64)
        # As if a return home had just ended at x_home, where the learner's first prototype sits: the
        # first proposal starts a path to a goal (a return home never follows one).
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
        self._path = path_unchecked(self._from, self._to, self.steps, self.task_space)

    def propose(self) -> Proposal:
        """The next target on the path, a new path after L of them.

        Returns:
            x*_k = (k/L) x_end + (1 - k/L) x_start (the orientation on SO(3)); on a return home, the
            fraction k/L of the joint-space interpolation, else :data:`~gbds.exploration.explorer.REACH`;
            the event of a new path.
        """
        event = 0
        if self._k == self.steps:
            self._next_path()
            event = EVENT_HOME if self._homing else EVENT_NEW_TARGET
        self._k += 1
        return Proposal(self._path[self._k - 1], self._k / self.steps if self._homing else REACH, event)

    def observe(self, x: FloatArray) -> None:
        """Nothing: Goal Babbling follows its paths whatever the robot reached.

        Args:
            x: the position reached (k,) [m].
        """

    def config(self) -> dict[str, Any]:
        """The parameters, for the run's ``config.json``.

        Returns:
            ``method``, ``steps`` (L), ``p_home`` and the ``targets`` (M, k) [m] as lists.
        """
        return {
            "method": self.name,
            "steps": self.steps,
            "p_home": self.p_home,
            "targets": self.targets.tolist(),
        }

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            The path's ends ``from`` and ``to`` (k,) [m], the ``goal``'s row, the step ``k`` on the path,
            whether it is a return home (``homing``) and the generator's state (``rng``).
        """
        return {
            "from": self._from.copy(),
            "to": np.array(self._to, dtype=np.float64),
            "goal": np.array(self._goal),
            "k": np.array(self._k),
            "homing": np.array(self._homing),
            "rng": rng_state(self.rng),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`).

        Args:
            state: what :meth:`state` returned.
        """
        self._from = np.array(state["from"], dtype=np.float64)
        self._to = np.array(state["to"], dtype=np.float64)
        self._goal = int(state["goal"])
        self._k = int(state["k"])
        self._homing = bool(state["homing"])
        set_rng_state(self.rng, state["rng"])
        self._path = path_unchecked(self._from, self._to, self.steps, self.task_space)
