"""Online Goal Babbling over a given target set (Algorithm 1): straight paths of L steps between
targets chosen at random, and now and then a return home. In a task space with orientation a path turns
the orientation on SO(3) (:func:`~gbds.exploration.targets.path`). The algorithm is
:mod:`gbds.exploration._gb_kernels`."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._state import restore, rng_state, set_rng_state
from gbds._typing import FloatArray
from gbds._validation import as_int, as_matrix, probability
from gbds.exceptions import CorruptRun, InvalidInput
from gbds.exploration._gb_kernels import GOAL, HOMING, STEP, gb_arrays, gb_observe, gb_path, gb_propose
from gbds.exploration.kernel_explorer import ExplorerKernels, KernelExplorer
from gbds.robot.task_kernels import STRAIGHT_PATH
from gbds.robot.task_space import TaskSpace

__all__ = ["GoalBabbling"]


class GoalBabbling(KernelExplorer):
    """Paths of L targets from the current goal to a random other goal of the target set; after each
    path, with probability ``p_home``, a return home of L steps (joint-space interpolation).

    Args:
        targets: the target set X* (M, k) [m], M >= 1.
        steps: L, the targets per path (>= 1).
        p_home: the probability of a return home after a path to a goal.
        task_space: the targets' task space, when it holds an orientation (None: straight lines).
    """

    name = "gb"
    kernels: ClassVar[ExplorerKernels] = ExplorerKernels(gb_propose, gb_observe)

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

    def initial_arrays(self, x_home: FloatArray) -> Any:
        """As if a return home had just ended at x_home: the first proposal starts a path to a goal.

        Args:
            x_home: the home position (k,) [m], k as the targets'.

        Returns:
            The :class:`~gbds.exploration._gb_kernels.GbArrays`.
        """
        if x_home.shape != self.targets.shape[1:]:
            raise InvalidInput(
                f"targets have {self.targets.shape[1]} axes but the task space has {x_home.size}"
            )
        space = self.task_space
        kind, scale = STRAIGHT_PATH if space is None else space.path_arguments
        return gb_arrays(x_home, self.targets, self.steps, self.p_home, kind, scale)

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
        a = self.arrays
        return {
            "from": a.start.copy(),
            "to": a.end.copy(),
            "goal": np.array(int(a.ints[GOAL])),
            "k": np.array(int(a.ints[STEP])),
            "homing": np.array(bool(a.ints[HOMING])),
            "rng": rng_state(self.rng),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`).

        Args:
            state: what :meth:`state` returned.
        """
        a = self.arrays
        restore(a.start, state["from"], "from")
        restore(a.end, state["to"], "to")
        ints = [np.reshape(state[n], 1)[0] for n in ("goal", "k", "homing")]
        restore(a.ints, np.array(ints, dtype=np.int64), "goal, k, homing")
        goal, k, homing = (int(v) for v in a.ints)
        if not (-1 <= goal < len(self.targets) and 0 <= k <= self.steps and homing in (0, 1)):
            raise CorruptRun(f"Goal Babbling state out of range: goal {goal}, k {k}, homing {homing}")
        set_rng_state(self.rng, state["rng"])
        gb_path(a)
