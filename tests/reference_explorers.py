"""Pure-Python references of the built-in explorers, the kernels' specification: the explorers as they
were written before their algorithms moved into kernels (:mod:`gbds.exploration._ds_kernels` and its
siblings). tests/test_explorer_kernels.py holds every kernel explorer to its reference, bit for bit. The
frontier is a component of its own (its Python API is used here); the regions' and the learning-progress
arithmetic is the kernels' source run as Python (``py_func``), the rest plain numpy."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray, IntArray
from gbds.exploration._progress_kernels import _aim, _track
from gbds.exploration._regions_kernels import window_progress
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_DIRECTION, EVENT_NEW_TARGET, REACH, Proposal
from gbds.exploration.frontier import Frontier
from gbds.exploration.targets import path_unchecked
from gbds.robot.task_space import TaskSpace

_aim_kernel, _track_kernel, _window_progress = _aim.py_func, _track.py_func, window_progress.py_func
_REGION, _STEPS_LEFT = 0, 1


def _record_kernel(box, goal, competence, goals, competences, boxes, n_goals, recent, counts, interest):  # type: ignore[no-untyped-def]
    goals[n_goals, :] = goal
    competences[n_goals] = competence
    boxes[n_goals] = box
    recent[box, :-1] = recent[box, 1:].copy()
    recent[box, -1] = competence
    counts[box] += 1
    interest[box] = _window_progress(recent[box], counts[box])


class DirectionSampling:
    """x*_t = x*_{t-1} + eps dx / ||dx|| (eq. 1); a new direction when
    (x*_t - x*_{t-1})^T (x_t - x_{t-1}) < 0 (eq. 2), continuing from the position reached.

    Subclasses change :meth:`new_direction` (how the next direction is chosen) and :meth:`step`.

    Args:
        step_width: eps [m], the target step along a direction.
        home_period: every this many samples (from the first) the home posture q_home is commanded.
    """

    name: str = "ds"

    def __init__(self, step_width: float = 0.05, home_period: int = 100) -> None:
        self.step_width = step_width
        self.home_period = home_period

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


class GoalBabbling:
    """Paths of L targets from the current goal to a random other goal of the target set; after each
    path, with probability ``p_home``, a return home of L steps (joint-space interpolation).

    Args:
        targets: the target set X* (M, k) [m], M >= 1.
        steps: L, the targets per path (>= 1).
        p_home: the probability of a return home after a path to a goal.
        task_space: the targets' task space, when it holds an orientation (None: straight lines).
    """

    name: str = "gb"

    def __init__(
        self, targets: ArrayLike, steps: int = 5, p_home: float = 0.1, task_space: TaskSpace | None = None
    ) -> None:
        self.targets = np.asarray(targets, dtype=np.float64)
        self.steps = steps
        self.p_home = p_home
        self.task_space = task_space

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin a run at the home position.

        Args:
            x_home: the home position x_home (k,) [m], k as the targets'.
            rng: the generator that chooses goals and returns home.
        """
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


