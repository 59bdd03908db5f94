"""Conservative advancement along a joint-space segment: the geometric collision backend's kernels.

The pairs of shapes are taken by groups, one per two bodies (a body and a part of the world: a fixed link,
an obstacle, the floor): a group's clearance is the distance of two bounding spheres fixed on its bodies
while they are :data:`SPHERE_TRUST` apart or more, else the least bound of its pairs
(:func:`~gbds.robot._shape_kernels.pair_distance`): a lower bound either way, a pure function of the
posture, and most groups cost one sphere distance. Along q(s) = q_from + s (q_to - q_from), s in [0, 1], a
group at clearance d cannot touch before s + d / r, where r bounds how fast it can
close per unit of s: every point of a side's sphere moves at most sum_j |dq_j| L_j, over the joints j between
its body and the two bodies' common ancestor (the joints above it move both alike), L_j the lever of joint j
(revolute: the chain's joint-to-joint offsets from j down to the body, plus the sphere's reach from the body's
origin; prismatic: 1), posture independent (:func:`~gbds.robot._advance_arrays.levers`). A second,
posture-dependent bound is the gap along a separating direction, held in the common ancestor's frame: it stays
above d - c t - M t^2 / 2, with c the pair's closing speed along it at the check (~0 or negative for a pair
that slides past or moves apart) and M a bound on a point's acceleration (derived in
:mod:`gbds.robot._advance_bounds`). A far group takes its bounding spheres and the line between them; a near
group each pair's, along the direction :func:`~gbds.robot._shape_kernels.pair_separation_of` gives with its
bound. Each group keeps the longer of the two certificates (each is sound), up to where its clearance may have
fallen to half its floor (below); the segment advances to the earliest certificate's end, evaluates there the
groups whose certificate ends there or is past its middle (a renewal is sound at any check: that the renewals
fall together saves most checks), and renews them; every group is evaluated at both ends. A group's floor is
the stop clearance, or, for a group that starts closer than that (a posture resting against another body), its
last clearance: such a group may move apart, or on while its clearance does not decrease from one check to the
next. The robot stops at the first check where a group's clearance is below its floor (at the check before,
should a bound there be <= 0 or the group have started closer than the stop clearance, whatever the other
groups there say: a resting group's clearance never falls below its start's, so it cannot creep towards the
contact over commands, halving at each stop): the whole path to the posture returned is certified free of
contact between the shapes, which is stricter than any discrete sweep, and that posture keeps a clearance of
about half the stop clearance or more.

A segment that starts resting mostly stops at its first check, at its start, on the resting group: its
other groups' full certificates wait until that check passes, where the rate alone carries them past it
(:func:`~gbds.robot._advance_certificates._certify_start`).

The clearances at the last posture evaluated whole are memoised (the next segment starts where the last
ended): a pure function of the posture, so the answers do not depend on the calls before.

The kernels compile without numba's runtime (:data:`gbds._numba.lean`): it counted references of every
array they bind, about 800 atomic operations a segment. Those that take the arrays' tuple
(:class:`~gbds.robot._advance_arrays.Advance`) and run at every check are inlined into :func:`advance`: a
call passes each array as seven values or more; a kernel called apart (:func:`_pairs_least`) takes only
the arrays it reads. An inlined kernel compiles anew at each of its sites, so each has one in
:func:`advance`; a full evaluation (:func:`_evaluate_all`, where the memo does not hold a segment's start,
and the loop's check of a cut posture) is a call, which costs little beside it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, inlined, lean
from gbds._typing import FloatArray, IntArray
from gbds.robot._advance_arrays import Advance
from gbds.robot._advance_bounds import (
    _member,
    _placed,
    _rates,
    _side_gap,
    _twists,
)
from gbds.robot._advance_certificates import _certify, _certify_start, _deferred
from gbds.robot._advance_start import _copy, _copy3, _keep_start, _restore_start
from gbds.robot._shape_kernels import ShapeSet, _box_point, body_placements, pair_arrays, pair_separation_to

__all__ = [
    "MAX_CHECKS",
    "SPHERE_TRUST",
    "advance",
    "collides",
    "collides_batch",
    "collision_cut",
    "group_clearances",
    "last_free",
]

#: Checks along one segment at most: a pair that slides along another just above the stop clearance
#: advances by steps of about sqrt(clearance / M) (the gap along its direction); past this many the robot
#: stops where it is (certified).
MAX_CHECKS = 4096


#: A group whose bounding spheres are at least this far apart [m] takes their distance as its clearance;
#: closer, the distances of its pairs of shapes are computed.
SPHERE_TRUST = 0.03


@inlined
def _side_centre(g: Advance, k: int, side: int) -> tuple[float, float, float]:
    """A group side's sphere centre in the world [m]."""
    c = g.side_centre
    return _placed(g.poses, g.side_body[k, side], c[k, side, 0], c[k, side, 1], c[k, side, 2])


