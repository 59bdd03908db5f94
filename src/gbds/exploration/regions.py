"""Regions of task space with an interest each: the learning-progress bookkeeping of SAGG-RIAC.

Baranes & Oudeyer (2013), *Active learning of inverse models with intrinsically motivated goal
exploration in robots*: task space is split into boxes as goals accumulate; a box that holds more than
``max_goals`` goals is cut in two along the widest spread of its goals, at their median. Each box keeps
the competences of its last ``window`` goals (competence: minus the distance [m] between a goal and the
nearest position reached for it), and its *interest* is the absolute competence progress over that
window: |mean of the newer half - mean of the older half| [m]. Boxes whose competence changes, up or down,
are where the learner is learning (or forgetting); boxes out of reach or mastered have none.

The outermost boxes are unbounded (the explorer never sees the robot, so it cannot know the workspace's
bounds); an explorer draws goals inside a box intersected with a bounded box of its own. Which box a
goal is drawn in (uniformly, or in proportion to the interest) is the explorer's choice
(:mod:`gbds.exploration._progress_kernels`). The arithmetic is :mod:`gbds.exploration._regions_kernels`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray, IntArray
from gbds._validation import as_int, task_dimension
from gbds.exceptions import CorruptRun
from gbds.exploration._regions_kernels import (
    BOXES,
    GOALS,
    RegionArrays,
    regions_add,
    regions_full,
)

__all__ = ["MAX_REGION_DIM", "Regions"]

#: The largest task dimension of the regions (their splits and goals are tuned on positions).
MAX_REGION_DIM = 3
#: Boxes and goals allocated at first (doubled when full).
_CAPACITY = 64


def _grown(a: NDArray[Any], size: int, fill: float, used: int) -> NDArray[Any]:
    new = np.full((size, *a.shape[1:]), fill, dtype=a.dtype)
    new[:used] = a[:used]
    return new


class Regions:
    """Boxes of k-D task space, split as goals accumulate, with each box's learning progress.

    Its state is :attr:`arrays` (:class:`~gbds.exploration._regions_kernels.RegionArrays`), which the
    learning-progress explorer's kernels change in place.

    Args:
        k: the task dimension.
        max_goals: a box holding more goals than this is split in two.
        window: the competences per box whose progress is its interest (even, >= 2).
    """

    def __init__(self, k: int, max_goals: int, window: int) -> None:
        self.k = task_dimension(k, MAX_REGION_DIM)
        self.max_goals = as_int(max_goals, "max_goals", minimum=2)
        self.window = as_int(window, "window", minimum=2)
        self.window -= self.window % 2  # two equal halves
        self.arrays = self._empty(_CAPACITY, _CAPACITY)
        self.arrays.sizes[BOXES] = 1

    def _empty(self, boxes: int, goals: int) -> RegionArrays:
        return RegionArrays(
            np.full((boxes, self.k), -np.inf),
            np.full((boxes, self.k), np.inf),
            np.zeros((boxes, self.window)),
            np.zeros(boxes, dtype=np.int64),
            np.zeros(boxes),
            np.zeros((goals, self.k)),
            np.zeros(goals),
            np.zeros(goals, dtype=np.int64),
            np.zeros(2, dtype=np.int64),
            self.max_goals,
        )

    def __len__(self) -> int:
        return int(self.arrays.sizes[BOXES])

    @property
    def n_goals(self) -> int:
        """The goals recorded so far."""
        return int(self.arrays.sizes[GOALS])

    @property
    def lo(self) -> FloatArray:
        """The boxes' lower bounds (R, k) [m] (-inf: unbounded), a view."""
        return self.arrays.lo[: len(self)]

    @property
    def hi(self) -> FloatArray:
        """The boxes' upper bounds (R, k) [m] (inf: unbounded), a view."""
        return self.arrays.hi[: len(self)]

    @property
    def recent(self) -> FloatArray:
        """Each box's last competences (R, window) [m], the newest last (zeros before the first), a view."""
        return self.arrays.recent[: len(self)]

    @property
    def counts(self) -> IntArray:
        """The goals in each box (R,), a view."""
        return self.arrays.counts[: len(self)]

    @property
    def interest(self) -> FloatArray:
        """Each box's interest (R,) [m], its competence progress, a view."""
        return self.arrays.interest[: len(self)]

    def add(self, box: int, goal: FloatArray, competence: float) -> None:
        """Record a goal's competence in its box; split the box when it holds too many goals.

        Args:
            box: the index of the box the goal was drawn in.
            goal: the goal (k,) [m].
            competence: minus the distance [m] between the goal and the nearest position reached for it.
        """
        if regions_full(self.arrays):
            self.grow()
        regions_add(self.arrays, box, np.asarray(goal, dtype=np.float64), float(competence))

    def grow(self) -> None:
        """Room for one more goal and one more box (the arrays doubled where full)."""
        a = self.arrays
        boxes, goals = len(self), self.n_goals
        box_room = len(a.lo) if boxes < len(a.lo) else 2 * len(a.lo)
        goal_room = len(a.goals) if goals < len(a.goals) else 2 * len(a.goals)
        self.arrays = RegionArrays(
            _grown(a.lo, box_room, -np.inf, boxes),
            _grown(a.hi, box_room, np.inf, boxes),
            _grown(a.recent, box_room, 0.0, boxes),
            _grown(a.counts, box_room, 0, boxes),
            _grown(a.interest, box_room, 0.0, boxes),
            _grown(a.goals, goal_room, 0.0, goals),
            _grown(a.competence, goal_room, 0.0, goals),
            _grown(a.box, goal_room, 0, goals),
            a.sizes,
            a.max_goals,
        )

    def goals(self) -> tuple[FloatArray, FloatArray, IntArray]:
        """Every goal recorded so far.

        Returns:
            The goals (G, k) [m], their competences (G,) [m] and the index of the box each lies in (G,).
        """
        g, a = self.n_goals, self.arrays
        return a.goals[:g].copy(), a.competence[:g].copy(), a.box[:g].copy()

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            The boxes' bounds ``lo``, ``hi`` (R, k) [m], ``recent`` competences (R, window) [m], ``counts``
            and ``interest`` (R,), and the ``goals`` (G, k) [m], their ``competence`` and ``box`` (G,).
        """
        goals, competence, box = self.goals()
        return {
            "lo": self.lo.copy(),
            "hi": self.hi.copy(),
            "recent": self.recent.copy(),
            "counts": self.counts.copy(),
            "interest": self.interest.copy(),
            "goals": goals,
            "competence": competence,
            "box": box,
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state; arrays that do not fit together raise :class:`CorruptRun`.

        Args:
            state: what :meth:`state` returned.
        """
        try:
            lo, hi = (np.array(state[n], dtype=np.float64) for n in ("lo", "hi"))
            recent, interest = (np.array(state[n], dtype=np.float64) for n in ("recent", "interest"))
            counts, box = (np.array(state[n], dtype=np.int64) for n in ("counts", "box"))
            goals = np.array(state["goals"], dtype=np.float64)
            competence = np.array(state["competence"], dtype=np.float64)
        except (KeyError, TypeError, ValueError) as exc:
            raise CorruptRun(f"regions state is incomplete: {exc}") from None
        r, g = len(lo), len(goals)
        if not (
            r >= 1
            and lo.shape == hi.shape == (r, self.k)
            and recent.shape == (r, self.window)
            and counts.shape == interest.shape == (r,)
            and goals.shape == (g, self.k)
            and competence.shape == box.shape == (g,)
            and ((box >= 0) & (box < r)).all()
            and int(counts.sum()) == g
        ):
            raise CorruptRun("regions state arrays do not fit together")
        a = self._empty(max(_CAPACITY, 2 * r), max(_CAPACITY, 2 * g))
        a.lo[:r], a.hi[:r], a.recent[:r], a.counts[:r], a.interest[:r] = lo, hi, recent, counts, interest
        a.goals[:g], a.competence[:g], a.box[:g] = goals, competence, box
        a.sizes[:] = r, g
        self.arrays = a
