"""Learned IK that stays collision-free: the map's answer reached from home, and damped least squares in
steps, each cut before the first contact.

With a run's collision checks (:mod:`gbds.runs.collisions`) an answer must be a posture the robot can be
in: the map's answer clip(g(x*)) is taken as a command from the home posture, as the exploration loop
executes commands (moved along the joint-space segment, stopped at the last free posture); each step of
the refinement is another such command from the last posture. A target stays where a step is cut to
nothing (the robot is against a contact) or makes no progress.
"""

from __future__ import annotations

import numpy as np

from gbds._typing import FloatArray, IntArray
from gbds.ik.dls import dls_batch
from gbds.robot.collision import CollisionChecker

__all__ = ["free_dls", "free_start"]


def free_start(checker: CollisionChecker, Q: FloatArray) -> FloatArray:
    """The postures the answers reach when commanded from the home posture.

    Args:
        checker: the collision checks (the home posture free).
        Q: the answers (N, n) [m, rad], within the joint limits.

    Returns:
        The last free posture towards each (N, n) [m, rad] (the answer itself where the way is free).
    """
    home = checker.robot.home
    out = np.empty_like(Q)
    for i, q in enumerate(Q):
        out[i] = checker.last_free_unchecked(home, q)[0]
    return out


def free_dls(
    checker: CollisionChecker, X: FloatArray, Q: FloatArray, tol: float, max_steps: int, angle_tol: float
) -> tuple[FloatArray, IntArray]:
    """Damped least squares (:func:`~gbds.ik.dls.dls_batch`) one step at a time, each step cut before
    the first contact.

    Args:
        checker: the collision checks.
        X: the targets (N, k), task vectors.
        Q: the free start postures (N, n) [m, rad] (:func:`free_start`).
        tol: the position error [m] that counts as reached, > 0.
        max_steps: the most steps per target, >= 0.
        angle_tol: the angle error [rad] that counts as reached (orientation tasks), > 0.

    Returns:
        The free postures (N, n) [m, rad] and the steps taken per target (N,).
    """
    Q = Q.copy()
    steps: IntArray = np.zeros(len(X), dtype=np.int64)
    active = np.ones(len(X), dtype=bool)
    for _ in range(max_steps):
        rows = np.flatnonzero(active)
        if rows.size == 0:
            break
        stepped, _, taken = dls_batch(
            checker.robot, X[rows], Q[rows], tol=tol, max_steps=1, angle_tol=angle_tol
        )
        for r, q_new, t in zip(rows, stepped, taken, strict=True):
            # t == 0: already within tol; q_new == Q[r]: the step made no progress (dls keeps the closest)
            q_plus = checker.last_free_unchecked(Q[r], q_new)[0] if t else Q[r]
            if not t or np.array_equal(q_plus, Q[r]):
                active[r] = False
                continue
            Q[r] = q_plus
            steps[r] += 1
    return Q, steps
