"""Active Direction Sampling: Direction Sampling whose new directions head for undiscovered workspace.

The paper's conclusion asks for "a more active choice of directions towards undiscovered areas". This
explorer keeps an occupancy grid of the positions it reached (cells of edge ``cell`` [m]) and its
frontier: unvisited cells next to visited ones. It holds a *goal*, a frontier cell near where it is,
and every new direction points at that goal (with a little spread), until the goal is visited or has
been tried ``max_tries`` times without success (then it counts as unreachable and is dropped). With
probability ``p_random`` a direction is uniform, as in plain Direction Sampling. Eq. 2's stop rule and
the returns home are those of :class:`~gbds.explorers.direction.DirectionSampling`, unchanged.

Cost: one voxel lookup per sample, a vector difference per direction change, and a scan of the
frontier only when a new goal is chosen.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds.exceptions import InvalidInput
from gbds.explorers.direction import DirectionSampling
from gbds.voxels import OccupancyGrid, voxel_centres

__all__ = ["ActiveDirectionSampling"]

FloatArray = NDArray[np.float64]
_BITS = 21  # the key layout of gbds.voxels: 21 bits per axis
_SHELLS = 3  # cells around the robot searched for a goal before the whole frontier is


def _packed(delta: tuple[int, ...]) -> int:
    """The key offset of a cell offset ``delta`` (cells per axis)."""
    return sum(d << (_BITS * axis) for axis, d in enumerate(delta))


class ActiveDirectionSampling(DirectionSampling):
    """Direction Sampling towards frontier cells of the visited task space.

    cell: occupancy cell edge [m]; p_random: probability of a uniform direction; spread: the standard
    deviation of the random part added to the unit direction towards the goal; max_tries: attempts
    (directions towards one goal that ended before reaching it) before the goal is dropped;
    choices: a new goal is drawn uniformly among this many nearest frontier cells.
    """

    name = "active"

    def __init__(
        self,
        step_width: float = 0.05,
        home_period: int = 100,
        cell: float = 0.1,
        p_random: float = 0.05,
        spread: float = 0.2,
        max_tries: int = 6,
        choices: int = 1,
    ) -> None:
        super().__init__(step_width, home_period)
        if not (cell > 0 and 0 <= p_random <= 1 and spread >= 0 and max_tries >= 1 and choices >= 1):
            raise InvalidInput(
                "need cell > 0, 0 <= p_random <= 1, spread >= 0, max_tries >= 1, choices >= 1; got "
                f"{cell}, {p_random}, {spread}, {max_tries}, {choices}"
            )
        self.cell, self.p_random, self.spread = float(cell), float(p_random), float(spread)
        self.max_tries, self.choices = int(max_tries), int(choices)

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        super().start(x_home, rng)
        k = x_home.shape[0]
        self.grid = OccupancyGrid(self.cell, k)
        deltas = [delta for delta in itertools.product((-1, 0, 1), repeat=k) if any(delta)]
        self._offsets = [_packed(delta) for delta in deltas]
        self._steps = np.array(deltas, dtype=np.float64) * self.cell  # [m], centre to neighbour centre
        # key offsets of the cells at Chebyshev distance 1.._SHELLS, nearest first, per shell
        self._shells = [
            [
                _packed(delta)
                for delta in sorted(
                    (d for d in itertools.product(range(-r, r + 1), repeat=k) if max(map(abs, d)) == r),
                    key=lambda d: sum(v * v for v in d),
                )
            ]
            for r in range(1, _SHELLS + 1)
        ]
        # frontier cells: key -> row in the arrays below (rows of visited or dropped cells are dead)
        self._row: dict[int, int] = {}
        self._allocate(256)
        self._n = 0
        self._goal = -1  # row of the current goal, -1: none
        self._visit(self.x_home)

    def _allocate(self, capacity: int) -> None:
        k = self.x_home.shape[0]
        self._keys = np.zeros(capacity, dtype=np.int64)
        self._centres = np.zeros((capacity, k))  # cell centres [m], kept so goal choice does no key math
        self._tries = np.zeros(capacity, dtype=np.int64)
        self._alive = np.zeros(capacity, dtype=bool)

    # -- the frontier -----------------------------------------------------------------------------------
    def _visit(self, x: FloatArray) -> None:
        key = self.grid.key(x)  # one key computation per sample: add() would compute it again
        if not self.grid.add_key(key):
            return
        row = self._row.pop(key, -1)
        if row >= 0:
            self._alive[row] = False
            if row == self._goal:
                self._goal = -1
        centre = voxel_centres(np.array([key]), self.cell, self._centres.shape[1])[0]
        for off, step in zip(self._offsets, self._steps, strict=True):
            nk = key + off
            if nk not in self._row and not self.grid.has_key(nk):
                self._push(nk, centre + step)

    def _push(self, key: int, centre: FloatArray) -> None:
        n = self._n
        if n == len(self._keys):
            old = (self._keys, self._centres, self._tries, self._alive)
            self._allocate(2 * n)
            for new, kept in zip((self._keys, self._centres, self._tries, self._alive), old, strict=True):
                new[:n] = kept
        self._keys[n] = key
        self._centres[n] = centre
        self._tries[n] = 0
        self._alive[n] = True
        self._row[key] = n
        self._n += 1

    def _choose_goal(self, x: FloatArray) -> int:
        # Most goals lie a cell or two away: look there first, through the key arithmetic, before a scan
        # of the whole frontier (thousands of cells).
        here = self.grid.key(x)
        for shell in self._shells:
            rows = [r for r in (self._row.get(here + off, -1) for off in shell) if r >= 0 and self._alive[r]]
            if rows:
                d2 = ((self._centres[rows] - x) ** 2).sum(axis=1)
                m = min(self.choices, len(rows))
                nearest = np.argsort(d2, kind="stable")[:m]
                return int(rows[int(nearest[int(self.rng.integers(m))])])
        alive = np.flatnonzero(self._alive[: self._n])
        if alive.size == 0:
            return -1
        d2 = ((self._centres[alive] - x) ** 2).sum(axis=1)
        m = min(self.choices, alive.size)
        nearest = np.argpartition(d2, m - 1)[:m]
        return int(alive[nearest[int(self.rng.integers(m))]])

    def _drop(self, row: int) -> None:
        # the key stays in _row: a dropped (unreachable) cell must not come back as a fresh frontier cell
        self._alive[row] = False

    # -- Direction Sampling's hooks ---------------------------------------------------------------------
    def observe(self, x: FloatArray) -> None:
        super().observe(x)
        self._visit(x)

    def new_direction(self, x: FloatArray) -> FloatArray:
        """Towards the goal cell (chosen anew when visited or tried out); uniform with p_random."""
        if self.rng.random() < self.p_random:
            return super().new_direction(x)
        if self._goal >= 0:
            # the last direction towards this goal ended before the goal was visited
            self._tries[self._goal] += 1
            if self._tries[self._goal] >= self.max_tries:
                self._drop(self._goal)
                self._goal = -1
        if self._goal < 0:
            self._goal = self._choose_goal(x)
            if self._goal < 0:
                return super().new_direction(x)
        d = self._centres[self._goal] - x
        norm = float(np.linalg.norm(d))
        d = d / norm if norm > 0 else self.rng.standard_normal(x.shape[0])
        d = d + self.spread * self.rng.standard_normal(x.shape[0])
        return np.asarray(d / float(np.linalg.norm(d)))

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
        }

    def state(self) -> dict[str, NDArray[Any]]:
        # the visited set is stored in insertion order: a set's iteration order is not part of the state,
        # but the frontier rows' order is, and it follows from the visits
        return {
            **super().state(),
            "visited": self.grid.keys(),
            "frontier_keys": self._keys[: self._n].copy(),
            "frontier_centres": self._centres[: self._n].copy(),
            "frontier_tries": self._tries[: self._n].copy(),
            "frontier_alive": self._alive[: self._n].copy(),
            "goal": np.array(self._goal),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        super().set_state(state)
        self.grid = OccupancyGrid(self.cell, self.x_home.shape[0])
        self.grid.add_keys(state["visited"])
        n = len(state["frontier_keys"])
        self._allocate(max(256, 1 << max(n - 1, 1).bit_length()))
        self._keys[:n] = state["frontier_keys"]
        self._centres[:n] = state["frontier_centres"]
        self._tries[:n] = state["frontier_tries"]
        self._alive[:n] = state["frontier_alive"]
        self._n = n
        self._row = {int(self._keys[r]): r for r in range(n) if not self.grid.has_key(int(self._keys[r]))}
        self._goal = int(state["goal"])
