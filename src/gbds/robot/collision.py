"""What a collision backend answers: the checks the loop, the ground truth, evaluation and the IK call.

A backend decides whether a robot's postures collide, with itself (mode ``"self"``) or also with the
obstacles and the floor (mode ``"all"``), and how far a joint-space segment can be followed before the
first contact. :class:`CollisionChecker` is the protocol every caller types against; the backends are
looked up by name in :data:`gbds.robot.collision_backends.COLLISION_BACKENDS` (``"geometric"``, the
default: :class:`gbds.robot.collision_geometric.GeometricBackend`; ``"coal"``, the exact one:
:class:`gbds.robot.collision_coal.CoalBackend`).

A backend is a class built as ``Backend(robot, mode, obstacles, matrix, **parameters)``: the first four
keywords (:data:`BACKEND_ARGUMENTS`) are every backend's, the others its own, each with a default. What it
returns from :meth:`CollisionChecker.parameters`, with its matrix and its obstacles, is what a run folder
keeps (:mod:`gbds.runs.collisions`) and passes back to rebuild the same checks when the run resumes.

A backend whose checks are numba code may also ship them as :class:`CollisionKernels` (a
:class:`KernelChecker`): the compiled exploration loop (:mod:`gbds.runs._block`) then calls its cut kernel
inside its blocks, where the generic loop calls :meth:`CollisionChecker.last_free_unchecked` and
:meth:`CollisionChecker.in_collision_unchecked`; the kernel must do what those two calls do, bit for bit.
"""

from __future__ import annotations

import hashlib
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput
from gbds.robot.collision_matrix import CollisionMatrix
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacles

__all__ = [
    "BACKEND_ARGUMENTS",
    "MODES",
    "CollisionChecker",
    "CollisionKernels",
    "KernelChecker",
    "checked_scene",
    "scene_digest",
]

#: What a backend checks: the robot against itself, or also against the obstacles and the floor.
MODES = ("self", "all")
#: The constructor keywords every backend takes, in this order; the others are its own parameters.
BACKEND_ARGUMENTS = ("robot", "mode", "obstacles", "matrix")


