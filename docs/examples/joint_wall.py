"""A collision backend of your own, in one file: a wall across the first joint, free where q[0] <= ``wall``.

It implements the :class:`~gbds.robot.collision.CollisionChecker` protocol: a posture, a batch, the last
free posture along a segment (exactly, where the segment crosses the wall), and what a run folder keeps to
rebuild it (its ``parameters``; it keeps no collision matrix).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds import InvalidInput, Obstacles, Robot
from gbds.robot.collision import checked_scene, scene_digest
from gbds.robot.collision_matrix import CollisionMatrix

FloatArray = NDArray[np.float64]


class JointWall:
    """A backend of its own: a wall across the first joint, free where q[0] <= ``wall`` [rad]."""

    def __init__(
        self,
        robot: Robot,
        mode: str = "self",
        obstacles: Obstacles | None = None,
        matrix: CollisionMatrix | None = None,
        wall: float = 0.5,
    ) -> None:
        self.obstacles = checked_scene(mode, obstacles)
        self.robot, self.mode, self.wall = robot, mode, float(wall)
        self.matrix: CollisionMatrix | None = None

    def parameters(self) -> dict[str, Any]:
        return {"wall": self.wall}

    def key(self) -> str:
        return scene_digest(self.mode, self.matrix, self.obstacles, "joint-wall", repr(self.wall))

    def in_collision(self, q: ArrayLike) -> bool:
        return self.in_collision_unchecked(np.asarray(q, dtype=np.float64))

    def in_collision_unchecked(self, q: FloatArray) -> bool:
        return bool(q[0] > self.wall)

    def in_collision_batch(self, Q: ArrayLike) -> NDArray[np.bool_]:
        return np.asarray(Q, dtype=np.float64)[:, 0] > self.wall

    def colliding_pairs(self, q: ArrayLike) -> list[tuple[str, str]]:
        return [("j1", "wall")] if self.in_collision(q) else []

    def last_free(self, q_from: ArrayLike, q_to: ArrayLike) -> tuple[FloatArray, float, bool]:
        if self.in_collision(q_from):
            raise InvalidInput("q_from is in collision")
        return self.last_free_unchecked(
            np.asarray(q_from, dtype=np.float64), np.asarray(q_to, dtype=np.float64)
        )

    def last_free_unchecked(self, q_from: FloatArray, q_to: FloatArray) -> tuple[FloatArray, float, bool]:
        if q_to[0] <= self.wall:
            return q_to.copy(), 1.0, False
        fraction = (self.wall - q_from[0]) / (q_to[0] - q_from[0])
        q_plus = q_from + fraction * (q_to - q_from)
        q_plus[0] = min(q_plus[0], self.wall)  # rounding may step over it
        return q_plus, float(fraction), True