@lean
def _pairs_least(
    i0: int,
    i1: int,
    h0: int,
    h1: int,
    low: float,
    bound: FloatArray,
    own: IntArray,
    normal: FloatArray,
    exact: IntArray,
    radius: FloatArray,
    poses: FloatArray,
    member: IntArray,
    held: IntArray,
    centres: FloatArray,
    index: IntArray,
    shapes: ShapeSet,
) -> float:
    """The least bound of a near group's pairs (entries i0 to i1 of ``group_pairs``, its shapes entries h0
    to h1 of ``group_held``; each pair's into ``bound``; into ``own`` whether it is the shapes' own, and
    then into ``normal`` the direction it is a gap along): each pair's bounding spheres (a sphere's is
    itself), then the others' own bounds in ascending order of their spheres' where they could lower the
    least, each sought only up to the least (:func:`~gbds.robot._shape_kernels.pair_separation_to`: the
    separating axes first, GJK where they fall short). The bound is the least over the pairs of the
    largest bound each got, a pure function of the posture; but once it falls below ``low`` > 0 (a resting
    group's floor at a check: it stops the robot however low it goes) the search ends there, the least
    then only an upper bound of that. A call of its own (inlined, it would compile at each of its sites), on
    the arrays it reads: the whole tuple would add some 400 values to the call."""
    least, pending = np.inf, 0
    pairs, kind, size, placement, owner, work = pair_arrays(shapes)
    for h in range(h0, h1):  # each shape placed once, not once for each of its pairs
        k = held[h]
        c0, c1, c2 = _placed(poses, owner[k], placement[k, 0, 3], placement[k, 1, 3], placement[k, 2, 3])
        centres[k, 0], centres[k, 1], centres[k, 2] = c0, c1, c2
    for i in range(i0, i1):
        a, b = member[i, 0], member[i, 1]
        e0, e1, e2 = (
            centres[a, 0] - centres[b, 0],
            centres[a, 1] - centres[b, 1],
            centres[a, 2] - centres[b, 2],
        )
        d = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - radius[i, 0] - radius[i, 1]
        bound[i] = d
        own[i] = -1 + exact[i]  # -1: a pair whose own bound is still to be sought
        pending += 1 - exact[i]
        if exact[i] == 1:
            least = min(least, d)
    if pending > 0:
        # the pairs in ascending order of their spheres' bound, no sorted copy
        while least > 0.0 and least >= low:
            nearest, best = -1, least
            for i in range(i0, i1):
                if own[i] == -1 and bound[i] < best:
                    nearest, best = i, bound[i]
            if nearest < 0:
                break
            d, n0, n1, n2 = pair_separation_to(
                pairs, kind, size, placement, owner, index[nearest], poses, least, work
            )
            own[nearest] = 1 if d > bound[nearest] else 0
            normal[nearest, 0], normal[nearest, 1], normal[nearest, 2] = n0, n1, n2
            bound[nearest] = max(bound[nearest], d)
            least = min(least, bound[nearest])
        for i in range(i0, i1):
            own[i] = max(own[i], 0)
    return least


@lean
def _box_pairs_least(
    i0: int,
    i1: int,
    bound: FloatArray,
    own: IntArray,
    normal: FloatArray,
    first: IntArray,
    radius: FloatArray,
    poses: FloatArray,
    body: IntArray,
    origin: FloatArray,
    frame: FloatArray,
    size: FloatArray,
) -> tuple[float, int]:
    """:func:`_pairs_least` for a group against a world box (placed at ``frame``, half extents ``size``;
    the box's bounding sphere holds little of a table), its first part: each pair's first shape's bounding
    sphere against the box itself, a few operations, along the direction to the box's closest point
    (exact for a sphere, ``first``). Returns the least over the spheres' pairs and how many pairs have
    another first shape (:func:`_box_others_least` then, where the least is > 0). Without the shape set,
    which would add its 13 arrays to the call."""
    least, others = np.inf, 0
    for i in range(i0, i1):
        u0, u1, u2 = _member(poses, body, origin, i, 0)
        d, n0, n1, n2 = _box_point(frame, size, u0, u1, u2)
        bound[i], own[i] = d - radius[i, 0], 1
        normal[i, 0], normal[i, 1], normal[i, 2] = n0, n1, n2
        least = min(least, bound[i]) if first[i] == 1 else least
        others += 1 - first[i]
    return least, others