class Regions:
    """Boxes of k-D task space, split as goals accumulate, with each box's learning progress.

    Args:
        k: the task dimension.
        max_goals: a box holding more goals than this is split in two.
        window: the competences per box whose progress is its interest (even, >= 2).
    """

    def __init__(self, k: int, max_goals: int, window: int) -> None:
        self.k = k
        self.max_goals = max_goals
        self.window = window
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

    name: str = "active"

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
        self.cell, self.p_random, self.spread = cell, p_random, spread
        self.max_tries, self.choices, self.transit_step = max_tries, choices, transit_step
        self._params = np.array([self.cell, self.p_random, self.spread, self.max_tries, self.choices])

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin a run at the home position, its cell visited.

        Args:
            x_home: the home position x_home (k,) [m].
            rng: the generator that draws the directions and the goals.
        """
        k = x_home.shape[0]
        super().start(x_home, rng)
        self.frontier = Frontier(self.cell, k)
        # per new direction k + 2 normals, drawn in one generator call into a buffer for the kernel
        self._draws = np.empty(k + 2)
        self._towards_goal = False
        self.frontier.visit_unchecked(self.x_home)

    # -- Direction Sampling's hooks ---------------------------------------------------------------------
    def observe(self, x: FloatArray) -> None:
        """See where the robot went (eq. 2, as Direction Sampling) and mark its cell visited.

        Args:
            x: the position reached (k,) [m].
        """
        super().observe(x)
        self.frontier.visit_unchecked(x)

    def new_direction(self, x: FloatArray) -> FloatArray:
        """A direction towards the goal cell (chosen anew when visited or tried out); uniform with
        probability ``p_random`` or when no frontier cell is left.

        Args:
            x: the position the direction starts from (k,) [m].

        Returns:
            The unit direction (k,).
        """
        self.rng.standard_normal(out=self._draws)
        out = np.empty(x.shape[0])
        self._towards_goal = self.frontier.aim(x, self._draws, self._params, out) >= 0
        return out

    def step(self) -> float:
        """The length of the next target step along the direction.

        Returns:
            ``transit_step`` [m] towards a goal while the target and the point a transit step ahead lie
            in visited cells, else eps [m].
        """
        # transit_step == step_width turns it off: no lookup on the hot path then
        if (
            self._towards_goal
            and self.transit_step > self.step_width
            and self.frontier.known(self._x_star, self._direction, self.transit_step)
        ):
            return self.transit_step
        return self.step_width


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

    name: str = "progress"

    def __init__(
        self,
        step_width: float = 0.05,
        home_period: int = 100,
        max_goals: int = 40,
        progress_window: int = 20,
        p_any_region: float = 0.2,
        p_random: float = 0.05,
        spread: float = 0.2,
        goal_margin: float = 0.3,
    ) -> None:
        super().__init__(step_width, home_period)
        self.max_goals, self.progress_window, self.p_any_region = max_goals, progress_window, p_any_region
        self.p_random, self.spread, self.goal_margin = p_random, spread, goal_margin

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin a run at the home position: one unbounded region, no goal yet.

        Args:
            x_home: the home position x_home (k,) [m].
            rng: the generator that draws the directions, the regions and the goals.
        """
        k = x_home.shape[0]
        super().start(x_home, rng)
        self.regions = Regions(k, self.max_goals, self.progress_window)
        self._bounds = np.array([self.x_home, self.x_home])  # the box of reached positions (2, k) [m]
        self._goal = np.zeros(k)
        # the current goal's region (-1: no goal, a uniform direction) and the target steps left until
        # the target has covered the distance to the goal
        self._ints = np.array([-1, 0], dtype=np.int64)
        self._nearest = np.array([math.inf])  # the distance [m] from the goal to the nearest position reached
        self._normals = np.empty(k)
        self._params = np.array([self.p_any_region, self.spread, self.goal_margin, self.step_width])

    # -- Direction Sampling's hooks ---------------------------------------------------------------------
    def new_direction(self, x: FloatArray) -> FloatArray:
        """A direction towards a new goal in a region chosen by interest; uniform with probability
        ``p_random``.

        Args:
            x: the position the direction starts from (k,) [m].

        Returns:
            The unit direction (k,).
        """
        u = self.rng.random(3 + x.shape[0])  # uniform direction, uniform region, the region, the goal
        if u[0] < self.p_random:
            self._ints[_REGION] = -1
            return super().new_direction(x)
        self.rng.standard_normal(out=self._normals)
        r = self.regions
        out = np.empty(x.shape[0])
        _aim_kernel(
            x,
            u[1:],
            self._normals,
            r.lo,
            r.hi,
            r.interest,
            self._bounds,
            self._params,
            self._goal,
            self._ints,
            out,
        )
        self._nearest[0] = math.inf
        return out

    def step(self) -> float:
        """The length of the next target step along the direction, counted against the goal's distance.

        Returns:
            eps [m].
        """
        self._ints[_STEPS_LEFT] -= 1
        return self.step_width

    def observe(self, x: FloatArray) -> None:
        """See where the robot went (eq. 2, as Direction Sampling); end the goal's attempt when the target
        reached the goal, eq. 2 fired or the robot returns home, and record its competence.

        Args:
            x: the position reached (k,) [m].
        """
        homing = self._fresh  # set by propose for a return home: x is no attempt at the goal
        super().observe(x)
        if _track_kernel(x, homing, self._fresh, self._bounds, self._goal, self._ints, self._nearest):
            if self._nearest[0] < math.inf:
                self.regions.add(int(self._ints[_REGION]), self._goal, -float(self._nearest[0]))
            self._ints[_REGION] = -1
            if not self._fresh:  # the goal is reached: a new direction from where the robot is
                self._fresh = True
                self._x_star = np.array(x, dtype=np.float64)
