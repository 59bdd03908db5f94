"""Sample weights of Goal Babbling: w = w_dir * w_eff (Rolf, Steil & Gienger 2010).

w_dir = 1/2 (1 + cos angle(x*_t - x*_{t-1}, x_t - x_{t-1})) values samples that moved the way the
targets did; w_eff = ||x_t - x_{t-1}|| / ||S (q_t - q_{t-1})||, clipped at ``eff_max``, values
efficient movements. S is a per-joint unit scale: prismatic joints in [m] and revolute joints in
[rad] share one norm, and S says what one metre of base travel is worth in radians (default 1).
Either factor is 0 where its angle or ratio is undefined (no movement).
"""

from __future__ import annotations

import math

import numpy as np

from gbds._numba import entry
from gbds._typing import FloatArray

__all__ = ["sample_weight", "unit_scale"]


@entry
def sample_weight(
    x_star: FloatArray,
    x_star_prev: FloatArray,
    x: FloatArray,
    x_prev: FloatArray,
    q: FloatArray,
    q_prev: FloatArray,
    unit_scale: FloatArray,
    eff_max: float,
) -> float:
    """The sample weight w = w_dir * w_eff of one sample.

    Args:
        x_star: the target x*_t (k,) [m].
        x_star_prev: the previous target x*_{t-1} (k,) [m].
        x: the position reached x_t (k,) [m].
        x_prev: the previous position x_{t-1} (k,) [m].
        q: the command q_t (n,) [rad or m].
        q_prev: the previous command q_{t-1} (n,) [rad or m].
        unit_scale: S (n,), per-joint factors on q_t - q_{t-1} (see :func:`unit_scale`).
        eff_max: the cap on w_eff.

    Returns:
        w, with w_dir in [0, 1] and w_eff <= eff_max; 0 if the target, the position or the command did not
        move.
    """
    dot = 0.0
    n_star = 0.0
    n_x = 0.0
    for j in range(x.shape[0]):
        ds = x_star[j] - x_star_prev[j]
        dx = x[j] - x_prev[j]
        dot += ds * dx
        n_star += ds * ds
        n_x += dx * dx
    n_q = 0.0
    for i in range(q.shape[0]):
        dq = (q[i] - q_prev[i]) * unit_scale[i]
        n_q += dq * dq
    if n_star == 0.0 or n_x == 0.0 or n_q == 0.0:
        return 0.0
    w_dir = 0.5 * (1.0 + dot / math.sqrt(n_star * n_x))
    w_eff = min(math.sqrt(n_x / n_q), eff_max)
    return w_dir * w_eff


def unit_scale(joint_types: list[str], prismatic: float = 1.0) -> FloatArray:
    """The per-joint unit scale S of w_eff.

    Args:
        joint_types: the URDF type of each of the n joints ("revolute", "continuous", "prismatic").
        prismatic: what one metre of prismatic travel counts as, in radians (the run's default 1).

    Returns:
        S (n,): ``prismatic`` for prismatic joints, 1 for the others.
    """
    return np.array([prismatic if t == "prismatic" else 1.0 for t in joint_types])