@lean
def _box_others_least(
    i0: int,
    i1: int,
    least: float,
    bound: FloatArray,
    normal: FloatArray,
    first: IntArray,
    poses: FloatArray,
    index: IntArray,
    shapes: ShapeSet,
) -> float:
    """:func:`_box_pairs_least`'s second part: pair_separation_to, up to the least so far, for the pairs
    whose first shape is not a sphere, where their bounding sphere's bound could lower it; the least."""
    pairs, kind, sizes, placement, owner, work = pair_arrays(shapes)
    for i in range(i0, i1):
        if least <= 0.0:
            break
        if bound[i] < least and first[i] == 0:
            d, n0, n1, n2 = pair_separation_to(
                pairs, kind, sizes, placement, owner, index[i], poses, least, work
            )
            if d > bound[i]:
                bound[i] = d
                normal[i, 0], normal[i, 1], normal[i, 2] = n0, n1, n2
            least = min(least, bound[i])
    return least


@inlined
def _spheres(g: Advance, k: int) -> float:
    """The distance of group k's two bounding spheres at the placed posture (the first's height above a
    half-space second side) [m]."""
    gap, _, _, _ = _side_gap(
        _side_centre(g, k, 0),
        _side_centre(g, k, 1),
        g.side_radius,
        g.side_world,
        g.side_frame,
        g.side_size,
        k,
    )
    return gap


@inlined
def _evaluate(g: Advance, todo: IntArray, m: int, early: bool) -> float:
    """The clearance bounds of groups todo[:m] at the placed posture into ``memo_d``; the least [m].

    A group's clearance is its spheres' distance when that is at least :data:`SPHERE_TRUST`, else the
    larger of it and its pairs' least bound (<= 0 at the first touch, :func:`_pairs_least`); whether it
    was near, and then each pair's bound, are kept for its certificate (``near``, ``pair_bound``). The
    spheres first, the near groups after, every array taken out of the tuple once. At a check (``early``) a
    resting group's pairs are sought only until its clearance is below its floor (:func:`_pairs_least`):
    the verdict is the same, and a check that stops the robot memoises nothing.
    """
    memo, near, start = g.memo_d, g.near, g.group_start
    for t in range(m):
        k = todo[t]
        d = _spheres(g, k)
        memo[k] = d
        near[k] = d < SPHERE_TRUST
    bound, own, normal, exact, radius = (
        g.pair_bound,
        g.pair_own,
        g.pair_normal,
        g.member_spheres,
        g.member_bound,
    )
    poses, body, origin, index, shapes = g.poses, g.member_body, g.member_origin, g.group_pairs, g.shapes
    world, frame, size, first = g.side_world, g.side_frame, g.side_size, g.member_first
    member, held, held_start, centres = g.member, g.group_held, g.held_start, g.centres
    floor, stop = g.floor, g.stop[0]
    least = np.inf
    for t in range(m):
        k = todo[t]
        if near[k] == 1 and world[k] == 2:
            i0, i1 = start[k], start[k + 1]
            pairs, others = _box_pairs_least(
                i0, i1, bound, own, normal, first, radius, poses, body, origin, frame[k], size[k]
            )
            if others > 0 and pairs > 0.0:
                pairs = _box_others_least(i0, i1, pairs, bound, normal, first, poses, index, shapes)
            memo[k] = max(memo[k], pairs)
        elif near[k] == 1:
            low = floor[k] if early and floor[k] < stop else 0.0
            pairs = _pairs_least(
                start[k],
                start[k + 1],
                held_start[k],
                held_start[k + 1],
                low,
                bound,
                own,
                normal,
                exact,
                radius,
                poses,
                member,
                held,
                centres,
                index,
                shapes,
            )
            memo[k] = max(memo[k], pairs)
        least = min(least, memo[k])
    return least


@lean
def _evaluate_all(g: Advance, q: FloatArray) -> float:
    """Every group's clearance at q into the memo; the least of them [m] (inf without groups). A call,
    though it takes the tuple: a full evaluation costs far more than the call, and inlined it would
    compile into every caller, the loop's blocks among them."""
    body_placements(q, g.shapes, g.poses)
    least = _evaluate(g, g.every, g.every.shape[0], False)
    _memorise(g, q)
    return least


@inlined
def _memorise(g: Advance, q: FloatArray) -> None:
    """The memo set to q, its clearances already in ``memo_d`` and its placements in ``poses``."""
    _copy(g.memo_q, q)
    _copy3(g.memo_poses, g.poses)
    g.memo_valid[0] = 1


@inlined
def _memoised(g: Advance, q: FloatArray) -> bool:
    """Whether the memo holds the clearances of exactly q."""
    same, memo = g.memo_valid[0] == 1, g.memo_q
    for j in range(q.shape[0]):
        same &= memo[j] == q[j]
    return same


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
#: floor, still > 0); the robot stops at the check before (a clearance bound <= 0, or a resting group closer).
_PASS, _HERE, _BACK = 0, 1, 2


