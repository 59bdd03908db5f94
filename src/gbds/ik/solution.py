"""The answer of a learned inverse: postures, where they put the end-effector, and how they were found."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from gbds._typing import FloatArray

__all__ = ["STARTS", "IKSolution"]

#: Where an answer started (:attr:`IKSolution.start`): the map's answer, the warm start (the posture given,
#: or along a path the previous target's answer), the home posture, a random restart, the map's answer at
#: a neighbouring prototype.
STARTS = ("map", "warm", "home", "random", "neighbour")


@dataclass(frozen=True)
class IKSolution:
    """The answer of :meth:`LearnedIK.solve`: per target (batch form) or for one target (single form).

    Attributes:
        q: the postures (N, n) or (n,) [m, rad], within the joint limits.
        position: where they put the end-effector, FK(q) (N, k) or (k,): task vectors.
        error: the position error (N,) or a float [m]: |FK(q) - x*| for a position task.
        reached: error <= tol (and angle_error <= angle_tol), (N,) bool or a bool.
        explored: whether the target lies in the explored region, (N,) bool or a bool.
        steps: the refinement steps taken, (N,) int or an int.
        collision_free: with collision checks, whether q is free of collisions, (N,) bool or a bool
            (None without checks).
        angle_error: for a task space with orientation, the angle between the orientation reached and
            the target's (N,) or a float [rad] (None for a position task).
        start: the start the answer was refined from, one of :data:`STARTS`, (N,) str or a str.
        expected_error: the map-alone error expected at the target from the run's data near it
            (:mod:`gbds.ik.trust`), (N,) or a float [m] (None without a trust).
    """

    q: FloatArray
    position: FloatArray
    error: Any
    reached: Any
    explored: Any
    steps: Any
    collision_free: Any = None
    angle_error: Any = None
    start: Any = None
    expected_error: Any = None
