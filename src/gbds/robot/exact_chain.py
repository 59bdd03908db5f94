"""Forward kinematics in numba with Pinocchio's own operations, so that positions agree bit for bit.

The compiled exploration loop computes FK inside its kernel and must give the samples of the generic loop,
which asks Pinocchio (``forwardKinematics`` + ``updateFramePlacement``). :func:`~gbds.robot.chain.
chain_positions` is faster but walks the chain tip first, so it agrees only to ~1e-12 m. The kernel here
repeats Pinocchio's composition root first: liMi = jointPlacement * M_joint(q) with the joint's own
specialised product (for an axis-aligned revolute joint two columns scaled by cos and sin and the third a
cross product; for a prismatic joint a column times q added to the translation; Rodrigues' matrix for an
unaligned revolute joint), oMi = oMparent * liMi, and the frame's placement last. Eigen's 3x3 products
sum rows 0 and 1 left to right (SSE2 packets) and row 2 as a0 b0 + (a1 b1 + a2 b2) (its unrolled scalar
reduction): :func:`_dot` does the same. The frame's rotation, for a task space with orientation, is
oMi's rotation times the frame's, the same product (:func:`exact_rotation`). That depends on how Pinocchio
was built, so a robot keeps its exact chain only if it reproduces Pinocchio's bits on probe
configurations (:func:`exact_chain`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray

__all__ = ["ExactChain", "exact_chain", "exact_poses", "exact_position", "exact_rotation", "unprobed_chain"]

#: Joint kinds of the exact chain.
_REVOLUTE, _PRISMATIC, _UNALIGNED = 0, 1, 2
_ALIGNED = {"X": 0, "Y": 1, "Z": 2}
#: Probe configurations a chain must reproduce bit for bit.
_PROBES = 32


class ExactChain(NamedTuple):
    """The chain as :func:`exact_position` takes it (numba takes the record as it is)."""

    cols: NDArray[np.int64]
    kinds: NDArray[np.int64]
    axes: FloatArray
    R: FloatArray
    T: FloatArray
    tip: FloatArray


@inlined
def _dot(r: int, a: FloatArray, b0: float, b1: float, b2: float) -> float:
    """Row r of a 3x3 matrix a times (b0, b1, b2), summed in Eigen's order for row r."""
    if r < 2:
        return a[r, 0] * b0 + a[r, 1] * b1 + a[r, 2] * b2
    return a[r, 0] * b0 + (a[r, 1] * b1 + a[r, 2] * b2)


@inlined
def _joint(
    a: float, kind: int, axis: FloatArray, M: FloatArray, T: FloatArray, L: FloatArray, lt: FloatArray
) -> None:
    """L, lt = the rotation and translation of jointPlacement (M, T) * M_joint(a), as Pinocchio forms them."""
    if kind == _PRISMATIC:
        c = int(axis[0])
        for r in range(3):
            for j in range(3):
                L[r, j] = M[r, j]
            lt[r] = T[r] + M[r, c] * a
        return
    s = math.sin(a)
    co = math.cos(a)
    if kind == _REVOLUTE:
        # about axis c: column c kept, column c + 1 mixed with c + 2, and column c + 2 their cross product
        c = int(axis[0])
        m, o = (c + 1) % 3, (c + 2) % 3
        for r in range(3):
            L[r, c] = M[r, c]
            L[r, m] = co * M[r, m] + s * M[r, o]
        L[0, o] = L[1, c] * L[2, m] - L[2, c] * L[1, m]
        L[1, o] = L[2, c] * L[0, m] - L[0, c] * L[2, m]
        L[2, o] = L[0, c] * L[1, m] - L[1, c] * L[0, m]
        for r in range(3):
            lt[r] = T[r]
        return
    x, y, z = axis[0], axis[1], axis[2]
    sx, sy, sz = s * x, s * y, s * z
    c1 = 1.0 - co
    cx, cy, cz = c1 * x, c1 * y, c1 * z
    n01 = cx * y - sz
    n10 = cx * y + sz
    n02 = cx * z + sy
    n20 = cx * z - sy
    n12 = cy * z - sx
    n21 = cy * z + sx
    n00, n11, n22 = cx * x + co, cy * y + co, cz * z + co
    for r in range(3):
        L[r, 0] = _dot(r, M, n00, n10, n20)
        L[r, 1] = _dot(r, M, n01, n11, n21)
        L[r, 2] = _dot(r, M, n02, n12, n22)
        lt[r] = T[r] + _dot(r, M, 0.0, 0.0, 0.0)


