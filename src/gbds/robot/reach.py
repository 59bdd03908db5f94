"""A robot's reach: how far its end-effector can be from the first learned joint, an upper bound from the
chain's fixed offsets and prismatic travel, and the targets that lie beyond it.

Every point the end-effector reaches lies within ``length`` of ``origin``, the first learned joint's
origin in the world: a revolute joint keeps the distances to its axis' points, so the distance is at most
the sum of the offsets between consecutive joints, the end-effector's offset from its joint and each
prismatic joint's largest travel. A target beyond that bound cannot be reached by any posture (a target
file in millimetres, a target 100 m away); one within it may still be out of reach.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from gbds._typing import FloatArray

__all__ = ["Reach", "beyond_reach", "chain_reach"]

#: Targets farther than this many reaches from the origin suggest a file in millimetres.
_MILLIMETRES = 100.0


class Reach(NamedTuple):
    """The ball that holds every position of the end-effector.

    Attributes:
        origin: its centre, the first learned joint's origin in the world (3,) [m].
        length: its radius [m].
        joint: the first learned joint's name.
    """

    origin: FloatArray
    length: float
    joint: str


def chain_reach(model: pin.Model, frame_id: int, travel: ArrayLike) -> Reach:
    """The reach of a reduced model whose joints form the end-effector's chain.

    Args:
        model: the reduced Pinocchio model (joint i's parent is joint i - 1).
        frame_id: the end-effector frame.
        travel: each learned joint's largest displacement from its origin (n,) [m]: max(|lower|, |upper|)
            for a prismatic joint, 0 for the others.

    Returns:
        The reach.
    """
    length = float(np.linalg.norm(model.frames[frame_id].placement.translation))
    for j in range(2, model.njoints):
        length += float(np.linalg.norm(model.jointPlacements[j].translation))
    length += float(np.sum(np.asarray(travel, dtype=np.float64)))
    origin = np.array(model.jointPlacements[1].translation, dtype=np.float64)
    return Reach(origin, length, str(model.names[1]))


def beyond_reach(reach: Reach, axes: ArrayLike, positions: ArrayLike, what: str) -> str | None:
    """A message on the targets that lie beyond the reach, or None when every one lies within it.

    Args:
        reach: the robot's reach.
        axes: the world coordinates the positions hold (indices into x, y, z).
        positions: the targets' positions (N, len(axes)) [m].
        what: what the targets are, for the message ("the targets of front1.csv").

    Returns:
        How many lie beyond, and how far, naming the reach; with a hint at millimetres when they lie
        orders of magnitude beyond it.
    """
    P = np.asarray(positions, dtype=np.float64)
    if P.size == 0:
        return None
    distances = np.linalg.norm(P - reach.origin[np.asarray(axes, dtype=np.int64)], axis=1)
    beyond = distances > reach.length * (1 + 1e-9) + 1e-9
    n = int(np.count_nonzero(beyond))
    if n == 0:
        return None
    farthest = float(distances.max())
    message = (
        f"{n} of {len(P)} {what} lie beyond the robot's reach ({reach.length:.3g} m from its first learned "
        f"joint {reach.joint!r}), the farthest {farthest:.3g} m from it: no posture reaches them"
    )
    in_metres = np.linalg.norm(P / 1000 - reach.origin[np.asarray(axes, dtype=np.int64)], axis=1)
    if float(np.median(distances)) > _MILLIMETRES * reach.length and bool(np.all(in_metres <= reach.length)):
        message += " (are they in millimetres? targets are in metres)"
    return message