@inlined
def _outcome(d: float, floor: float, stop: float) -> int:
    """A group's check at clearance d against its floor: the outcome. A resting group (its floor below
    the stop clearance) stops the robot at the check before, where its clearance was: no creep."""
    if d <= 0.0:
        return _BACK
    if d < floor:
        return _HERE if floor >= stop else _BACK
    return _PASS


@inlined
def _verdict(g: Advance, todo: IntArray, m: int) -> int:
    """Groups todo[:m] checked, their clearances in ``memo_d``: a pass, else the robot stops at the
    check before when any group says so (:func:`_outcome`: a bound <= 0, or a resting group closer than
    its floor), else here."""
    memo, floor, stop = g.memo_d, g.floor, g.stop[0]
    verdict = _PASS
    for t in range(m):
        k = todo[t]
        verdict = max(verdict, _outcome(memo[k], floor[k], stop))
        if verdict == _BACK:
            break
    return verdict


@lean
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
    dq, todo, expiry, halfway = g.step, g.todo, g.expiry, g.halfway
    for j in range(n):
        dq[j] = q_to[j] - q_from[j]
    _rates(g, dq)
    if _memoised(g, q_from):
        _copy3(g.poses, g.memo_poses)  # the certificates' twists
    else:
        _evaluate_all(g, q_from)
    _twists(g)
    g.floor.fill(0.0)  # a group closer than the stop clearance at the start may move apart
    if _verdict(g, g.every, G) != _PASS:
        _copy(out, q_from)
        return 0.0, True
    g.memo_valid[0] = 0  # memo_d is overwritten from here on
    resting = _certify_start(g)  # only a resting group stops a segment at its first check, at its start
    s, q = 0.0, g.point
    for _ in range(MAX_CHECKS):
        nxt = 1.0  # the earliest certificate's end
        for k in range(G):
            nxt = min(nxt, expiry[k])
        end = nxt >= 1.0  # every pair is checked there, the memo the next segment starts from
        for j in range(n):
            q[j] = q_to[j] if end else q_from[j] + nxt * dq[j]
        body_placements(q, g.shapes, g.poses)
        m = 0
        for k in range(G):  # the groups whose certificates end here or are past their middle
            todo[m] = k
            m += 1 if end or halfway[k] <= nxt else 0
        first = resting and s == 0.0
        if first:
            _keep_start(g, todo, m)
        _evaluate(g, todo, m, True)
        outcome = _verdict(g, todo, m)
        if outcome == _BACK:
            break
        if outcome == _HERE or end:
            if end and outcome == _PASS:
                _memorise(g, q_to)
            _copy(out, q)
            return (1.0, False) if end else (nxt, True)
        # at the end no certificate is needed: the next segment renews them all for its own motion
        # one site of the inlined _certify (each site compiles it anew): the groups deferred at a resting
        # start first, from the start (its placements, its twists still here), then those checked here
        c = _deferred(g, todo, m) if first else m
        for late in range(2):
            if late == 1:
                _twists(g)
            a, b = (m, c) if late == 0 else (0, m)
            _certify(g, todo[a:b], b - a, 0.0 if late == 0 else nxt, g.memo_poses if late == 0 else g.poses)
        s = nxt
    if s == 0.0 and resting:  # stopped where it started (a resting group closing at once): its memo
        _restore_start(g, q_from)
    for j in range(n):
        out[j] = q_from[j] + s * dq[j]
    return s, True


@inlined
def collides(g: Advance, q: FloatArray) -> bool:
    """Whether a posture may be in collision: a group's clearance bound <= 0 (memoised).

    Args:
        g: the arrays.
        q: the configuration (n,) [m, rad].

    Returns:
        True if a group's lower bound is <= 0.
    """
    if _memoised(g, q):  # the loop's re-check of a cut that stopped where it started
        least = np.inf
        for k in range(g.memo_d.shape[0]):
            least = min(least, g.memo_d[k])
        return least <= 0.0
    return _evaluate_all(g, q) <= 0.0


@inlined
def collision_cut(g: Advance, q_prev: FloatArray, q: FloatArray) -> bool:
    """The exploration loop's cut (:func:`gbds.runs.loop._cut`) as a kernel: q replaced by q+.

    A cut q+ is kept as the run stores it (float32) and checked; where that collides, the robot stays at
    q_prev. A q+ that is q_prev itself (a segment stopped where it started, as a command pressed against
    a contact is) needs no check: the robot stays there either way. Inlined into the loop's block: a
    helper that takes the arrays' tuple pays a reference count of each of its arrays at every call.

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
    same = True
    for j in range(q.shape[0]):
        g.plus[j] = np.float64(np.float32(g.plus[j]))
        same &= g.plus[j] == q_prev[j]
    if same or collides(g, g.plus):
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
