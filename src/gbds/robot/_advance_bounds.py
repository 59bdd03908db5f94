"""The closing bounds of conservative advancement (:mod:`gbds.robot._advance_kernels`): how long a group
of pairs keeps its clearance along a joint-space segment q(s) = q_from + s (q_to - q_from).

**The rate** (posture independent, :func:`_rates`): every point of a side's sphere moves at most
r = sum_j |dq_j| L_j per unit of s, over the joints j between its body and the two bodies' common
ancestor, L_j the joint's lever (:func:`~gbds.robot._advance_arrays.levers`); a clearance d lasts d / r.
L_j is linear in the sphere's reach, so the sums are prefix sums along each body's chain (:func:`_rates`).

**The gap along a separating direction** (at the check). Let shapes A and B have a lower bound d on their
distance and a unit direction n from A towards B with gap(n) = min_{y in B} n.y - max_{x in A} n.x >= d
at s0, and hold n fixed in the frame of the bodies' common ancestor (the joints above it move both alike
and change no distance). For any unit n the gap bounds the distance from below (|y - x| >= n.(y - x)),
so it suffices to bound how fast gap(n) can fall. For a point x of A, in the ancestor's frame,
n.x(s0 + t) <= n.x(s0) + t n.v_x + t^2 M_A / 2: v_x = v(p) + w x (x - p) is x's velocity at s0 (p the
shape's reference point, v(p) its body's velocity there and w its turn rate, relative to the ancestor, per
unit of s), and M_A bounds the acceleration of any point of the side under constant joint rates (each
joint's axis turned by the joints above it, the point moving about the joint's origin: sum_j |dq_j| (2 L_j
sum_{i above j} |dq_i| + sum_{i at or below j} |dq_i| L_i), over the joints below the ancestor). With
|x - p| <= rho (the shape's bounding radius about p), n.(w x (x - p)) = (x - p).(n x w) <= |n x w| rho,
so max_x n.x(s0 + t) <= max_x n.x(s0) + t (n.v(p) + |n x w| rho) + t^2 M_A / 2, and min_y n.y likewise
from below for B. Hence the gap, and the distance, stays above d - c t - M t^2 / 2 with

    c = n.(v_A(p_A) - v_B(p_B)) + |n x w_A| rho_A + |n x w_B| rho_B,   M = M_A + M_B,

which lasts until :func:`_within`. For a sphere the support point along n is its centre plus r n however
its body turns: its turn term vanishes, and c is the centres' relative velocity along their line, ~0 or
negative for a pair that slides past or moves apart (where a point's speed |v| + |w| r stays large).
A far group takes its bounding spheres and the line between them; a near group each pair
(:func:`_pairs_certificate`): its shapes' bounding spheres and their line where its bound is theirs, else
its own bound and the direction :func:`~gbds.robot._shape_kernels.pair_separation_of` gives with it.
The velocities come from each body's twist at the check, formed once along the tree (:func:`_twists`):
a side's motion relative to the ancestor is the difference of the two bodies' twists.
"""

from __future__ import annotations

import numpy as np

from gbds._numba import entry, inlined, lean
from gbds._typing import FloatArray, IntArray
from gbds.robot._advance_arrays import Advance
from gbds.robot._shape_kernels import JOINT_REVOLUTE, _unit, body_placements, pair_separation_of

__all__ = ["Motion", "segment_rates"]

#: A group side's motion at a check: a point c [m], its velocity v and its body's turn rate w relative to
#: the common ancestor (per unit of s), in the world: (c, v, w).
Motion = tuple[float, float, float, float, float, float, float, float, float]


@inlined
def _placed(poses: FloatArray, b: int, x0: float, x1: float, x2: float) -> tuple[float, float, float]:
    """A point given in body b's frame, in the world [m] (b = -1: the world's, the identity last in
    ``poses``). No array views, and no branch: an early return in an inlined kernel costs numba a
    reference count of every array in reach, at each call."""
    return (
        poses[b, 0, 0] * x0 + poses[b, 0, 1] * x1 + poses[b, 0, 2] * x2 + poses[b, 0, 3],
        poses[b, 1, 0] * x0 + poses[b, 1, 1] * x1 + poses[b, 1, 2] * x2 + poses[b, 1, 3],
        poses[b, 2, 0] * x0 + poses[b, 2, 1] * x1 + poses[b, 2, 2] * x2 + poses[b, 2, 3],
    )


