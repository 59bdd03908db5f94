"""A sensible start: whether the home posture q_home is singular or at a joint limit, and a better one.

**Manipulability** m(q) is the product of the r largest singular values of the task Jacobian J(q)
(k, n), r being the rank J has at generic postures: with every task axis reachable (r = k) it is
Yoshikawa's sqrt(det(J J^T)) [m^k for revolute chains]; a planar arm learned in xyz has r = 2, its
z row being zero everywhere. A posture is **singular** when m(q) is below :data:`SINGULAR_RATIO` (1%) of
the median of m over :data:`RANDOM_POSTURES` postures drawn uniformly within the joint limits (with a
fixed seed, so the verdict is the same every time): the threshold follows the robot's size and
number of joints. At most 0.6% of random postures fall below it on the arms tried (COMAN, panda, ur5,
xarm7, so100, z1, a1; their default homes are at 0.14-2.5 times the median), and an exact
singularity (a stretched-out arm: m = 0) always does. A posture is **at a limit** when a joint (not a
continuous one) lies within :data:`LIMIT_MARGIN` (1%) of its range from a limit: a default home of
zeros clipped to a limit is.

Note that a stretched elbow does not make the end-effector's position singular where the wrist adds
freedom (ur10 at zero: m is 2.2 times the median): the check judges the task, not each sub-chain.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_int, as_matrix
from gbds.exceptions import InvalidInput
from gbds.robot.model import Robot

__all__ = [
    "AWAY_FROM_LIMITS",
    "LIMIT_MARGIN",
    "RANDOM_POSTURES",
    "SINGULAR_RATIO",
    "home_issues",
    "home_warning",
    "manipulability",
    "suggest_home",
]

#: A posture is singular below this fraction of the median manipulability of random postures.
SINGULAR_RATIO = 0.01
#: A joint is at a limit within this fraction of its range from it.
LIMIT_MARGIN = 0.01
#: Suggested postures keep each joint at least this fraction of its range away from its limits.
AWAY_FROM_LIMITS = 0.1
#: The random postures (seed 0) whose median manipulability is the scale of "singular".
RANDOM_POSTURES = 200


def manipulability(robot: Robot, Q: ArrayLike, rank: int | None = None) -> FloatArray:
    """The manipulability of configurations: the product of the task Jacobian's ``rank`` largest
    singular values.

    Args:
        robot: the robot.
        Q: configurations (N, n) [m, rad].
        rank: how many singular values (default: k, giving sqrt(det(J J^T)) when n >= k).

    Returns:
        m (N,) [m^rank for revolute chains].
    """
    Q = as_matrix(Q, robot.n_joints, "Q")
    r = robot.n_task if rank is None else as_int(rank, "rank", minimum=0, maximum=robot.n_task)
    return np.asarray(np.prod(_singular_values(robot, Q)[:, :r], axis=1))


def _singular_values(robot: Robot, Q: FloatArray) -> FloatArray:
    """The singular values (N, min(k, n)) of the task Jacobian at each configuration, largest first."""
    J = np.array([robot.jacobian(q) for q in Q]).reshape(len(Q), robot.n_task, robot.n_joints)
    return np.asarray(np.linalg.svd(J, compute_uv=False))


def _scale(robot: Robot) -> tuple[int, float]:
    """The generic rank r of the task Jacobian and the median manipulability of random postures."""
    S = _singular_values(robot, robot.sample(RANDOM_POSTURES, np.random.default_rng(0)))
    top = float(S.max()) if S.size else 0.0
    if top <= 0.0:
        return 0, 0.0
    rank = int(np.median((1e-9 * top < S).sum(axis=1)))
    return rank, float(np.median(np.prod(S[:, :rank], axis=1)))


def _issues(robot: Robot, q: FloatArray, rank: int, median: float) -> list[str]:
    """What is wrong with posture q: each joint at a limit, and singularity."""
    issues = []
    for joint, value in zip(robot.joints, q, strict=True):
        if joint.type == "continuous":
            continue
        margin = LIMIT_MARGIN * (joint.upper - joint.lower)
        unit = "m" if joint.type == "prismatic" else "rad"
        if value <= joint.lower + margin:
            issues.append(f"at the lower limit of joint {joint.name!r} ({value:.4g} {unit})")
        elif value >= joint.upper - margin:
            issues.append(f"at the upper limit of joint {joint.name!r} ({value:.4g} {unit})")
    if rank > 0:
        m = float(manipulability(robot, q[None, :], rank)[0])
        if m < SINGULAR_RATIO * median:
            issues.append(
                f"singular (stretched out or folded: manipulability {m:.3g}, under {SINGULAR_RATIO:.0%} of "
                f"the median {median:.3g} of random postures)"
            )
    return issues


def home_issues(robot: Robot) -> list[str]:
    """What is wrong with the robot's home posture q_home (see the module's definitions).

    Args:
        robot: the robot.

    Returns:
        One phrase per issue ("at the upper limit of joint 'j4' (0 rad)", "singular (...)"); empty when
        the home posture is fine.
    """
    rank, median = _scale(robot)
    return _issues(robot, robot.home, rank, median)


def _suggestion(robot: Robot, samples: int, rng: np.random.Generator | int | None) -> tuple[FloatArray, str]:
    """A sensible home posture and where it comes from."""
    samples = as_int(samples, "samples", minimum=1)
    try:
        gen = np.random.default_rng(rng)
    except (TypeError, ValueError):
        raise InvalidInput(
            f"rng must be a numpy Generator, a seed (an integer >= 0) or None, got {rng!r}"
        ) from None
    rank, median = _scale(robot)
    inset = AWAY_FROM_LIMITS * (robot.upper - robot.lower)
    postures = robot.description.postures or (
        {"home": robot.description.home} if robot.description.home else {}
    )
    for name, posture in postures.items():
        if not any(joint in posture for joint in robot.joint_names):
            continue
        inside = np.clip(robot.home, robot.lower + inset, robot.upper - inset)  # for joints it does not name
        q = robot.clip(np.array([posture.get(j, h) for j, h in zip(robot.joint_names, inside, strict=True)]))
        if not _issues(robot, q, rank, median):
            return q, f"the description's {name!r} posture"
    Q = gen.uniform(robot.lower + inset, robot.upper - inset, size=(samples, robot.n_joints))
    if rank == 0:
        return Q[0], "a posture sampled away from the limits (the end-effector does not move)"
    best = int(np.argmax(manipulability(robot, Q, rank)))
    return Q[best], (
        f"the largest manipulability of {samples} postures sampled {AWAY_FROM_LIMITS:.0%} of each range "
        "inside the limits"
    )


def suggest_home(robot: Robot, samples: int = 2000, rng: np.random.Generator | int | None = 0) -> FloatArray:
    """A sensible home posture: the description's reference posture (the SRDF's group states, ``home``
    first; COMAN's home; joints a posture does not name at their home value moved 10% of their range
    inside the limits) if one is neither singular nor at a limit, else the sampled posture of largest
    manipulability among postures at least 10% of each joint's range away from its limits.

    Args:
        robot: the robot.
        samples: how many postures to sample (>= 1).
        rng: a generator, or a seed (the default 0 makes the suggestion reproducible).

    Returns:
        The posture (n,) [m, rad].
    """
    return _suggestion(robot, samples, rng)[0]


def home_warning(robot: Robot) -> str | None:
    """The warning :func:`~gbds.robot.loading.load_robot` gives about a default home posture.

    Args:
        robot: the robot, at its default home posture.

    Returns:
        One line naming the issues and a suggested posture, or None when the home posture is fine.
    """
    issues = home_issues(robot)
    if not issues:
        return None
    q, source = _suggestion(robot, 2000, 0)
    values = ", ".join(f"{round(float(v), 4) + 0.0:g}" for v in q)  # + 0.0: no "-0"
    return f"{robot.name}: the home posture is {'; '.join(issues)}; consider home=[{values}] ({source})"
