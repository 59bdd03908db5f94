"""The coal collision backend: self-collision, and obstacles and the floor, through Pinocchio and coal.

A :class:`CoalBackend` (registered as ``"coal"``, the exact :class:`~gbds.robot.collision.CollisionChecker`
that judges the others) is built once from a robot: the URDF's ``<collision>`` elements on the
reduced model (:mod:`gbds.robot.geometry`), the pairs of links its collision matrix enables
(:mod:`gbds.robot.collision_matrix`) and, in mode ``"all"``, every pair of a robot geometry with an
obstacle or the floor (:mod:`gbds.robot.obstacles`). Pinocchio places the geometry and coal decides each
pair; no distance is computed here. Geometry that no joint moves (panda's base link) is not paired with
obstacles: such a pair is in collision in every posture or in none. A posture is decided through coal's
broad phase (Pinocchio's ``BroadPhaseManager``): only pairs whose boxes overlap reach the narrow phase,
and it stops at the first contact; it skips only pairs whose boxes are apart, so the answers are those of
checking every enabled pair (tests/test_collision.py), at a fourth to a fifth of the cost. One posture a
call goes through coal's naive manager (every pair of boxes tested: with some twenty geometries the
cheapest of coal's broad phases, half the cost of its dynamic AABB tree); many postures in one call
through a pool of dynamic AABB trees (the only pool Pinocchio offers), at the same cost a posture
(``scripts/collision_bound.py``, docs/collisions.md).
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Literal

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray
from gbds._validation import as_matrix, as_vector, positive_float
from gbds.exceptions import GbdsWarning, InvalidInput
from gbds.robot.collision import checked_scene, scene_digest
from gbds.robot.collision_matrix import DEFAULT_SAMPLES, CollisionMatrix, build_matrix, link_pairs, links_of
from gbds.robot.geometry import collision_data, no_cached_guess, reduced_geometry
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacles

__all__ = ["DEFAULT_STEP", "DEFAULT_TOL", "CoalBackend"]

#: The bisection's tolerance in :meth:`CoalBackend.last_free` [rad, m]: 1 mrad moves a hand 0.5 m
#: from the joint by 0.5 mm.
DEFAULT_TOL = 1e-3
#: The largest joint motion between two checks along a segment [rad, m]: 0.02 rad moves a hand 0.5 m
#: from the joint by 1 cm, a fraction of COMAN's thinnest geometry (5 cm across).
DEFAULT_STEP = 0.02


class CoalBackend:
    """Collision checks of a robot's postures through coal, built once.

    Args:
        robot: the robot; its URDF's ``<collision>`` elements are the geometry.
        mode: ``"self"`` (the robot against itself) or ``"all"`` (also the obstacles and the floor).
        obstacles: the obstacles and the floor, for mode ``"all"``.
        matrix: the collision matrix (e.g. read back from a run); None builds it by sampling.
        samples: random postures for a matrix built here (:data:`DEFAULT_SAMPLES`).
        seed: the seed of those postures.
        tol: :meth:`last_free`'s bisection tolerance [rad, m], > 0.
        step: :meth:`last_free`'s largest motion of a joint between two checks [rad, m], > 0.

    Raises:
        InvalidInput: an unknown mode, obstacles in mode ``"self"``, an obstacle named like a link, or a
            matrix whose links are not the robot's.
        RobotFileError: a collision mesh cannot be read.
    """

    def __init__(
        self,
        robot: Robot,
        mode: Literal["self", "all"] = "self",
        obstacles: Obstacles | None = None,
        matrix: CollisionMatrix | None = None,
        samples: int = DEFAULT_SAMPLES,
        seed: int = 0,
        tol: float = DEFAULT_TOL,
        step: float = DEFAULT_STEP,
    ) -> None:
        self.obstacles = checked_scene(mode, obstacles)
        self.robot = robot
        self.mode = mode
        self.tol, self.step = positive_float(tol, "tol", "rad"), positive_float(step, "step", "rad")
        model, geometry = reduced_geometry(robot, pin.GeometryType.COLLISION)
        if geometry.ngeoms == 0:
            warnings.warn(
                f"{robot.name}: its URDF has no <collision> elements: no self-collision can be found",
                GbdsWarning,
                stacklevel=2,
            )
        self._matrix = matrix if matrix is not None else build_matrix(robot, model, geometry, samples, seed)
        pairs = link_pairs(model, geometry)
        self._check_matrix(pairs)
        for link_a, link_b in self._matrix.enabled():
            for i, j in pairs[(link_a, link_b)]:
                geometry.addCollisionPair(pin.CollisionPair(i, j))
        self._names = [model.frames[g.parentFrame].name for g in geometry.geometryObjects]
        if mode == "all":
            self._add_obstacles(model, geometry)
        self._model, self._geometry = model, geometry
        self._data, self._gdata = model.createData(), collision_data(geometry)
        # one posture a call: the naive manager is the cheapest of coal's broad phases with some twenty
        # geometries, with the same answers (tests/test_collision.py; docs/collisions.md has the figures)
        self._broad = pin.BroadPhaseManager_NaiveCollisionManager(model, geometry, self._gdata)
        # the sweep's checks in one call, stopping at the first colliding posture: one Python call instead
        # of one per check (a third of the cost), the same answers (tests/test_collision.py)
        self._pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(model, geometry, 1)
        for k in range(self._pool.size()):  # coal's default guesses, as collision_data sets them
            no_cached_guess(self._pool.getGeometryData(k))

    def _check_matrix(self, pairs: dict[tuple[str, str], list[tuple[int, int]]]) -> None:
        given = {(str(a), str(b)) for a, b in self._matrix.pairs}
        if given != set(pairs):
            extra = sorted(given - set(pairs)) or sorted(set(pairs) - given)
            raise InvalidInput(
                f"the collision matrix is not {self.robot.name}'s: it differs in the pair {extra[0]} "
                f"({len(given)} pairs given, the robot has {len(pairs)})"
            )

    def _add_obstacles(self, model: pin.Model, geometry: pin.GeometryModel) -> None:
        """The obstacles and the floor in the world, each paired with every geometry a joint moves."""
        links = links_of(model, geometry)
        taken = sorted({o.name for o in self.obstacles.items} & set(links))
        if taken:
            raise InvalidInput(f"obstacle {taken[0]!r} has the name of a link of {self.robot.name}")
        moving = [i for i, g in enumerate(geometry.geometryObjects) if g.parentJoint != 0]
        shapes = [(o.name, o.geometry(), o.placement()) for o in self.obstacles.items]
        if self.obstacles.floor is not None:
            # coal's half-space holds the points with n . p <= d: below the floor
            floor = coal.Halfspace(np.array([0.0, 0.0, 1.0]), self.obstacles.floor)
            shapes.append(("floor", floor, pin.SE3.Identity()))
        for name, shape, placement in shapes:
            index = geometry.addGeometryObject(pin.GeometryObject(name, 0, 0, placement, shape))
            self._names.append(name)
            for i in moving:
                geometry.addCollisionPair(pin.CollisionPair(i, index))

    @property
    def matrix(self) -> CollisionMatrix:
        """The collision matrix: which pairs of links are checked, and why the others are not."""
        return self._matrix

    def parameters(self) -> dict[str, Any]:
        """The sweep's resolution, which fixes :meth:`last_free`'s answers beside the matrix and obstacles
        (``samples`` and ``seed`` only build a matrix, which a run keeps).

        Returns:
            ``tol`` and ``step`` [rad, m].
        """
        return {"tol": self.tol, "step": self.step}

    @property
    def geometry_model(self) -> tuple[pin.Model, pin.GeometryModel]:
        """The reduced model and the geometry model with the pairs this checker checks (read only: a
        benchmark builds its own managers on them)."""
        return self._model, self._geometry

    @property
    def n_pairs(self) -> int:
        """The geometry pairs checked per posture (link pairs expand to their geometries' pairs)."""
        return len(self._geometry.collisionPairs)

    def _collide(self, q: FloatArray) -> bool:
        """Whether ``q`` collides, through the broad phase, stopping at the first contact."""
        q_pin = self.robot.to_pinocchio_unchecked(q)
        return bool(pin.computeCollisions(self._model, self._data, self._broad, q_pin, True))

    def in_collision(self, q: ArrayLike) -> bool:
        """Whether a posture is in collision (stops at the first colliding pair).

        Args:
            q: the configuration (n,) [m, rad].

        Returns:
            True if any checked pair is in collision.
        """
        return self._collide(as_vector(q, self.robot.n_joints, "q"))

    def in_collision_unchecked(self, q: FloatArray) -> bool:
        """:meth:`in_collision` without the checks of ``q``, for a caller whose arrays are valid.

        Args:
            q: the configuration (n,) float64 [m, rad], finite.

        Returns:
            True if any checked pair is in collision.
        """
        return self._collide(q)

    def in_collision_batch(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """:meth:`in_collision` for many postures.

        Args:
            Q: configurations (N, n) [m, rad].

        Returns:
            (N,) bool: True where a posture is in collision.
        """
        Q = as_matrix(Q, self.robot.n_joints, "Q")
        if len(Q) == 0:
            return np.zeros(0, dtype=bool)
        # one call for the batch, each posture stopping at its first contact (the pool's own data)
        found = pin.computeCollisionsInParallel(1, self._pool, self.robot.to_pinocchio_batch(Q), True, False)
        return np.asarray(found, dtype=bool)

    def key(self) -> str:
        """What fixes this checker's answers, as a digest (a cache of its answers is named by it).

        Returns:
            The SHA-256 of the mode, the collision matrix's arrays, and each obstacle (its mesh's bytes
            included) and the floor (:func:`~gbds.robot.collision.scene_digest`).
        """
        return scene_digest(self.mode, self._matrix, self.obstacles)

    def colliding_pairs(self, q: ArrayLike) -> list[tuple[str, str]]:
        """The pairs in collision at a posture, by name.

        Args:
            q: the configuration (n,) [m, rad].

        Returns:
            (name, name) pairs, sorted, each sorted: link names, obstacle names and ``"floor"``.
        """
        q_pin = self.robot.to_pinocchio(as_vector(q, self.robot.n_joints, "q"))
        # every pair, not the broad phase: each pair's result is read below
        pin.computeCollisions(self._model, self._data, self._geometry, self._gdata, q_pin, False)
        found = set()
        for k, pair in enumerate(self._geometry.collisionPairs):
            if self._gdata.collisionResults[k].isCollision():
                a, b = self._names[pair.first], self._names[pair.second]
                found.add((min(a, b), max(a, b)))
        return sorted(found)

    def last_free(
        self, q_from: ArrayLike, q_to: ArrayLike, tol: float | None = None, step: float | None = None
    ) -> tuple[FloatArray, float, bool]:
        """Move along the joint-space segment from q_from towards q_to; stop before the first contact.

        The segment q(s) = q_from + s (q_to - q_from), s in [0, 1], is checked at steps that move no joint
        by more than ``step``; between the last free check and the first colliding one, bisection finds
        the contact to ``tol``: the posture returned is free, and one within ``tol`` of it (in every
        joint) further along the segment collides. A contact that begins and ends between two checks
        (a motion of less than ``step`` through a thin part) is not seen.

        Args:
            q_from: the start (n,) [m, rad], collision-free.
            q_to: the commanded end (n,) [m, rad].
            tol: the bisection's tolerance [rad, m], > 0 (None: the checker's ``tol``).
            step: the largest motion of a joint between two checks [rad, m], > 0 (None: its ``step``).

        Returns:
            (q_plus, fraction, cut): the last free posture (n,), the fraction s of the segment it reached,
            and whether the motion was cut short (False: q_plus is q_to, fraction 1).

        Raises:
            InvalidInput: q_from is in collision (naming the pairs): the segment has no free start.
        """
        n = self.robot.n_joints
        q_from, q_to = as_vector(q_from, n, "q_from"), as_vector(q_to, n, "q_to")
        tol = self.tol if tol is None else positive_float(tol, "tol", "rad")
        step = self.step if step is None else positive_float(step, "step", "rad")
        if self._collide(q_from):
            pairs = ", ".join(f"{a}-{b}" for a, b in self.colliding_pairs(q_from))
            raise InvalidInput(f"q_from is in collision ({pairs}): last_free needs a free start")
        return self.last_free_unchecked(q_from, q_to, tol, step)

    def last_free_unchecked(
        self, q_from: FloatArray, q_to: FloatArray, tol: float | None = None, step: float | None = None
    ) -> tuple[FloatArray, float, bool]:
        """:meth:`last_free` without the checks of its arguments, for a caller that knows them valid.

        The exploration loop's start is the last executed posture, free by construction: checking it
        again would cost one more check per sample.

        Args:
            q_from: the start (n,) float64 [m, rad], collision-free (not checked).
            q_to: the commanded end (n,) float64 [m, rad].
            tol: the bisection's tolerance [rad, m], > 0 (None: the checker's ``tol``).
            step: the largest motion of a joint between two checks [rad, m], > 0 (None: its ``step``).

        Returns:
            As :meth:`last_free`'s.
        """
        tol = self.tol if tol is None else tol
        step = self.step if step is None else step
        delta = q_to - q_from
        span = float(np.abs(delta).max()) if delta.size else 0.0
        if span == 0.0:
            return q_from.copy(), 1.0, False
        checks = max(1, math.ceil(span / step))
        s = np.arange(1, checks + 1) / checks
        postures = self.robot.to_pinocchio_batch(q_from + s[:, None] * delta)
        hits = np.asarray(pin.computeCollisionsInParallel(1, self._pool, postures, True, True))
        if not hits.any():
            return q_to.copy(), 1.0, False
        k = int(hits.argmax())  # one thread: the checks run in order and stop at the first contact
        return self._bisect(q_from, delta, float(s[k - 1]) if k else 0.0, float(s[k]), tol / span)

    def _bisect(
        self, q_from: FloatArray, delta: FloatArray, free: float, hit: float, ds: float
    ) -> tuple[FloatArray, float, bool]:
        """Narrow [free, hit] (free at ``free``, in collision at ``hit``) to a width <= ds."""
        while hit - free > ds:
            mid = 0.5 * (free + hit)
            if self._collide(q_from + mid * delta):
                hit = mid
            else:
                free = mid
        return q_from + free * delta, free, True
