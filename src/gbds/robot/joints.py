"""The learned joints of a reduced Pinocchio model: their names, kinds and limits, where Pinocchio's
configuration holds them, and frames by name."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pinocchio as pin

from gbds.exceptions import FrameNotFound, InvalidInput, UnsupportedRobot
from gbds.robot.chain import CONTINUOUS, is_prismatic

__all__ = ["JointInfo", "frame_index", "learned_joints"]


@dataclass(frozen=True)
class JointInfo:
    """One learned joint: its name, ``revolute``/``prismatic``/``continuous``, limits [m] or [rad]."""

    name: str
    type: str
    lower: float
    upper: float


def frame_index(model: pin.Model, name: str) -> int:
    """The index of a frame of a model.

    Args:
        model: the Pinocchio model.
        name: the frame's name.

    Returns:
        Its index in ``model.frames``.

    Raises:
        FrameNotFound: naming the closest valid frames.
    """
    if not isinstance(name, str):
        raise InvalidInput(f"a frame name must be a string, got {name!r}")
    if not model.existFrame(name):
        raise FrameNotFound(name, [f.name for f in model.frames])
    return int(model.getFrameId(name))


def learned_joints(model: pin.Model) -> tuple[list[JointInfo], list[int], list[int]]:
    """The reduced model's joints, and per joint Pinocchio's q index of its value and of its cos.

    Args:
        model: the reduced model: one 1-DOF joint per learned joint.

    Returns:
        (joints, cos_index, q_index): each joint's name, type and limits [m, rad]; Pinocchio's q index of
        its cos (continuous joints; -1 for the others) and of its value (a continuous joint's sin).

    Raises:
        UnsupportedRobot: for a revolute or prismatic joint without finite limits.
    """
    joints: list[JointInfo] = []
    cos_index: list[int] = []
    q_index: list[int] = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        short = jm.shortname()
        if short in CONTINUOUS:
            joints.append(JointInfo(model.names[j], "continuous", -math.pi, math.pi))
            cos_index.append(jm.idx_q)
            q_index.append(jm.idx_q + 1)
        else:
            kind = "prismatic" if is_prismatic(short) else "revolute"
            lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise UnsupportedRobot(
                    f"joint {model.names[j]!r} has no usable limits ({lo}, {hi}): gbds samples "
                    "within joint limits, so every learned revolute or prismatic joint needs finite ones"
                )
            joints.append(JointInfo(model.names[j], kind, lo, hi))
            cos_index.append(-1)
            q_index.append(jm.idx_q)
    return joints, cos_index, q_index
