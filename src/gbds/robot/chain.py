"""The compiled kinematic chain behind :meth:`Robot.fk_batch <gbds.robot.model.Robot.fk_batch>`.

The joint placements and axes of the end-effector's chain are read once from the Pinocchio model into
flat arrays, and a numba kernel walks them for every row of a batch of configurations, without a Python
loop per row (:func:`chain_poses`: with the tip's rotation, for task spaces with orientation);
:func:`chain_position_jacobian` walks the same chain for the position and its Jacobian (a kernel's
per-row helper, also behind :func:`chain_jacobians`). Also the joint kinds of Pinocchio's
1-DOF joint models, shared with the robot and its loading.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gbds._numba import entry, inlined
from gbds._typing import FloatArray
from gbds.exceptions import UnsupportedRobot

__all__ = [
    "CONTINUOUS",
    "PRISMATIC",
    "REVOLUTE",
    "Chain",
    "chain_jacobians",
    "chain_poses",
    "chain_position_jacobian",
    "chain_positions",
    "compile_chain",
    "is_prismatic",
    "unaligned_axis",
]

#: Pinocchio's axis-aligned 1-DOF joint models -> their axis, by kind.
REVOLUTE = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}
PRISMATIC = {
    "JointModelPX": (1.0, 0.0, 0.0),
    "JointModelPY": (0.0, 1.0, 0.0),
    "JointModelPZ": (0.0, 0.0, 1.0),
}
#: Continuous joints: (cos, sin) in Pinocchio's configuration, one angle [rad] in gbds'.
CONTINUOUS = {
    "JointModelRUBX": (1.0, 0.0, 0.0),
    "JointModelRUBY": (0.0, 1.0, 0.0),
    "JointModelRUBZ": (0.0, 0.0, 1.0),
}
#: Joint kinds in the compiled chain.
_KIND_REVOLUTE, _KIND_PRISMATIC = 0, 1


class Chain(NamedTuple):
    """The end-effector's chain as the kernels here walk it (numba takes it as it is).

    Joint j (from the root, 0-based) maps a point v of its child frame to its parent frame as
    v <- A v + s B v + (1 - c) C v + p (revolute: A = M.R, B = M.R K, C = M.R K^2, K = skew(axis),
    G[j] = [A; B; C]) or v <- A (v + axis q) + p (prismatic, G[j, 3:6] holding A axis as its first column).
    Continuous joints are revolute here: the configurations hold their angles.

    Attributes:
        cols: the column of the configuration of each chain joint (J,), root first.
        kinds: each chain joint's kind (J,): 0 revolute or continuous, 1 prismatic.
        G: each chain joint's rotation terms (J, 9, 3).
        P: each chain joint's placement translation p (J, 3) [m].
        tip: the end-effector frame's position in its joint's frame (3,) [m].
    """

    cols: NDArray[np.int64]
    kinds: NDArray[np.int64]
    G: FloatArray
    P: FloatArray
    tip: FloatArray


def is_prismatic(short: str) -> bool:
    """Whether a Pinocchio joint model is prismatic.

    Args:
        short: the joint model's short name, e.g. ``"JointModelPX"``.

    Returns:
        True for the axis-aligned and the unaligned prismatic joint models.
    """
    return short in PRISMATIC or short == "JointModelPrismaticUnaligned"


@inlined
def _to_parent(
    g: FloatArray, p: FloatArray, kind: int, a: float, s: float, k: float, v0: float, v1: float, v2: float
) -> tuple[float, float, float]:
    """A point v of a chain joint's child frame in its parent frame, as :class:`Chain` says.

    Args:
        g: the joint's rotation terms (9, 3).
        p: the joint's placement translation (3,) [m].
        kind: the joint's kind: 0 revolute or continuous, 1 prismatic.
        a: the joint's coordinate [m, rad].
        s: sin(a) for a revolute joint (unread for a prismatic one).
        k: 1 - cos(a) for a revolute joint (unread for a prismatic one).
        v0: v's first coordinate [m].
        v1: its second [m].
        v2: its third [m].

    Returns:
        The point in the parent frame [m].
    """
    if kind == 0:
        u0 = (g[0, 0] + s * g[3, 0] + k * g[6, 0]) * v0
        u0 += (g[0, 1] + s * g[3, 1] + k * g[6, 1]) * v1
        u0 += (g[0, 2] + s * g[3, 2] + k * g[6, 2]) * v2
        u1 = (g[1, 0] + s * g[4, 0] + k * g[7, 0]) * v0
        u1 += (g[1, 1] + s * g[4, 1] + k * g[7, 1]) * v1
        u1 += (g[1, 2] + s * g[4, 2] + k * g[7, 2]) * v2
        u2 = (g[2, 0] + s * g[5, 0] + k * g[8, 0]) * v0
        u2 += (g[2, 1] + s * g[5, 1] + k * g[8, 1]) * v1
        u2 += (g[2, 2] + s * g[5, 2] + k * g[8, 2]) * v2
    else:
        u0 = g[0, 0] * v0 + g[0, 1] * v1 + g[0, 2] * v2 + g[3, 0] * a
        u1 = g[1, 0] * v0 + g[1, 1] * v1 + g[1, 2] * v2 + g[4, 0] * a
        u2 = g[2, 0] * v0 + g[2, 1] * v1 + g[2, 2] * v2 + g[5, 0] * a
    return u0 + p[0], u1 + p[1], u2 + p[2]


@entry
def chain_positions(Q: FloatArray, chain: Chain, out: FloatArray) -> None:
    """Positions of the tip for each row of Q, walking the chain from the tip back to the root.

    Args:
        Q: configurations (N, n) [m, rad], C-contiguous.
        chain: the chain.
        out: written with the tip positions (N, 3) [m] in the world.
    """
    cols, kinds, G, P, tip = chain
    n_rows = Q.shape[0]
    n_chain = kinds.shape[0]
    for r in range(n_rows):
        v0, v1, v2 = tip[0], tip[1], tip[2]
        for jj in range(n_chain):
            j = n_chain - 1 - jj
            a = Q[r, cols[j]]
            s = k = 0.0
            if kinds[j] == 0:
                s = math.sin(a)
                k = 1.0 - math.cos(a)
            v0, v1, v2 = _to_parent(G[j], P[j], kinds[j], a, s, k, v0, v1, v2)
        out[r, 0] = v0
        out[r, 1] = v1
        out[r, 2] = v2


@entry
def chain_poses(
    Q: FloatArray, chain: Chain, tip_rotation: FloatArray, positions: FloatArray, rotations: FloatArray
) -> None:
    """Positions and rotations of the tip for each row of Q, walking the chain from the tip back to the
    root as :func:`chain_positions` does, each joint's rotation A + s B + (1 - c) C (revolute) or A
    (prismatic) formed first: Pinocchio's to ~1e-15, not bit for bit.

    Args:
        Q: configurations (N, n) [m, rad], C-contiguous.
        chain: the chain.
        tip_rotation: the end-effector frame's rotation in its joint's frame (3, 3).
        positions: written with the tip positions (N, 3) [m] in the world.
        rotations: written with the tip rotations (N, 3, 3) in the world.
    """
    cols, kinds, G, P, tip = chain
    A = np.empty((3, 3))
    u = np.empty(3)
    W = np.empty((3, 3))
    n_chain = kinds.shape[0]
    for r in range(Q.shape[0]):
        v, Rt = positions[r], rotations[r]
        v[:] = tip
        Rt[:, :] = tip_rotation
        for jj in range(n_chain):
            j = n_chain - 1 - jj
            g = G[j]
            angle = Q[r, cols[j]]
            if kinds[j] == 0:
                s = math.sin(angle)
                k = 1.0 - math.cos(angle)
                for a in range(3):
                    for b in range(3):
                        A[a, b] = g[a, b] + s * g[3 + a, b] + k * g[6 + a, b]
                    u[a] = P[j, a]
            else:
                for a in range(3):
                    for b in range(3):
                        A[a, b] = g[a, b]
                    u[a] = P[j, a] + g[3 + a, 0] * angle
            for a in range(3):
                u[a] += A[a, 0] * v[0] + A[a, 1] * v[1] + A[a, 2] * v[2]
                for b in range(3):
                    W[a, b] = A[a, 0] * Rt[0, b] + A[a, 1] * Rt[1, b] + A[a, 2] * Rt[2, b]
            v[:] = u
            Rt[:, :] = W


@inlined
def chain_position_jacobian(
    q: FloatArray, chain: Chain, R: FloatArray, pos: FloatArray, jac: FloatArray
) -> None:
    """The tip's position and positional Jacobian at one configuration (for kernels, row by row).

    A forward pass stores the world orientation of each chain joint's parent frame; the backward pass is
    :func:`chain_positions`' walk (the same operations, so the same position bit for bit), and at joint j,
    with v the tip in the joint's child frame, adds d/dq_j = R_parent (c B + s C) v (revolute) or
    R_parent A axis (prismatic): the LOCAL_WORLD_ALIGNED Jacobian of Pinocchio.

    Args:
        q: the configuration (n,) [m, rad].
        chain: the chain.
        R: written with each chain joint's parent frame's world rotation (J, 3, 3).
        pos: written with the tip's world position (3,) [m].
        jac: written with dx/dq (3, n): [m/rad] revolute, [1] prismatic, zero off the chain.
    """
    cols, kinds, G, P, tip = chain
    n_chain = kinds.shape[0]
    jac[:, :] = 0.0
    for j in range(n_chain):
        if j == 0:
            for a in range(3):
                for b in range(3):
                    R[0, a, b] = 1.0 if a == b else 0.0
            continue
        g = G[j - 1]
        if kinds[j - 1] == 0:
            ang = q[cols[j - 1]]
            s = math.sin(ang)
            k = 1.0 - math.cos(ang)
        else:
            s = 0.0
            k = 0.0
        for a in range(3):
            for b in range(3):
                acc = 0.0
                for m in range(3):
                    rot = g[m, b]
                    if kinds[j - 1] == 0:
                        rot += s * g[3 + m, b] + k * g[6 + m, b]
                    acc += R[j - 1, a, m] * rot
                R[j, a, b] = acc
    v0, v1, v2 = tip[0], tip[1], tip[2]
    for jj in range(n_chain):
        j = n_chain - 1 - jj
        g = G[j]
        a = q[cols[j]]
        if kinds[j] == 0:
            c = math.cos(a)
            s = math.sin(a)
            k = 1.0 - c
            d0 = (c * g[3, 0] + s * g[6, 0]) * v0 + (c * g[3, 1] + s * g[6, 1]) * v1
            d0 += (c * g[3, 2] + s * g[6, 2]) * v2
            d1 = (c * g[4, 0] + s * g[7, 0]) * v0 + (c * g[4, 1] + s * g[7, 1]) * v1
            d1 += (c * g[4, 2] + s * g[7, 2]) * v2
            d2 = (c * g[5, 0] + s * g[8, 0]) * v0 + (c * g[5, 1] + s * g[8, 1]) * v1
            d2 += (c * g[5, 2] + s * g[8, 2]) * v2
        else:
            s = k = 0.0
            d0, d1, d2 = g[3, 0], g[4, 0], g[5, 0]
        col = cols[j]
        for r in range(3):
            jac[r, col] += R[j, r, 0] * d0 + R[j, r, 1] * d1 + R[j, r, 2] * d2
        v0, v1, v2 = _to_parent(g, P[j], kinds[j], a, s, k, v0, v1, v2)
    pos[0] = v0
    pos[1] = v1
    pos[2] = v2


@entry
def chain_jacobians(Q: FloatArray, chain: Chain, pos: FloatArray, jac: FloatArray) -> None:
    """Positions and positional Jacobians (LOCAL_WORLD_ALIGNED) of the tip for each row of Q.

    Args:
        Q: configurations (N, n) [m, rad], C-contiguous.
        chain: the chain.
        pos: written with the tip positions (N, 3) [m].
        jac: written with the Jacobians dx/dq (N, 3, n).
    """
    R = np.empty((chain.kinds.shape[0], 3, 3))
    for r in range(Q.shape[0]):
        chain_position_jacobian(Q[r], chain, R, pos[r], jac[r])


def compile_chain(model: pin.Model, frame_id: int) -> Chain:
    """The chain from the root to a frame.

    Args:
        model: the reduced model, whose joints are the columns of the configurations.
        frame_id: the end-effector frame's index in ``model.frames``.

    Returns:
        The chain.
    """
    frame = model.frames[frame_id]
    support = [j for j in model.supports[frame.parentJoint] if j > 0]
    q_col = {j: i for i, j in enumerate(range(1, model.njoints))}
    cols, kinds, G, P = [], [], [], []
    for j in support:
        M = model.jointPlacements[j]
        short = model.joints[j].shortname()
        axis = np.array(
            REVOLUTE.get(short) or PRISMATIC.get(short) or CONTINUOUS.get(short) or unaligned_axis(model, j)
        )
        axis = axis / np.linalg.norm(axis)
        R = M.rotation
        g = np.zeros((9, 3))
        if is_prismatic(short):
            kinds.append(_KIND_PRISMATIC)
            g[0:3] = R
            g[3:6, 0] = R @ axis
        else:
            K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            kinds.append(_KIND_REVOLUTE)
            g[0:3], g[3:6], g[6:9] = R, R @ K, R @ K @ K
        cols.append(q_col[j])
        G.append(g)
        P.append(M.translation)
    return Chain(
        np.array(cols, dtype=np.int64),
        np.array(kinds, dtype=np.int64),
        np.array(G, dtype=np.float64).reshape(len(cols), 9, 3),
        np.array(P, dtype=np.float64).reshape(len(cols), 3),
        np.array(frame.placement.translation, dtype=np.float64),
    )


def unaligned_axis(model: pin.Model, j: int) -> tuple[float, float, float]:
    """The axis of an unaligned revolute or prismatic joint; any other joint is refused.

    Args:
        model: the model holding the joint.
        j: the joint's index in ``model.joints``.

    Returns:
        The joint's axis (3,) in its own frame.

    Raises:
        UnsupportedRobot: for a joint gbds cannot learn (multi-DOF, or a 1-DOF model without an axis).
    """
    jm = model.joints[j]
    short = jm.shortname()
    if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        return tuple(np.asarray(jm.extract().axis, dtype=float))  # type: ignore[return-value]
    raise UnsupportedRobot(
        f"joint {model.names[j]!r} is a {short.removeprefix('JointModel')} joint; gbds learns 1-DOF joints "
        "(revolute, prismatic, continuous): lock it or choose other joints"
    )
