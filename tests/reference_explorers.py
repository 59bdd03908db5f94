"""Pure-Python references of the built-in explorers, the kernels' specification: the explorers as they
were written before their algorithms moved into kernels (:mod:`gbds.exploration._ds_kernels` and its
siblings). tests/test_explorer_kernels.py holds every kernel explorer to its reference, bit for bit. The
frontier is a component of its own (its Python API is used here); the regions' and the learning-progress
arithmetic is the kernels' source run as Python (``py_func``), the rest plain numpy."""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

import gbds.exploration
from gbds._typing import FloatArray, IntArray
from gbds.exploration._progress_kernels import _aim, _track
from gbds.exploration._regions_kernels import window_progress
from gbds.exploration.explorer import EVENT_HOME, EVENT_NEW_DIRECTION, EVENT_NEW_TARGET, REACH, Proposal
from gbds.exploration.frontier import Frontier
from gbds.exploration.targets import path_unchecked
from gbds.robot.task_space import TaskSpace

_aim_kernel, _track_kernel, _window_progress = (_aim.py_func, _track.py_func, window_progress.py_func)
_REGION, _STEPS_LEFT = (0, 1)


def _record_kernel(
    box: int,
    goal: FloatArray,
    competence: float,
    goals: FloatArray,
    competences: FloatArray,
    boxes: IntArray,
    n_goals: int,
    recent: FloatArray,
    counts: IntArray,
    interest: FloatArray,
) -> None:
    goals[n_goals, :] = goal
    competences[n_goals] = competence
    boxes[n_goals] = box
    recent[box, :-1] = recent[box, 1:].copy()
    recent[box, -1] = competence
    counts[box] += 1
    interest[box] = _window_progress(recent[box], counts[box])


class DirectionSampling:
    name: str = "ds"
    step_width: float
    home_period: int

    def __init__(self, **params: Any) -> None:
        # the parameters and defaults of the explorer this one is the reference of
        real = getattr(gbds.exploration, type(self).__name__)
        defaults = {n: p.default for n, p in inspect.signature(real).parameters.items()}
        self.__dict__.update({**defaults, **params})

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        self.rng = rng
        self.x_home = np.array(x_home, dtype=np.float64)
        self._t = 0
        self._x_star = self.x_home.copy()
        self._x_star_prev = self.x_home.copy()
        self._x_prev = self.x_home.copy()
        self._direction = np.zeros_like(self.x_home)
        self._fresh = True

    def new_direction(self, x: FloatArray) -> FloatArray:
        d = np.asarray(self.rng.standard_normal(x.shape[0]))
        norm = math.sqrt(sum(v * v for v in d.tolist()))
        return d / norm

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
        return Proposal(self._x_star, REACH, event)

    def step(self) -> float:
        return self.step_width

    def observe(self, x: FloatArray) -> None:
        moved = x - self._x_prev
        if not self._fresh and float(moved @ (self._x_star - self._x_star_prev)) < 0.0:
            self._fresh = True
            self._x_star = np.array(x, dtype=np.float64)
        elif self._fresh:
            self._x_star = np.array(x, dtype=np.float64)
        self._x_prev = np.array(x, dtype=np.float64)


class GoalBabbling:
    name: str = "gb"

    def __init__(
        self, targets: ArrayLike, steps: int = 5, p_home: float = 0.1, task_space: TaskSpace | None = None
    ) -> None:
        self.targets = np.asarray(targets, dtype=np.float64)
        self.steps = steps
        self.p_home = p_home
        self.task_space = task_space

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        self.rng = rng
        self.x_home = np.array(x_home, dtype=np.float64)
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
                goal += 1
            self._goal = goal
            self._to = self.targets[goal]
        self._k = 0
        self._path = path_unchecked(self._from, self._to, self.steps, self.task_space)

    def propose(self) -> Proposal:
        event = 0
        if self._k == self.steps:
            self._next_path()
            event = EVENT_HOME if self._homing else EVENT_NEW_TARGET
        self._k += 1
        return Proposal(self._path[self._k - 1], self._k / self.steps if self._homing else REACH, event)

    def observe(self, x: FloatArray) -> None:
        pass