@inlined
def _member(
    poses: FloatArray, body: IntArray, origin: FloatArray, i: int, side: int
) -> tuple[float, float, float]:
    """The placement origin of pair entry i's shape on a side, in the world [m] (``member_body``,
    ``member_origin``: the arrays are taken out of the tuple once, not in the loops)."""
    return _placed(poses, body[i, side], origin[i, side, 0], origin[i, side, 1], origin[i, side, 2])


@inlined
def _rates(g: Advance, dq: FloatArray) -> None:
    """Each group's closing bounds over the whole segment (dq (n,)): the posture-independent rate into
    ``g.rate`` and the bound on its twist bound's change into ``g.accel`` [m per unit s].

    A side's lever for the e-th joint of its body's chain is alpha_e R + beta_e (R its sphere's reach), so
    with w_e = |dq_e| its rate sum_{e < c} w_e L_e and its change bound sum_{e < c} w_e (2 L_e
    sum_{c > i > e} w_i + sum_{i <= e} w_i L_i) = sum_{e < c} w_e (sum_{i <= e} w_i L_i + 2 sum_{i < e}
    w_i L_i) (the same pairs of joints, each taken at the lower one; c the entries below the common
    ancestor) are R times one prefix sum plus another: the body's sums once, then O(1) a group side, all
    of positive terms."""
    P, joint, alpha, beta = g.prefix, g.body_joint, g.body_alpha, g.body_beta
    for b in range(joint.shape[0] - 1):  # the world's row stays zero
        la = lb = va = vb = 0.0
        for e in range(joint.shape[1]):
            j = joint[b, e]
            if j < 0:
                break
            w = abs(dq[j])
            la1, lb1 = la + w * alpha[b, e], lb + w * beta[b, e]
            va += w * (la1 + 2.0 * la)
            vb += w * (lb1 + 2.0 * lb)
            la, lb = la1, lb1
            P[b, e + 1, 0], P[b, e + 1, 1], P[b, e + 1, 2], P[b, e + 1, 3] = la, lb, va, vb
    cut, body, reach = g.cut, g.side_body, g.side_reach
    for k in range(g.rate.shape[0]):
        total, accel = 0.0, 0.0
        for side in range(2):
            b, c, R = body[k, side], cut[k, side], reach[k, side]
            total += R * P[b, c, 0] + P[b, c, 1]
            accel += R * P[b, c, 2] + P[b, c, 3]
        g.rate[k] = total
        g.accel[k] = accel


@inlined
def _twists(g: Advance) -> None:
    """Each body's twist at the placed posture per unit of s along the segment ``g.step``, in the world,
    into ``g.twists``: the parent's plus its joint's (a revolute joint about its axis a through its origin
    o turns at w = dq a and moves the world's origin at o x w; a prismatic one moves every point at dq a).
    A group side's motion relative to the common ancestor is the difference of the two bodies' twists."""
    parent, kind, axis, joint = g.shapes.parent, g.shapes.joint_kind, g.shapes.joint_axis, g.shapes.joint_q
    P, T, step = g.poses, g.twists, g.step
    for b in range(parent.shape[0]):
        j = joint[b]
        rate = step[j] if j >= 0 else 0.0
        x0, x1, x2 = axis[b, 0], axis[b, 1], axis[b, 2]
        a0 = rate * (P[b, 0, 0] * x0 + P[b, 0, 1] * x1 + P[b, 0, 2] * x2)
        a1 = rate * (P[b, 1, 0] * x0 + P[b, 1, 1] * x1 + P[b, 1, 2] * x2)
        a2 = rate * (P[b, 2, 0] * x0 + P[b, 2, 1] * x1 + P[b, 2, 2] * x2)
        o0, o1, o2 = P[b, 0, 3], P[b, 1, 3], P[b, 2, 3]
        turning = 1.0 if kind[b] == JOINT_REVOLUTE else 0.0
        p = parent[b]  # -1: the world's row, zero
        T[b, 0] = T[p, 0] + turning * (o1 * a2 - o2 * a1) + (1.0 - turning) * a0
        T[b, 1] = T[p, 1] + turning * (o2 * a0 - o0 * a2) + (1.0 - turning) * a1
        T[b, 2] = T[p, 2] + turning * (o0 * a1 - o1 * a0) + (1.0 - turning) * a2
        T[b, 3] = T[p, 3] + turning * a0
        T[b, 4] = T[p, 4] + turning * a1
        T[b, 5] = T[p, 5] + turning * a2


