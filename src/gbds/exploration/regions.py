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
(:mod:`gbds.exploration._progress_kernels`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray, IntArray
from gbds._validation import as_int, task_dimension
from gbds.exceptions import CorruptRun
from gbds.exploration._progress_kernels import _record_kernel, _window_progress

__all__ = ["MAX_REGION_DIM", "Regions"]

#: The largest task dimension of the regions (their splits and goals are tuned on positions).
MAX_REGION_DIM = 3


class Regions:
    """Boxes of k-D task space, split as goals accumulate, with each box's learning progress.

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
        # the boxes' arrays hold room for more boxes than there are (the first n): a split appends one
        # without copying them all
        self._n = 1
        self._lo = np.full((64, self.k), -np.inf)
        self._hi = np.full((64, self.k), np.inf)
        self._recent = np.zeros((64, self.window))
        self._counts = np.zeros(64, dtype=np.int64)
        self._interest = np.zeros(64)
        self._goals = np.zeros((64, self.k))
        self._competence = np.zeros(64)
        self._box = np.zeros(64, dtype=np.int64)
        self.n_goals = 0

    def __len__(self) -> int:
        return self._n

    @property
    def lo(self) -> FloatArray:
        """The boxes' lower bounds (R, k) [m] (-inf: unbounded), a view."""
        return self._lo[: self._n]

    @property
    def hi(self) -> FloatArray:
        """The boxes' upper bounds (R, k) [m] (inf: unbounded), a view."""
        return self._hi[: self._n]

    @property
    def recent(self) -> FloatArray:
        """Each box's last competences (R, window) [m], the newest last (zeros before the first), a view."""
        return self._recent[: self._n]

    @property
    def counts(self) -> IntArray:
        """The goals in each box (R,), a view."""
        return self._counts[: self._n]

    @property
    def interest(self) -> FloatArray:
        """Each box's interest (R,) [m], its competence progress, a view."""
        return self._interest[: self._n]

    def add(self, box: int, goal: FloatArray, competence: float) -> None:
        """Record a goal's competence in its box; split the box when it holds too many goals.

        Args:
            box: the index of the box the goal was drawn in.
            goal: the goal (k,) [m].
            competence: minus the distance [m] between the goal and the nearest position reached for it.
        """
        if self.n_goals == len(self._goals):
            grow = len(self._goals)
            self._goals = np.concatenate([self._goals, np.zeros((grow, self.k))])
            self._competence = np.concatenate([self._competence, np.zeros(grow)])
            self._box = np.concatenate([self._box, np.zeros(grow, dtype=np.int64)])
        _record_kernel(
            box,
            goal,
            competence,
            self._goals,
            self._competence,
            self._box,
            self.n_goals,
            self._recent,
            self._counts,
            self._interest,
        )
        self.n_goals += 1
        if self.counts[box] > self.max_goals:
            self._split(box)

    def _split(self, box: int) -> None:
        """Cut a box along its goals' widest spread at their median: the lower half keeps the index."""
        rows = np.flatnonzero(self._box[: self.n_goals] == box)
        pts = self._goals[rows]
        axis = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
        cut = float(np.median(pts[:, axis]))
        upper = pts[:, axis] >= cut
        if upper.all() or not upper.any():  # every goal on one side: no cut separates them
            return
        new = self._n
        self._reserve(new + 1)
        self._n += 1
        self._lo[new], self._hi[new] = self._lo[box], self._hi[box]
        self._hi[box, axis] = self._lo[new, axis] = cut
        self._box[rows[upper]] = new
        for b, mine in ((box, rows[~upper]), (new, rows[upper])):
            last = self._competence[mine[-self.window :]]  # rows are in the order the goals came
            self._recent[b] = 0.0
            self._recent[b, self.window - len(last) :] = last
            self._counts[b] = len(mine)
            self._interest[b] = _window_progress(self._recent[b], self._counts[b])

    def _reserve(self, boxes: int) -> None:
        """Room for ``boxes`` boxes in the boxes' arrays (doubled when short)."""
        capacity = len(self._lo)
        if boxes <= capacity:
            return
        size = max(boxes, 2 * capacity)
        n = self._n
        for name, fill in (
            ("_lo", -np.inf),
            ("_hi", np.inf),
            ("_recent", 0.0),
            ("_counts", 0),
            ("_interest", 0.0),
        ):
            old = getattr(self, name)
            new = np.full((size, *old.shape[1:]), fill, dtype=old.dtype)
            new[:n] = old[:n]
            setattr(self, name, new)

    def goals(self) -> tuple[FloatArray, FloatArray, IntArray]:
        """Every goal recorded so far.

        Returns:
            The goals (G, k) [m], their competences (G,) [m] and the index of the box each lies in (G,).
        """
        g = self.n_goals
        return self._goals[:g].copy(), self._competence[:g].copy(), self._box[:g].copy()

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
        self._n = 1
        self._reserve(r)
        self._n = r
        self._lo[:r], self._hi[:r], self._recent[:r], self._counts[:r], self._interest[:r] = (
            lo,
            hi,
            recent,
            counts,
            interest,
        )
        capacity = max(64, 2 * g)
        self._goals = np.zeros((capacity, self.k))
        self._competence = np.zeros(capacity)
        self._box = np.zeros(capacity, dtype=np.int64)
        self._goals[:g], self._competence[:g], self._box[:g] = goals, competence, box
        self.n_goals = g