class Regions:
    def __init__(self, k: int, max_goals: int, window: int) -> None:
        self.k = k
        self.max_goals = max_goals
        self.window = window
        self.window -= self.window % 2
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
        return self._lo[: self._n]

    @property
    def hi(self) -> FloatArray:
        return self._hi[: self._n]

    @property
    def recent(self) -> FloatArray:
        return self._recent[: self._n]

    @property
    def counts(self) -> IntArray:
        return self._counts[: self._n]

    @property
    def interest(self) -> FloatArray:
        return self._interest[: self._n]

    def add(self, box: int, goal: FloatArray, competence: float) -> None:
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
        rows = np.flatnonzero(self._box[: self.n_goals] == box)
        pts = self._goals[rows]
        axis = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
        cut = float(np.median(pts[:, axis]))
        upper = pts[:, axis] >= cut
        if upper.all() or not upper.any():
            return
        new = self._n
        self._reserve(new + 1)
        self._n += 1
        self._lo[new], self._hi[new] = (self._lo[box], self._hi[box])
        self._hi[box, axis] = self._lo[new, axis] = cut
        self._box[rows[upper]] = new
        for b, mine in ((box, rows[~upper]), (new, rows[upper])):
            last = self._competence[mine[-self.window :]]
            self._recent[b] = 0.0
            self._recent[b, self.window - len(last) :] = last
            self._counts[b] = len(mine)
            self._interest[b] = _window_progress(self._recent[b], self._counts[b])

    def _reserve(self, boxes: int) -> None:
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
        g = self.n_goals
        return (self._goals[:g].copy(), self._competence[:g].copy(), self._box[:g].copy())


class ActiveDirectionSampling(DirectionSampling):
    name: str = "active"
    cell: float
    p_random: float
    spread: float
    max_tries: int
    choices: int
    transit_step: float

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._params = np.array([self.cell, self.p_random, self.spread, self.max_tries, self.choices])

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        k = x_home.shape[0]
        super().start(x_home, rng)
        self.frontier = Frontier(self.cell, k)
        self._draws = np.empty(k + 2)
        self._towards_goal = False
        self.frontier.visit_unchecked(self.x_home)

    def observe(self, x: FloatArray) -> None:
        super().observe(x)
        self.frontier.visit_unchecked(x)

    def new_direction(self, x: FloatArray) -> FloatArray:
        self.rng.standard_normal(out=self._draws)
        out = np.empty(x.shape[0])
        self._towards_goal = self.frontier.aim(x, self._draws, self._params, out) >= 0
        return out

    def step(self) -> float:
        if (
            self._towards_goal
            and self.transit_step > self.step_width
            and self.frontier.known(self._x_star, self._direction, self.transit_step)
        ):
            return self.transit_step
        return self.step_width


class LearningProgress(DirectionSampling):
    name: str = "progress"
    max_goals: int
    progress_window: int
    p_any_region: float
    p_random: float
    spread: float
    goal_margin: float

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        k = x_home.shape[0]
        super().start(x_home, rng)
        self.regions = Regions(k, self.max_goals, self.progress_window)
        self._bounds = np.array([self.x_home, self.x_home])
        self._goal = np.zeros(k)
        self._ints = np.array([-1, 0], dtype=np.int64)
        self._nearest = np.array([math.inf])
        self._normals = np.empty(k)
        self._params = np.array([self.p_any_region, self.spread, self.goal_margin, self.step_width])

    def new_direction(self, x: FloatArray) -> FloatArray:
        u = self.rng.random(3 + x.shape[0])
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
        self._ints[_STEPS_LEFT] -= 1
        return self.step_width

    def observe(self, x: FloatArray) -> None:
        homing = self._fresh
        super().observe(x)
        if _track_kernel(x, homing, self._fresh, self._bounds, self._goal, self._ints, self._nearest):
            if self._nearest[0] < math.inf:
                self.regions.add(int(self._ints[_REGION]), self._goal, -float(self._nearest[0]))
            self._ints[_REGION] = -1
            if not self._fresh:
                self._fresh = True
                self._x_star = np.array(x, dtype=np.float64)