@inlined
def _side_motion(T: FloatArray, b: int, anc: int, c: tuple[float, float, float]) -> Motion:
    """The velocity at c [m] of body b relative to body ``anc`` and b's turn rate relative to it (per unit
    of s), in the world, from the placed bodies' twists T: (c, v, w), 9 floats."""
    w0, w1, w2 = T[b, 3] - T[anc, 3], T[b, 4] - T[anc, 4], T[b, 5] - T[anc, 5]
    c0, c1, c2 = c
    v0 = T[b, 0] - T[anc, 0] + w1 * c2 - w2 * c1
    v1 = T[b, 1] - T[anc, 1] + w2 * c0 - w0 * c2
    v2 = T[b, 2] - T[anc, 2] + w0 * c1 - w1 * c0
    return c0, c1, c2, v0, v1, v2, w0, w1, w2


@inlined
def _motions(
    T: FloatArray, body: IntArray, ancestor: IntArray, poses: FloatArray, centre: FloatArray, k: int
) -> tuple[
    Motion,
    Motion,
]:
    """:func:`_side_motion` of both sides of group k at their spheres' centres, from the twists T, the
    sides' bodies, the groups' ancestors, the placements and the spheres' centres on their bodies (the
    arrays taken out of the tuple by the caller: read from it in a branch, each costs a reference count)."""
    anc = ancestor[k]
    b0, b1 = body[k, 0], body[k, 1]
    x = _placed(poses, b0, centre[k, 0, 0], centre[k, 0, 1], centre[k, 0, 2])
    y = _placed(poses, b1, centre[k, 1, 0], centre[k, 1, 1], centre[k, 1, 2])
    return _side_motion(T, b0, anc, x), _side_motion(T, b1, anc, y)


@inlined
def _within(room: float, closing: float, accel: float) -> float:
    """The longest t [unit s] with closing t + accel t^2 / 2 <= room: how long a gap of ``room`` above a
    floor lasts when it shrinks at ``closing`` (< 0: it grows) with a change of at most ``accel``; 0 for
    room <= 0."""
    root = np.sqrt(closing * closing + 2.0 * accel * max(room, 0.0))
    # one division, the form without cancellation on either side
    t = (
        2.0 * room / (closing + root)
        if closing > 0.0
        else ((root - closing) / accel if accel > 0.0 else np.inf)
    )
    return t if room > 0.0 else 0.0


@inlined
def _turned(cross: float, rho: float) -> float:
    """How far a body turning at |n x w| = cross moves its shape's support point along n, the shape within
    rho of its reference point (0 for a body that does not turn, whatever rho: a half-space's is inf)."""
    return cross * rho if cross > 0.0 else 0.0


@inlined
def _approach(
    a: Motion,
    b: Motion,
    x: tuple[float, float, float],
    y: tuple[float, float, float],
    n: tuple[float, float, float],
) -> float:
    """How fast a point x on side a nears a point y on side b along n (held fixed in the common
    ancestor's frame) per unit of s at the check: n.(v_a(x) - v_b(y)), from the sides' :func:`_side_motion`.
    It is the closing speed of two spheres about x and y along their centre line (see the module)."""
    a0, a1, a2, av0, av1, av2, aw0, aw1, aw2 = a
    b0, b1, b2, bv0, bv1, bv2, bw0, bw1, bw2 = b
    r0, r1, r2 = x[0] - a0, x[1] - a1, x[2] - a2
    s0, s1, s2 = y[0] - b0, y[1] - b1, y[2] - b2
    u0 = av0 + aw1 * r2 - aw2 * r1 - (bv0 + bw1 * s2 - bw2 * s1)
    u1 = av1 + aw2 * r0 - aw0 * r2 - (bv1 + bw2 * s0 - bw0 * s2)
    u2 = av2 + aw0 * r1 - aw1 * r0 - (bv2 + bw0 * s1 - bw1 * s0)
    return n[0] * u0 + n[1] * u1 + n[2] * u2


