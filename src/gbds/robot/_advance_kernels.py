"""Conservative advancement along a joint-space segment: the geometric collision backend's kernels.

The pairs of shapes are taken by groups, one per two bodies (a body and a world shape): a group's
clearance is the distance of two bounding spheres fixed on its bodies while they are
:data:`SPHERE_TRUST` apart or more, else the least bound of its pairs
(:func:`~gbds.robot._shape_kernels.pair_distance`): a lower bound either way, a pure function of the
posture, and most groups cost one sphere distance. Along q(s) = q_from + s (q_to - q_from), s in [0, 1],
a group at clearance d cannot touch before s + d / r, where r bounds how fast it can close per unit of s:
every point of a side's sphere moves at most sum_j |dq_j| L_j, over the joints j between its body and
the two bodies' common ancestor (the joints above it move both alike), L_j the lever of joint j
(revolute: the chain's joint-to-joint offsets from j down to the body, plus the sphere's reach from the
body's origin; prismatic: 1), posture independent (:func:`levers`). Each group keeps such a certificate,
up to where its clearance may have fallen to half its floor (below); the segment advances to the earliest
certificate's end, evaluates only the groups whose certificate ends there, and renews them; every group
is evaluated at both ends. A group's floor is the stop clearance, or, for a group that starts closer than
that (a posture resting against another body), its last clearance: such a group may move apart, or on
while its clearance does not decrease from one check to the next. The robot stops at the first check
where a group's clearance is below its floor (at the check before, should a bound there be <= 0 or the
group have started closer than the stop clearance): the whole path to the posture returned is certified
free of contact between the shapes, which is stricter than any discrete sweep, and that posture keeps a
clearance of about half the stop clearance or more, also over many commands.

The clearances at the last posture evaluated whole are memoised (the next segment starts where the last
ended): a pure function of the posture, so the answers do not depend on the calls before.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, helper, inlined
from gbds._typing import FloatArray, IntArray
from gbds.robot._shape_kernels import JOINT_PRISMATIC, SPHERE, ShapeSet, body_placements, pair_distance

__all__ = [
    "MAX_CHECKS",
    "SPHERE_TRUST",
    "Advance",
    "advance",
    "advance_arrays",
    "collides",
    "collides_batch",
    "collision_cut",
    "group_clearances",
    "groups",
    "last_free",
    "levers",
    "segment_rates",
]

#: Checks along one segment at most: a pair that slides along another just above the stop clearance
#: advances by steps of about clearance / rate; past this many the robot stops where it is (certified).
MAX_CHECKS = 4096


#: A group whose bounding spheres are at least this far apart [m] takes their distance as its clearance;
#: closer, the distances of its pairs of shapes are computed.
SPHERE_TRUST = 0.03


class Advance(NamedTuple):
    """What the advancement reads, and its scratch arrays (numba takes it as it is).

    A group is the pairs of shapes between two bodies (or a body and one world shape); each side of a
    group has a bounding sphere fixed on its body, which holds every shape of the side.

    Attributes:
        shapes: the shapes and the pairs to check.
        group_pairs: the pairs' indices, group after group (Pp,) int64.
        group_start: where each group's pairs begin in ``group_pairs`` (G + 1,) int64.
        side_body: each group side's body (G, 2) int64 (-1: the world).
        side_centre: its bounding sphere's centre in its body's frame (the world's) (G, 2, 3) [m].
        side_radius: its radius (G, 2) [m] (inf: a half-space).
        chain_joint: for each side (row 2 g + k), the configuration index of each moving joint from its
            body up to the root (2G, D) int64, -1 after the last.
        chain_lever: each such joint's lever for the side's sphere (2G, D) [m] (1 for a prismatic joint).
        cut: for each group and side, how many entries of the side's chain lie below the two bodies'
            common ancestor (G, 2) int64.
        stop: the stop clearance (1,) [m].
        poses: scratch: the bodies' placements (B, 3, 4).
        pair_bound: scratch: each pair's bounding-sphere distance, in ``group_pairs``' order (Pp,) [m].
        rate: scratch: each group's closing bound per unit of s (G,) [m].
        expiry: scratch: where each group's certificate ends (G,).
        floor: scratch: the clearance each group may not go below at its next check (G,) [m].
        memo_q: the posture last evaluated whole (n,) [m, rad].
        memo_d: its groups' clearances (G,) [m].
        memo_valid: (1,) int64: 1 when memo_q and memo_d hold.
        plus: scratch: the loop's q+ (n,).
    """

    shapes: ShapeSet
    group_pairs: IntArray
    group_start: IntArray
    side_body: IntArray
    side_centre: FloatArray
    side_radius: FloatArray
    chain_joint: IntArray
    chain_lever: FloatArray
    cut: IntArray
    stop: FloatArray
    poses: FloatArray
    pair_bound: FloatArray
    rate: FloatArray
    expiry: FloatArray
    floor: FloatArray
    memo_q: FloatArray
    memo_d: FloatArray
    memo_valid: IntArray
    plus: FloatArray


def groups(shapes: ShapeSet) -> tuple[IntArray, IntArray, IntArray, FloatArray, FloatArray]:
    """The pairs grouped by the two bodies they join, and each group side's bounding sphere.

    Args:
        shapes: the shape set.

    Returns:
        (group_pairs (Pp,), group_start (G + 1,), side_body (G, 2), side_centre (G, 2, 3) [m],
        side_radius (G, 2) [m]), as :class:`Advance` names them.
    """
    keys: dict[tuple[int, int], list[int]] = {}
    for p, (a, b) in enumerate(shapes.pairs):
        # a world shape is a side of its own: the scene's shapes lie far apart
        side = [int(shapes.body[s]) if shapes.body[s] >= 0 else -2 - int(s) for s in (a, b)]
        keys.setdefault((side[0], side[1]), []).append(p)
    order = list(keys.values())
    G = len(order)
    side_body = np.full((G, 2), -1, dtype=np.int64)
    side_centre, side_radius = np.zeros((G, 2, 3)), np.zeros((G, 2))
    for g, members in enumerate(order):
        for k in range(2):
            held = sorted({int(shapes.pairs[p, k]) for p in members})
            origins = np.array([shapes.placement[s][:, 3] for s in held])
            centre = origins.mean(axis=0)
            side_body[g, k] = shapes.body[held[0]]
            side_centre[g, k] = centre
            side_radius[g, k] = max(
                float(np.linalg.norm(o - centre) + shapes.bound[s])
                for o, s in zip(origins, held, strict=True)
            )
    group_pairs = np.array([p for members in order for p in members], dtype=np.int64)
    group_start = np.cumsum([0] + [len(m) for m in order]).astype(np.int64)
    return group_pairs, group_start, side_body, side_centre, side_radius


def levers(
    shapes: ShapeSet, side_body: IntArray, side_reach: FloatArray, travel: FloatArray
) -> tuple[IntArray, FloatArray, IntArray]:
    """The posture-independent closing bounds of every group (see the module).

    Args:
        shapes: the shape set (its bodies' kinematics).
        side_body: each group side's body (G, 2) (-1: the world).
        side_reach: how far each side's sphere reaches from its body's origin (G, 2) [m].
        travel: each configuration index's largest |q| (n,) [m] for a prismatic joint (its limits),
            else 0: a prismatic joint between a revolute one and a shape lengthens the lever.

    Returns:
        (chain_joint (2G, D), chain_lever (2G, D) [m], cut (G, 2)), as :class:`Advance` names them.
    """
    chains: list[list[tuple[int, float]]] = []
    paths: list[list[int]] = []
    for b0, reach in zip(side_body.ravel(), side_reach.ravel(), strict=True):
        chain, path, b = [], [], int(b0)
        while b >= 0:
            axis = float(np.linalg.norm(shapes.joint_axis[b]))
            j = int(shapes.joint_q[b])
            prismatic = shapes.joint_kind[b] == JOINT_PRISMATIC
            if j >= 0:
                chain.append((j, axis if prismatic else axis * reach))
                path.append(b)
            reach += float(np.linalg.norm(shapes.joint_placement[b][:, 3]))
            reach += travel[j] * axis if j >= 0 and prismatic else 0.0
            b = int(shapes.parent[b])
        chains.append(chain)
        paths.append(path)
    depth = max([len(c) for c in chains] + [1])
    chain_joint = np.full((len(chains), depth), -1, dtype=np.int64)
    chain_lever = np.zeros((len(chains), depth))
    for row, chain in enumerate(chains):
        for k, (j, lever) in enumerate(chain):
            chain_joint[row, k], chain_lever[row, k] = j, lever
    cut = np.zeros(side_body.shape, dtype=np.int64)
    for g in range(len(side_body)):
        above = [_ancestors(shapes, int(b)) for b in side_body[g]]
        common = next((c for c in above[0] if c in above[1]), -1)
        for k in range(2):
            path = paths[2 * g + k]  # the moving bodies below the common ancestor: the chain's first entries
            cut[g, k] = path.index(common) if common in path else len(path)
    return chain_joint, chain_lever, cut


def _ancestors(shapes: ShapeSet, b: int) -> list[int]:
    """A body and its ancestors, from it up to the root (empty for the world)."""
    out = []
    while b >= 0:
        out.append(b)
        b = int(shapes.parent[b])
    return out


def advance_arrays(shapes: ShapeSet, travel: FloatArray, stop: float) -> Advance:
    """The advancement's arrays for a shape set.

    Args:
        shapes: the shape set.
        travel: each configuration index's largest |q| for a prismatic joint, else 0 (n,) [m].
        stop: the stop clearance [m], > 0.

    Returns:
        The arrays, scratch included (one user at a time).
    """
    group_pairs, group_start, side_body, side_centre, side_radius = groups(shapes)
    reach = np.linalg.norm(side_centre, axis=2) + side_radius
    chain_joint, chain_lever, cut = levers(shapes, side_body, reach, travel)
    n, G = len(travel), len(side_body)
    return Advance(
        shapes=shapes,
        group_pairs=group_pairs,
        group_start=group_start,
        side_body=side_body,
        side_centre=side_centre,
        side_radius=side_radius,
        chain_joint=chain_joint,
        chain_lever=chain_lever,
        cut=cut,
        stop=np.array([stop]),
        poses=np.zeros((len(shapes.parent), 3, 4)),
        pair_bound=np.zeros(len(group_pairs)),
        rate=np.zeros(G),
        expiry=np.zeros(G),
        floor=np.zeros(G),
        memo_q=np.zeros(n),
        memo_d=np.zeros(G),
        memo_valid=np.zeros(1, dtype=np.int64),
        plus=np.zeros(n),
    )


@inlined
def _side_centre(g: Advance, k: int, side: int) -> tuple[float, float, float]:
    """A group side's sphere centre in the world [m]."""
    c = g.side_centre[k, side]
    b = g.side_body[k, side]
    if b < 0:
        return c[0], c[1], c[2]
    P = g.poses[b]
    return (
        P[0, 0] * c[0] + P[0, 1] * c[1] + P[0, 2] * c[2] + P[0, 3],
        P[1, 0] * c[0] + P[1, 1] * c[1] + P[1, 2] * c[2] + P[1, 3],
        P[2, 0] * c[0] + P[2, 1] * c[1] + P[2, 2] * c[2] + P[2, 3],
    )


@inlined
def _origin(g: Advance, u: int) -> tuple[float, float, float]:
    """Shape u's placement origin in the world [m]."""
    t = g.shapes.placement[u]
    b = g.shapes.body[u]
    if b < 0:
        return t[0, 3], t[1, 3], t[2, 3]
    P = g.poses[b]
    return (
        P[0, 0] * t[0, 3] + P[0, 1] * t[1, 3] + P[0, 2] * t[2, 3] + P[0, 3],
        P[1, 0] * t[0, 3] + P[1, 1] * t[1, 3] + P[1, 2] * t[2, 3] + P[1, 3],
        P[2, 0] * t[0, 3] + P[2, 1] * t[1, 3] + P[2, 2] * t[2, 3] + P[2, 3],
    )


@inlined
def _clearance(g: Advance, k: int) -> float:
    """Group k's clearance bound [m] at the placed posture: its spheres' distance when that is at least
    :data:`SPHERE_TRUST`, else the larger of it and its pairs' least bound (<= 0 at the first touch): a
    pair's bounding spheres' distance, or, where that is below the least so far, the larger of it and
    the pair's own bound."""
    a0, a1, a2 = _side_centre(g, k, 0)
    b0, b1, b2 = _side_centre(g, k, 1)
    d0, d1, d2 = a0 - b0, a1 - b1, a2 - b2
    spheres = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - g.side_radius[k, 0] - g.side_radius[k, 1]
    if spheres >= SPHERE_TRUST:
        return spheres
    # each pair's bounding spheres (a sphere's is itself), then the others' own bounds where they
    # could lower the least: pair_distance's call costs a hundred times a sphere distance
    S = g.shapes
    least = np.inf
    for i in range(g.group_start[k], g.group_start[k + 1]):
        p = g.group_pairs[i]
        u, v = S.pairs[p, 0], S.pairs[p, 1]
        u0, u1, u2 = _origin(g, u)
        v0, v1, v2 = _origin(g, v)
        e0, e1, e2 = u0 - v0, u1 - v1, u2 - v2
        d = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - S.bound[u] - S.bound[v]
        g.pair_bound[i] = d
        if S.kind[u] == SPHERE and S.kind[v] == SPHERE:
            least = min(least, d)
    for i in range(g.group_start[k], g.group_start[k + 1]):
        if least <= 0.0:
            break
        p = g.group_pairs[i]
        if g.pair_bound[i] < least and not (
            S.kind[S.pairs[p, 0]] == SPHERE and S.kind[S.pairs[p, 1]] == SPHERE
        ):
            least = min(least, max(g.pair_bound[i], pair_distance(S, p, g.poses)))
    return max(spheres, least)


@inlined
def _evaluate_all(g: Advance, q: FloatArray) -> float:
    """Every group's clearance at q into the memo; the least of them [m] (inf without groups)."""
    body_placements(q, g.shapes, g.poses)
    least = np.inf
    for k in range(g.memo_d.shape[0]):
        d = _clearance(g, k)
        g.memo_d[k] = d
        least = min(least, d)
    g.memo_q[:] = q
    g.memo_valid[0] = 1
    return least


@inlined
def _memoised(g: Advance, q: FloatArray) -> bool:
    """Whether the memo holds the clearances of exactly q."""
    if g.memo_valid[0] == 0:
        return False
    same = True
    for j in range(q.shape[0]):
        same = same and g.memo_q[j] == q[j]
    return same


@inlined
def _rates(g: Advance, dq: FloatArray) -> None:
    """Each group's closing bound over the whole segment (dq (n,)) into ``g.rate`` [m per unit s]."""
    for k in range(g.rate.shape[0]):
        total = 0.0
        for side in range(2):
            row = 2 * k + side
            for e in range(g.cut[k, side]):
                total += abs(dq[g.chain_joint[row, e]]) * g.chain_lever[row, e]
        g.rate[k] = total


@entry
def segment_rates(g: Advance, q_from: FloatArray, q_to: FloatArray) -> FloatArray:
    """Each group's closing bound along a segment, for tests and scripts.

    Args:
        g: the arrays.
        q_from: the start (n,) [m, rad].
        q_to: the end (n,) [m, rad].

    Returns:
        (G,) [m per unit of s].
    """
    _rates(g, q_to - q_from)
    return g.rate.copy()


@entry
def group_clearances(g: Advance, q: FloatArray) -> FloatArray:
    """Each group's clearance bound at a posture, for tests and scripts.

    Args:
        g: the backend's arrays (their memo is set to q).
        q: the posture (n,) [m, rad].

    Returns:
        (G,) [m].
    """
    _evaluate_all(g, q)
    return g.memo_d.copy()


#: A check's outcome for one group: it passes; the robot stops at this check (a clearance below its
#: floor, still > 0); the robot stops at the check before (a clearance bound <= 0).
_PASS, _HERE, _BACK = 0, 1, 2


@inlined
def _check(g: Advance, k: int, s: float, d: float) -> int:
    """Group k checked at s with clearance d: the outcome; when it passes, its next floor and certificate
    (up to where its clearance may have fallen to half its floor: steps of at least floor / 2r)."""
    if d <= 0.0:
        return _BACK
    if d < g.floor[k]:
        # a group closer than the stop clearance ends no command closer than it was: else each command could
        # take half of what is left, until the clearance is within the bounds' noise and nothing moves
        return _BACK if g.floor[k] < g.stop[0] else _HERE
    f = min(g.stop[0], d)
    g.floor[k] = f
    r = g.rate[k]
    g.expiry[k] = s + (d - 0.5 * f) / r if r > 0.0 else np.inf
    return _PASS


@helper
def advance(g: Advance, q_from: FloatArray, q_to: FloatArray, out: FloatArray) -> tuple[float, bool]:
    """Move from q_from towards q_to by conservative advancement (see the module).

    Args:
        g: the arrays.
        q_from: the start (n,) [m, rad].
        q_to: the commanded end (n,) [m, rad].
        out: written with the posture reached (n,): q_to itself when not cut.

    Returns:
        (the fraction s reached, whether the motion was cut short). A start that a pair may touch (a
        bound <= 0) is cut at 0.
    """
    n, G = q_from.shape[0], g.rate.shape[0]
    dq = q_to - q_from
    _rates(g, dq)
    if not _memoised(g, q_from):
        _evaluate_all(g, q_from)
    for k in range(G):
        g.floor[k] = 0.0  # a group closer than the stop clearance at the start may move apart
        if _check(g, k, 0.0, g.memo_d[k]) != _PASS:
            out[:] = q_from
            return 0.0, True
    g.memo_valid[0] = 0  # memo_d is overwritten from here on
    s, q = 0.0, np.empty(n)
    for _ in range(MAX_CHECKS):
        nxt = 1.0
        for k in range(G):
            nxt = min(nxt, g.expiry[k])
        end = nxt >= 1.0  # every pair is checked there, the memo the next segment starts from
        if end:
            q[:] = q_to
        else:
            for j in range(n):
                q[j] = q_from[j] + nxt * dq[j]
        body_placements(q, g.shapes, g.poses)
        outcome = _PASS
        for k in range(G):
            if end or g.expiry[k] <= nxt:
                d = _clearance(g, k)
                g.memo_d[k] = d
                outcome = _check(g, k, 1.0 if end else nxt, d)
                if outcome != _PASS:
                    break
        if outcome == _BACK:
            break
        if outcome == _HERE or end:
            if end and outcome == _PASS:
                g.memo_q[:] = q_to
                g.memo_valid[0] = 1
            out[:] = q
            return (1.0, False) if end else (nxt, True)
        s = nxt
    for j in range(n):
        out[j] = q_from[j] + s * dq[j]
    return s, True


@helper
def collides(g: Advance, q: FloatArray) -> bool:
    """Whether a posture may be in collision: a group's clearance bound <= 0 (memoised).

    Args:
        g: the arrays.
        q: the configuration (n,) [m, rad].

    Returns:
        True if a group's lower bound is <= 0.
    """
    return _evaluate_all(g, q) <= 0.0


@helper
def collision_cut(g: Advance, q_prev: FloatArray, q: FloatArray) -> bool:
    """The exploration loop's cut (:func:`gbds.runs.loop._cut`) as a kernel: q replaced by q+.

    A cut q+ is kept as the run stores it (float32) and checked; where that collides, the robot stays at
    q_prev.

    Args:
        g: the arrays.
        q_prev: the last executed posture (n,) [m, rad].
        q: the command (n,), replaced by the executed posture.

    Returns:
        Whether the command was cut short.
    """
    _, cut = advance(g, q_prev, q, g.plus)
    if not cut:
        return False
    for j in range(q.shape[0]):
        g.plus[j] = np.float64(np.float32(g.plus[j]))
    if collides(g, g.plus):
        q[:] = q_prev
    else:
        q[:] = g.plus
    return True


@entry
def last_free(g: Advance, q_from: FloatArray, q_to: FloatArray, out: FloatArray) -> tuple[float, bool]:
    """:func:`advance` called from Python (the backend's ``last_free``).

    Args:
        g: the backend's arrays.
        q_from: where the segment starts (n,) [m, rad].
        q_to: where it is commanded to end (n,) [m, rad].
        out: the posture reached (n,), written.

    Returns:
        (fraction, cut) as :func:`advance` returns them.
    """
    return advance(g, q_from, q_to, out)


@entry
def collides_batch(g: Advance, Q: FloatArray, out: NDArray[np.bool_]) -> None:
    """:func:`collides` for many postures (and one: a batch of one).

    Args:
        g: the arrays.
        Q: configurations (N, n) [m, rad].
        out: written with whether each collides (N,).
    """
    for i in range(Q.shape[0]):
        out[i] = collides(g, Q[i])