# a helper, not inlined: the robot's probe (exact_poses) compiles it once and the block kernels call that,
# where inlined each of them typed and lowered the chain again (docs/performance.md, "Cold start")
@helper
def exact_position(q: FloatArray, chain: ExactChain, scratch: FloatArray, out: FloatArray) -> None:
    """The end-effector's world position at one configuration, bit for bit Pinocchio's (for kernels).

    Args:
        q: the configuration (n,) [m, rad].
        chain: the chain (:class:`ExactChain`): the column of q of each chain joint (J,), root first;
            each joint's kind (J,) (0 axis-aligned revolute, 1 axis-aligned prismatic, 2 unaligned
            revolute); the axes (J, 3) (the axis index in column 0 for the aligned joints, the unit axis
            for the unaligned ones); each joint placement's rotation (J, 3, 3) and translation (J, 3) [m];
            the end-effector frame's position in its joint's frame (3,) [m].
        scratch: work space (11, 3).
        out: written with the position (3,) [m].
    """
    cols, kinds, axes, R, T, tip = chain
    Rw, L, N, t, lt = scratch[0:3], scratch[3:6], scratch[6:9], scratch[9], scratch[10]
    for jj in range(kinds.shape[0]):
        _joint(q[cols[jj]], kinds[jj], axes[jj], R[jj], T[jj], L, lt)
        if jj == 0:
            for r in range(3):
                for c in range(3):
                    Rw[r, c] = L[r, c]
                t[r] = lt[r]
            continue
        for r in range(3):
            for c in range(3):
                N[r, c] = _dot(r, Rw, L[0, c], L[1, c], L[2, c])
            t[r] += _dot(r, Rw, lt[0], lt[1], lt[2])
        for r in range(3):
            for c in range(3):
                Rw[r, c] = N[r, c]
    for r in range(3):
        out[r] = t[r] + _dot(r, Rw, tip[0], tip[1], tip[2])


@inlined
def exact_rotation(scratch: FloatArray, tip_rotation: FloatArray, rotation: FloatArray) -> None:
    """The end-effector's world rotation, bit for bit Pinocchio's oMf, after :func:`exact_position` (for
    kernels): oMi's rotation, which it leaves in ``scratch``, times the frame's. A kernel that needs the
    rotation only for some task spaces calls :func:`exact_position` once and this where it needs it, so
    that numba inlines the chain once (docs/performance.md, "Cold start").

    Args:
        scratch: the work space (11, 3) that :func:`exact_position` has just filled.
        tip_rotation: the end-effector frame's rotation in its joint's frame (3, 3).
        rotation: written with the rotation (3, 3).
    """
    Rw = scratch[0:3]  # oMi's rotation, as exact_position left it
    for r in range(3):
        for c in range(3):
            rotation[r, c] = _dot(r, Rw, tip_rotation[0, c], tip_rotation[1, c], tip_rotation[2, c])