@inlined
def _turning(a: Motion, b: Motion, n: tuple[float, float, float], rho_a: float, rho_b: float) -> float:
    """How fast the support points along n of two shapes within rho_a and rho_b of their reference points
    can shift as sides a and b turn, per unit of s: |n x w_a| rho_a + |n x w_b| rho_b. With
    :func:`_approach` at the reference points, the closing speed of the shapes' gap along n (see the
    module)."""
    aw0, aw1, aw2, bw0, bw1, bw2 = a[6], a[7], a[8], b[6], b[7], b[8]
    n0, n1, n2 = n
    c0, c1, c2 = n1 * aw2 - n2 * aw1, n2 * aw0 - n0 * aw2, n0 * aw1 - n1 * aw0
    e0, e1, e2 = n1 * bw2 - n2 * bw1, n2 * bw0 - n0 * bw2, n0 * bw1 - n1 * bw0
    turning = _turned(np.sqrt(c0 * c0 + c1 * c1 + c2 * c2), rho_a)
    return turning + _turned(np.sqrt(e0 * e0 + e1 * e1 + e2 * e2), rho_b)


@inlined
def _line(x: tuple[float, float, float], y: tuple[float, float, float]) -> tuple[float, float, float, float]:
    """The distance from x to y [m] and the unit direction from x towards y (any unit vector when they
    coincide)."""
    e0, e1, e2 = y[0] - x[0], y[1] - x[1], y[2] - x[2]
    length = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    scale = 1.0 / length if length > 0.0 else 0.0
    return length, e0 * scale, e1 * scale, (e2 * scale if length > 0.0 else 1.0)


@inlined
def _side_gap(
    x: tuple[float, float, float],
    y: tuple[float, float, float],
    radius: FloatArray,
    world: IntArray,
    frame: FloatArray,
    size: FloatArray,
    k: int,
) -> tuple[float, float, float, float]:
    """A lower bound on group k's distance from its bounding spheres (centres x, y) [m], and a unit direction
    from the first side towards the second that it is a gap along. A world side taken as itself
    (``world[k]``, placed at ``frame[k]``): a half-space, the first sphere's height above it and down its
    normal; a box (half extents ``size[k]``), the sphere's distance to it (<= 0 inside) and the direction
    to its closest point (the box lies beyond the plane through that point across it)."""
    length, l0, l1, l2 = _line(x, y)
    e0, e1, e2 = x[0] - frame[k, 0, 3], x[1] - frame[k, 1, 3], x[2] - frame[k, 2, 3]
    out0 = out1 = out2 = 0.0  # from x back to the box's closest point, in the world
    outside, inside = 0.0, -np.inf
    for j in range(3):
        along = e0 * frame[k, 0, j] + e1 * frame[k, 1, j] + e2 * frame[k, 2, j]
        over = abs(along) - size[k, j]
        push = max(over, 0.0) * (-1.0 if along > 0.0 else 1.0)
        out0, out1, out2 = (
            out0 + push * frame[k, 0, j],
            out1 + push * frame[k, 1, j],
            out2 + push * frame[k, 2, j],
        )
        outside += max(over, 0.0) * max(over, 0.0)
        inside = max(inside, over)
    box = np.sqrt(outside) if outside > 0.0 else inside
    b0, b1, b2 = _unit(out0, out1, out2)
    height = frame[k, 0, 2] * e0 + frame[k, 1, 2] * e1 + frame[k, 2, 2] * e2
    kind = world[k]
    gap = length - radius[k, 0] - radius[k, 1]
    gap = height - radius[k, 0] if kind == 1 else (box - radius[k, 0] if kind == 2 else gap)
    n0 = -frame[k, 0, 2] if kind == 1 else (b0 if kind == 2 else l0)
    n1 = -frame[k, 1, 2] if kind == 1 else (b1 if kind == 2 else l1)
    n2 = -frame[k, 2, 2] if kind == 1 else (b2 if kind == 2 else l2)
    return gap, n0, n1, n2


@inlined
def _speed(a: Motion, b: Motion, reach_a: float, reach_b: float) -> float:
    """How fast any point of side a's sphere (radius ``reach_a`` about a's point) can near any point of
    side b's at the check, per unit of s: |v_a - v_b| + |w_a| reach_a + |w_b| reach_b (a point x of a
    moves at v_a + w_a x (x - c_a)); it bounds every pair's closing speed :func:`_pairs_certificate`
    forms (a shape's reference point and its bounding radius lie within its side's sphere)."""
    v0, v1, v2 = a[3] - b[3], a[4] - b[4], a[5] - b[5]
    wa = np.sqrt(a[6] * a[6] + a[7] * a[7] + a[8] * a[8])
    wb = np.sqrt(b[6] * b[6] + b[7] * b[7] + b[8] * b[8])
    return np.sqrt(v0 * v0 + v1 * v1 + v2 * v2) + wa * reach_a + wb * reach_b


