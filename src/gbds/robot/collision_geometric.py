"""The geometric collision backend: conservative shapes and conservative advancement, in compiled code.

A :class:`GeometricBackend` (registered as ``"geometric"``) checks a robot on its
:class:`~gbds.robot._shape_kernels.ShapeSet` (:func:`~gbds.robot.collision_shapes.shape_set`): the URDF's
primitives as themselves, its meshes by a fitted sphere cover that holds every triangle, the obstacles
and the floor; the pairs of the collision matrix (the one coal's backend samples), and in mode ``"all"``
every moving shape against the scene. Every distance is a lower bound, so a posture it calls free is free
(``in_collision``: a pair's bound <= 0). ``last_free`` moves along the segment by conservative advancement
(:mod:`gbds.robot._advance_kernels`): the path to the posture it returns is certified free, and it stops
before a pair's clearance falls below ``stop``. It ships its checks as kernels
(:class:`~gbds.robot.collision.CollisionKernels`): the compiled exploration loop keeps its speed with
collision checks on (docs/collisions.md).
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections import Counter
from typing import Any, ClassVar, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray
from gbds._validation import as_matrix, as_vector, positive_float
from gbds.exceptions import GbdsWarning, InvalidInput
from gbds.robot._advance_arrays import Advance, advance_arrays
from gbds.robot._advance_kernels import collides_batch, collision_cut, last_free
from gbds.robot._shape_kernels import distances
from gbds.robot.collision import CollisionKernels, checked_scene, scene_digest
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_matrix import DEFAULT_SAMPLES, CollisionMatrix, build_matrix
from gbds.robot.collision_shapes import named_shape_set
from gbds.robot.geometry import reduced_geometry
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacles
from gbds.robot.sphere_cover import DEFAULT_COVER_ERROR

__all__ = ["DEFAULT_STOP", "POOR_COVER", "GeometricBackend"]

#: The clearance below which the advancement stops the robot [m]: 1 mm, the width of a contact sensor's
#: dead band, far above the float32 rounding of a stored posture (1e-7 rad).
DEFAULT_STOP = 1e-3
#: The share of the postures coal finds free that the shapes may refuse before a backend that samples its
#: own matrix warns (issue 26's floor): above it, some pair's meshes sit within the cover's error of each
#: other at most postures (ur10, which ships no SRDF: 60 %).
POOR_COVER = 0.10
#: The uniform postures that share is measured on, with the matrix's seed: 1000 checks by either backend
#: add about 1 % to the matrix's 10^4 postures.
_AUDIT_SAMPLES = 1000


class GeometricBackend:
    """Collision checks of a robot's postures on conservative shapes, in compiled code, built once.

    Args:
        robot: the robot; its URDF's ``<collision>`` elements are the geometry.
        mode: ``"self"`` (the robot against itself) or ``"all"`` (also the obstacles and the floor).
        obstacles: the obstacles and the floor, for mode ``"all"``.
        matrix: the collision matrix (e.g. read back from a run); None builds it by sampling (with coal,
            as :class:`~gbds.robot.collision_coal.CoalBackend` does).
        samples: random postures for a matrix built here.
        seed: the seed of those postures.
        stop: the stop clearance of :meth:`last_free` [m], > 0.
        cover_error: the sphere cover's aim: how far a sphere may reach beyond its mesh's hull [m].

    Raises:
        InvalidInput: a mode not in :data:`~gbds.robot.collision.MODES`, obstacles given in mode
            ``"self"``, an obstacle with a link's name, a matrix of another robot, or a stop <= 0.
        RobotFileError: a collision mesh is unreadable.
        UnsupportedRobot: a collision geometry of a kind the shapes do not have.

    Warns:
        GbdsWarning: when it samples its own matrix, the shapes refuse more than :data:`POOR_COVER` of the
            uniform postures coal finds free (naming the share, the pairs and the ways out).
    """

    #: The cut kernel its :attr:`kernels` ship, known before any is built: a first run's compile
    #: announcement looks up the compiled loop's block bound to it (:func:`gbds.runs.warmup.compiled_for`).
    #: A static method: a dispatcher read through an instance would be a bound method, not the module's
    #: kernel, and the loop could not cache a block bound to it.
    cut_kernel: ClassVar[Any] = staticmethod(collision_cut)

    def __init__(
        self,
        robot: Robot,
        mode: Literal["self", "all"] = "self",
        obstacles: Obstacles | None = None,
        matrix: CollisionMatrix | None = None,
        samples: int = DEFAULT_SAMPLES,
        seed: int = 0,
        stop: float = DEFAULT_STOP,
        cover_error: float = DEFAULT_COVER_ERROR,
    ) -> None:
        self.robot, self.mode, self.obstacles = robot, mode, checked_scene(mode, obstacles)
        self.stop = positive_float(stop, "stop", "m")
        self.cover_error = positive_float(cover_error, "cover_error", "m")
        loaded = reduced_geometry(robot, pin.GeometryType.COLLISION)  # the URDF's meshes read once
        self._matrix = matrix if matrix is not None else build_matrix(robot, *loaded, samples, seed)
        # each shape's side by name, for colliding_pairs
        self.shapes, self._names = named_shape_set(
            robot, mode, obstacles, self._matrix, self.cover_error, loaded
        )
        travel = [max(abs(j.lower), abs(j.upper)) if j.type == "prismatic" else 0.0 for j in robot.joints]
        # a part by name: each fixed link's shapes, each obstacle's and the floor's
        parts = np.unique(np.array(self._names), return_inverse=True)[1].astype(np.int64)
        self._g = advance_arrays(self.shapes, np.array(travel), self.stop, parts)
        if matrix is None and samples:  # a new matrix: a new run, not one read back
            self._warn_if_poor(seed)

    def _warn_if_poor(self, seed: int) -> None:
        """Warn when the shapes refuse more than :data:`POOR_COVER` of the free uniform postures."""
        share, pairs = self.refused(self.robot.sample(_AUDIT_SAMPLES, rng=seed))
        if share > POOR_COVER:
            worst = ", ".join(f"{a}-{b} ({n})" for (a, b), n in pairs[:3])
            warnings.warn(
                f"{self.robot.name}: the geometric backend's shapes refuse {share:.0%} of the postures coal "
                f"finds free ({_AUDIT_SAMPLES} uniform postures, seed {seed}), most by {worst}: their meshes "
                f"sit within the cover's error ({self.cover_error} m) of each other; use the coal backend "
                "(exact, slower), an SRDF that disables those pairs, or a smaller cover_error",
                GbdsWarning,
                stacklevel=3,
            )

    def refused(self, postures: ArrayLike) -> tuple[float, list[tuple[tuple[str, str], int]]]:
        """How much of the free space the shapes refuse: the postures coal finds free on the URDF's
        geometry (the same matrix, mode and obstacles) that this backend calls in collision.

        Args:
            postures: configurations (N, n) [m, rad].

        Returns:
            (share, pairs): the share of coal's free postures refused (0 when none is free), and each pair
            that refuses some with how many, most first.
        """
        Q = as_matrix(postures, self.robot.n_joints, "postures")
        scene = self.obstacles if self.mode == "all" else None
        exact = CoalBackend(self.robot, self.mode, scene, self._matrix)
        free = ~exact.in_collision_batch(Q)
        refused = free & self.in_collision_batch(Q)
        pairs = Counter(pair for q in Q[refused] for pair in self.colliding_pairs(q))
        return float(np.count_nonzero(refused)) / max(int(np.count_nonzero(free)), 1), pairs.most_common()

    @property
    def matrix(self) -> CollisionMatrix:
        """The collision matrix: which pairs of links are checked, and why the others are not."""
        return self._matrix

    @property
    def kernels(self) -> CollisionKernels:
        """The loop's cut as a kernel over this backend's arrays (the compiled loop calls it)."""
        return CollisionKernels(self.cut_kernel, self._g)

    @property
    def arrays(self) -> Advance:
        """The advancement's arrays (read only: scripts measure the kernels on them)."""
        return self._g

    def parameters(self) -> dict[str, Any]:
        """The stop clearance and the cover's parameters, which fix the answers beside the matrix and the
        obstacles (``samples`` and ``seed`` only build a matrix, which a run keeps).

        Returns:
            ``stop`` [m] and ``cover_error`` [m].
        """
        return {"stop": self.stop, "cover_error": self.cover_error}

    def key(self) -> str:
        """What fixes this checker's answers, as a digest: the scene's (mode, matrix, obstacles), the
        backend's name and parameters and every array of its shape set (the cover included) but the
        kernels' scratch.

        Returns:
            A hex digest.
        """
        arrays = hashlib.sha256()
        for name, array in zip(self.shapes._fields, self.shapes, strict=True):
            if name != "work":  # the kernels' scratch: whatever the last call left there
                arrays.update(np.ascontiguousarray(array).tobytes())
        extra = ("geometric", json.dumps(self.parameters(), sort_keys=True), arrays.hexdigest())
        return scene_digest(self.mode, self._matrix, self.obstacles, *extra)

    def in_collision(self, q: ArrayLike) -> bool:
        """Whether a posture may be in collision: a pair's distance bound is <= 0.

        Args:
            q: the configuration (n,) [m, rad].

        Returns:
            True if any checked pair's bound is <= 0 (never False for a posture in collision).
        """
        return self.in_collision_unchecked(as_vector(q, self.robot.n_joints, "q"))

    def in_collision_unchecked(self, q: FloatArray) -> bool:
        """:meth:`in_collision` without the checks of ``q``.

        Args:
            q: the configuration (n,) float64 [m, rad], finite.

        Returns:
            True if any checked pair's bound is <= 0.
        """
        out = np.zeros(1, dtype=bool)
        collides_batch(self._g, q[None, :], out)
        return bool(out[0])

    def in_collision_batch(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """:meth:`in_collision` for many postures.

        Args:
            Q: configurations (N, n) [m, rad].

        Returns:
            (N,) bool: True where a posture may be in collision.
        """
        Q = as_matrix(Q, self.robot.n_joints, "Q")
        out = np.zeros(len(Q), dtype=bool)
        collides_batch(self._g, np.ascontiguousarray(Q), out)
        return out

    def colliding_pairs(self, q: ArrayLike) -> list[tuple[str, str]]:
        """The pairs whose bound is <= 0 at a posture, by name.

        Args:
            q: the configuration (n,) [m, rad].

        Returns:
            (name, name) pairs, sorted, each sorted: link names, obstacle names and ``"floor"``.
        """
        d = distances(as_vector(q, self.robot.n_joints, "q"), self.shapes)
        found = set()
        for p in np.flatnonzero(d <= 0.0):
            a, b = (self._names[s] for s in self.shapes.pairs[p])
            found.add((min(a, b), max(a, b)))
        return sorted(found)

    def last_free(self, q_from: ArrayLike, q_to: ArrayLike) -> tuple[FloatArray, float, bool]:
        """Move along the joint-space segment from q_from towards q_to by conservative advancement.

        Args:
            q_from: the start (n,) [m, rad], collision-free.
            q_to: the commanded end (n,) [m, rad].

        Returns:
            (q_plus, fraction, cut): the posture reached (n,), certified free all the way, the fraction s
            of the segment q_from + s (q_to - q_from), and whether the motion was cut short (before a
            pair's clearance fell below ``stop``; False: q_plus is q_to, fraction 1).

        Raises:
            InvalidInput: q_from is in collision (naming the pairs): the segment has no free start.
        """
        n = self.robot.n_joints
        q_from, q_to = as_vector(q_from, n, "q_from"), as_vector(q_to, n, "q_to")
        if self.in_collision_unchecked(q_from):
            pairs = ", ".join(f"{a}-{b}" for a, b in self.colliding_pairs(q_from))
            raise InvalidInput(f"q_from is in collision ({pairs}): last_free needs a free start")
        return self.last_free_unchecked(q_from, q_to)

    def last_free_unchecked(self, q_from: FloatArray, q_to: FloatArray) -> tuple[FloatArray, float, bool]:
        """:meth:`last_free` without the checks of its arguments (the loop's start is free by construction).

        Args:
            q_from: the start (n,) float64 [m, rad].
            q_to: the commanded end (n,) float64 [m, rad].

        Returns:
            As :meth:`last_free`'s; q_plus a new array.
        """
        out = np.empty_like(q_from)
        fraction, cut = last_free(self._g, q_from, q_to, out)
        return out, float(fraction), bool(cut)