@entry
def exact_poses(
    Q: FloatArray, chain: ExactChain, tip_rotation: FloatArray, out: FloatArray, rotations: FloatArray
) -> None:
    """:func:`exact_position` for each row of Q, and :func:`exact_rotation` unless ``rotations`` has no rows.

    Args:
        Q: configurations (N, n) [m, rad].
        chain: the chain.
        tip_rotation: see :func:`exact_rotation` (unread for positions alone).
        out: written with the positions (N, 3) [m].
        rotations: written with the rotations (N, 3, 3), or (0, 3, 3) for the positions alone.
    """
    scratch = np.empty((11, 3))
    for r in range(Q.shape[0]):
        exact_position(Q[r], chain, scratch, out[r])
        if rotations.shape[0] != 0:
            exact_rotation(scratch, tip_rotation, rotations[r])


def unprobed_chain(model: pin.Model, frame_id: int) -> ExactChain | None:
    """The chain from the root to a frame, not probed against Pinocchio (what :func:`exact_chain` probes;
    a process that only compiles a kernel for the chain's types takes it so: :mod:`gbds.runs.ahead`).

    Args:
        model: the reduced model.
        frame_id: the frame's index in ``model.frames``.

    Returns:
        The chain, or None if a joint is of a kind the kernel lacks.
    """
    frame = model.frames[frame_id]
    cols, kinds, axes, R, T = [], [], [], [], []
    for j in (j for j in model.supports[frame.parentJoint] if j > 0):
        short = model.joints[j].shortname().removeprefix("JointModel")
        if short in ("RX", "RY", "RZ", "PX", "PY", "PZ"):
            kinds.append(_REVOLUTE if short[0] == "R" else _PRISMATIC)
            axes.append((float(_ALIGNED[short[1]]), 0.0, 0.0))
        elif short == "RevoluteUnaligned":
            kinds.append(_UNALIGNED)
            axes.append(tuple(np.asarray(model.joints[j].extract().axis, dtype=float)))
        else:
            return None
        cols.append(j - 1)  # the reduced model's joints are its configuration's columns, in order
        R.append(model.jointPlacements[j].rotation)
        T.append(model.jointPlacements[j].translation)
    J = len(cols)
    return ExactChain(
        np.array(cols, dtype=np.int64),
        np.array(kinds, dtype=np.int64),
        np.array(axes, dtype=np.float64).reshape(J, 3),
        np.array(R, dtype=np.float64).reshape(J, 3, 3),
        np.array(T, dtype=np.float64).reshape(J, 3),
        np.array(frame.placement.translation, dtype=np.float64),
    )


def exact_chain(
    model: pin.Model, frame_id: int, q_home: FloatArray, rotations: bool = False
) -> ExactChain | None:
    """The exact chain of a frame, if it reproduces Pinocchio's positions (and rotations) bit for bit.

    Args:
        model: the reduced model (one configuration coordinate per joint: no continuous joints).
        frame_id: the end-effector frame's index in ``model.frames``.
        q_home: the home posture (n,) [m, rad]; the probes are drawn around it.
        rotations: whether the frame's rotations must be reproduced too (:func:`exact_pose`, with the
            frame's own rotation), for a task space with orientation.

    Returns:
        The chain as :func:`exact_position` takes it, or None when a joint is of another kind or a probe
        configuration's position (or rotation) differs from Pinocchio's in any bit.
    """
    if model.nq != model.nv or model.nq != q_home.shape[0]:
        return None
    chain = unprobed_chain(model, frame_id)
    if chain is None:
        return None
    Q = q_home + np.random.default_rng(0).normal(0.0, 1.5, (_PROBES, model.nq))
    out = np.empty((_PROBES, 3))
    Rs = np.empty((_PROBES if rotations else 0, 3, 3))
    exact_poses(Q, chain, np.ascontiguousarray(model.frames[frame_id].placement.rotation), out, Rs)
    data = model.createData()
    for i, q in enumerate(Q):
        pin.forwardKinematics(model, data, q)
        placement = pin.updateFramePlacement(model, data, frame_id)
        if not np.array_equal(placement.translation, out[i]):
            return None
        if rotations and not np.array_equal(placement.rotation, Rs[i]):
            return None
    return chain