@runtime_checkable
class CollisionChecker(Protocol):
    """Collision checks of a robot's postures, built once: the protocol of a collision backend.

    ``Backend(robot, mode="self", obstacles=None, matrix=None, **parameters)`` builds one: ``mode`` one of
    :data:`MODES`, ``obstacles`` the :class:`~gbds.robot.obstacles.Obstacles` of mode ``"all"``,
    ``matrix`` the :class:`~gbds.robot.collision_matrix.CollisionMatrix` to check by (a run folder's copy;
    None: the backend's own choice), ``parameters`` its own keywords.
    """

    def __init__(
        self,
        robot: Robot,
        mode: str = "self",
        obstacles: Obstacles | None = None,
        matrix: CollisionMatrix | None = None,
        **parameters: Any,
    ) -> None:
        """The construction every backend offers (:data:`BACKEND_ARGUMENTS`, then its own keywords)."""
        ...

    @property
    def robot(self) -> Robot:
        """The robot whose postures are checked."""
        ...

    @property
    def mode(self) -> str:
        """``"self"`` or ``"all"`` (:data:`MODES`)."""
        ...

    @property
    def obstacles(self) -> Obstacles:
        """The obstacles and the floor checked in mode ``"all"`` (none in mode ``"self"``)."""
        ...

    @property
    def matrix(self) -> CollisionMatrix | None:
        """The collision matrix: which pairs of links are checked (None: a backend that keeps none)."""
        ...

    def parameters(self) -> dict[str, Any]:
        """The backend's own constructor keywords that, with its matrix and obstacles, rebuild it.

        Returns:
            JSON values by keyword (a run folder's ``config.json`` records them).
        """
        ...

    def key(self) -> str:
        """What fixes the answers of :meth:`in_collision_batch`, as a digest (a cache of its answers is
        named by it; :func:`scene_digest` digests the mode, the matrix, the obstacles and what is added).

        Returns:
            A hex digest.
        """
        ...

    def in_collision(self, q: ArrayLike) -> bool:
        """Whether a posture is in collision.

        Args:
            q: the configuration (n,) [m, rad].

        Returns:
            True if any checked pair is in collision.
        """
        ...

    def in_collision_unchecked(self, q: FloatArray) -> bool:
        """:meth:`in_collision` without the checks of ``q``, for a caller whose arrays are valid.

        Args:
            q: the configuration (n,) float64 [m, rad], finite.

        Returns:
            True if any checked pair is in collision.
        """
        ...

    def in_collision_batch(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """:meth:`in_collision` for many postures.

        Args:
            Q: configurations (N, n) [m, rad].

        Returns:
            (N,) bool: True where a posture is in collision.
        """
        ...

    def colliding_pairs(self, q: ArrayLike) -> list[tuple[str, str]]:
        """The pairs in collision at a posture, by name (for messages).

        Args:
            q: the configuration (n,) [m, rad].

        Returns:
            (name, name) pairs, sorted, each sorted: link names, obstacle names and ``"floor"``.
        """
        ...

    def last_free(self, q_from: ArrayLike, q_to: ArrayLike) -> tuple[FloatArray, float, bool]:
        """Move along the joint-space segment from q_from towards q_to; stop before the first contact.

        Args:
            q_from: the start (n,) [m, rad], collision-free.
            q_to: the commanded end (n,) [m, rad].

        Returns:
            (q_plus, fraction, cut): the last free posture (n,), the fraction s of the segment
            q_from + s (q_to - q_from) it reached, and whether the motion was cut short (False: q_plus is
            q_to, fraction 1).

        Raises:
            InvalidInput: q_from is in collision: the segment has no free start.
        """
        ...

    def last_free_unchecked(self, q_from: FloatArray, q_to: FloatArray) -> tuple[FloatArray, float, bool]:
        """:meth:`last_free` without the checks of its arguments (the exploration loop's start is the last
        executed posture, free by construction).

        Args:
            q_from: the start (n,) float64 [m, rad], collision-free (not checked).
            q_to: the commanded end (n,) float64 [m, rad].

        Returns:
            As :meth:`last_free`'s; q_plus a new array.
        """
        ...


class CollisionKernels(NamedTuple):
    """A backend's checks as a numba kernel over its arrays, for the compiled exploration loop.

    Attributes:
        cut: ``(arrays, q_prev, q) -> cut``: the loop's collision cut (:func:`gbds.runs.loop._cut`):
            replaces the command q (n,) [m, rad] in place by the executed posture q+ reached from the
            last one, q_prev (n,), and says whether the command was cut short. A module-level numba
            function (the compiled loop imports it by name to cache its block).
        arrays: what ``cut`` reads (a tuple of arrays numba takes as it is).
    """

    cut: Any
    arrays: Any


@runtime_checkable
class KernelChecker(CollisionChecker, Protocol):
    """A :class:`CollisionChecker` that also ships its checks as kernels (the compiled loop runs them)."""

    @property
    def kernels(self) -> CollisionKernels:
        """The cut kernel and its arrays, the same answers as the loop's generic cut."""
        ...


def checked_scene(mode: str, obstacles: Obstacles | None) -> Obstacles:
    """A backend's mode and obstacles checked: what its constructor does first.

    Args:
        mode: one of :data:`MODES`.
        obstacles: the obstacles and the floor of mode ``"all"`` (None: none).

    Returns:
        The obstacles (empty when None).

    Raises:
        InvalidInput: an unknown mode, or obstacles in mode ``"self"``.
    """
    if mode not in MODES:
        raise InvalidInput(f"collision mode must be one of {', '.join(MODES)}, got {mode!r}")
    if mode == "self" and obstacles is not None:
        raise InvalidInput("obstacles are checked in collision mode 'all', not 'self'")
    return obstacles or Obstacles()


def scene_digest(mode: str, matrix: CollisionMatrix | None, obstacles: Obstacles, *extra: str) -> str:
    """The digest of what a backend's answers depend on, for :meth:`CollisionChecker.key`.

    Args:
        mode: the backend's mode.
        matrix: its collision matrix (None: none).
        obstacles: its obstacles and floor (each obstacle's mesh bytes included).
        extra: what else fixes its answers (a backend other than coal: its name and its parameters).

    Returns:
        The SHA-256 of the mode, the matrix's arrays, each obstacle and the floor, then ``extra``.
    """
    digest = hashlib.sha256(mode.encode())
    arrays = matrix.arrays() if matrix is not None else {}
    for name, array in sorted(arrays.items()):
        digest.update(name.encode() + np.ascontiguousarray(array).tobytes())
    for item in obstacles.items:
        digest.update(repr((item.name, item.shape, item.dimensions, item.position, item.quaternion)).encode())
        if item.mesh is not None:
            digest.update(item.mesh.read_bytes())
    digest.update(repr(obstacles.floor).encode())
    for part in extra:
        digest.update(part.encode())
    return digest.hexdigest()