@lean
def _pairs_certificate(
    i0: int,
    i1: int,
    a: Motion,
    b: Motion,
    low: float,
    speed: float,
    accel: float,
    beaten: float,
    bound: FloatArray,
    own: IntArray,
    normal: FloatArray,
    rho: FloatArray,
    poses: FloatArray,
    body: IntArray,
    origin: FloatArray,
) -> float:
    """How far along s a near group's pairs (entries i0 to i1) cannot fall to ``low`` [unit s]: each
    pair's gap along the line between its shapes' bounding spheres (spheres: no turn term) or, where its
    bound is the shapes' own (``own``), along the direction it is a gap along (``normal``; the shapes
    within ``rho`` of their placements' origins), closing at :func:`_approach` plus :func:`_turning`
    (the side's change bound serves every point of the side); any t <= ``beaten`` (the certificate it
    would replace) as soon as one pair's is. No pair closes faster than ``speed`` (:func:`_speed`), so a
    pair whose gap is above t (speed + accel t / 2) lasts past t and cannot lower it: it is skipped (the
    same certificate)."""
    t, reach = np.inf, np.inf  # reach: the room that lasts past t at that speed
    for i in range(i0, i1):
        if t <= beaten:
            break
        if bound[i] - low > reach:
            continue
        u = _member(poses, body, origin, i, 0)
        v = _member(poses, body, origin, i, 1)
        _, l0, l1, l2 = _line(u, v)
        mine = own[i] == 1
        n = (
            normal[i, 0] if mine else l0,
            normal[i, 1] if mine else l1,
            normal[i, 2] if mine else l2,
        )
        turning = _turning(a, b, n, rho[i, 0], rho[i, 1]) if mine else 0.0
        closing = _approach(a, b, u, v, n) + turning
        t = min(t, _within(bound[i] - low, closing, accel))
        reach = t * (speed + 0.5 * accel * t) * (1.0 + 1e-9)
    return t


@entry
def segment_rates(
    g: Advance, q_from: FloatArray, q_to: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Each group's and each pair's closing bounds along a segment at its start, for tests and scripts.

    Args:
        g: the arrays.
        q_from: the start (n,) [m, rad].
        q_to: the end (n,) [m, rad].

    Returns:
        (the posture-independent rate (G,), the distance of each group's bounding spheres (a sphere's height
        above a half-space side) [m] (G,) and their
        closing speed along the line between them (G,), the bound on the change of a closing speed (G,), each
        pair's own bound (Pp,) [m] and its closing speed along the direction it is a gap along (Pp,), pairs in
        ``group_pairs``' order, and each group's :func:`_speed` (G,)), in m per unit of s: along the segment a
        group closes no faster than the rate, a gap d closing at c with change M at s = 0 stays above d - c s
        - M s^2 / 2, and no pair's closing speed at s = 0 exceeds its group's speed.
    """
    g.step[:] = q_to - q_from
    _rates(g, g.step)
    body_placements(q_from, g.shapes, g.poses)
    _twists(g)
    S = g.shapes
    closing, gap, speed = np.empty(g.rate.shape[0]), np.empty(g.rate.shape[0]), np.empty(g.rate.shape[0])
    own, along = np.empty(g.group_pairs.shape[0]), np.empty(g.group_pairs.shape[0])
    for k in range(closing.shape[0]):
        a, b = _motions(g.twists, g.side_body, g.ancestor, g.poses, g.side_centre, k)
        x, y = (a[0], a[1], a[2]), (b[0], b[1], b[2])
        gap[k], n0, n1, n2 = _side_gap(x, y, g.side_radius, g.side_world, g.side_frame, g.side_size, k)
        closing[k] = _approach(a, b, x, y, (n0, n1, n2))
        speed[k] = _speed(a, b, g.side_radius[k, 0], g.side_radius[k, 1])
        for i in range(g.group_start[k], g.group_start[k + 1]):
            d, n0, n1, n2 = pair_separation_of(
                S.pairs, S.kind, S.size, S.placement, S.body, g.group_pairs[i], g.poses
            )
            u = _member(g.poses, g.member_body, g.member_origin, i, 0)
            v = _member(g.poses, g.member_body, g.member_origin, i, 1)
            own[i] = d
            n = (n0, n1, n2)
            along[i] = _approach(a, b, u, v, n) + _turning(a, b, n, g.member_rho[i, 0], g.member_rho[i, 1])
    return g.rate.copy(), gap, closing, g.accel.copy(), own, along, speed
