"""The certificates of conservative advancement (:mod:`gbds.robot._advance_kernels`): how far along a segment
each group of pairs keeps at least half its floor from a check, by the rate or by the gap along a separating
direction (:mod:`gbds.robot._advance_bounds`), and a segment's first certificates, deferred where a group
rests at its start."""

from __future__ import annotations

import numpy as np

from gbds._numba import inlined
from gbds._typing import FloatArray, IntArray
from gbds.robot._advance_arrays import Advance
from gbds.robot._advance_bounds import _approach, _motions, _pairs_certificate, _side_gap, _speed, _within


@inlined
def _by_rate(d: float, f: float, r: float) -> float:
    """How far along s [unit s] a clearance d [m] closing at most at the rate r cannot fall to half the
    floor f: (d - f / 2) / r (inf for a group that cannot close)."""
    return (d - 0.5 * f) / r if r > 0.0 else np.inf


@inlined
def _certify(g: Advance, todo: IntArray, m: int, s: float, poses: FloatArray) -> None:
    """Groups todo[:m], which passed their check at s (:func:`~gbds.robot._advance_kernels._verdict`;
    their clearances in ``memo_d``, the bodies' twists there in ``twists`` and their placements
    ``poses``): each its next floor and certificate, up to where its clearance may have fallen to half
    its floor by either closing bound: d - r t (the rate) or the gap along the line between its bounding
    spheres, d - c t - M t^2 / 2 (c its closing speed along that line here, M the twist's change), and,
    when near, each pair's (see :mod:`gbds.robot._advance_kernels`)."""
    memo, floor, expiry, rate, accel, near = g.memo_d, g.floor, g.expiry, g.rate, g.accel, g.near
    halfway, start, side, stop = g.halfway, g.group_start, g.side_radius, g.stop[0]
    bound, own, normal, rho = g.pair_bound, g.pair_own, g.pair_normal, g.member_rho
    body, origin = g.member_body, g.member_origin
    twists, side_body, ancestor, centre = g.twists, g.side_body, g.ancestor, g.side_centre
    world, frame, size = g.side_world, g.side_frame, g.side_size
    for t in range(m):
        k = todo[t]
        d = memo[k]
        f = min(stop, d)
        floor[k] = f
        certified = _by_rate(d, f, rate[k])
        if s + certified < 1.0:  # the rate does not reach the segment's end: the twists may
            a, b = _motions(twists, side_body, ancestor, poses, centre, k)
            x, y = (a[0], a[1], a[2]), (b[0], b[1], b[2])
            gap, n0, n1, n2 = _side_gap(x, y, side, world, frame, size, k)  # <= d
            closing = _approach(a, b, x, y, (n0, n1, n2))
            certified = max(certified, _within(gap - 0.5 * f, closing, accel[k]))
            if near[k] == 1 and s + certified < 1.0:  # the pairs' could last longer
                pairs = _pairs_certificate(
                    start[k],
                    start[k + 1],
                    a,
                    b,
                    0.5 * f,
                    _speed(a, b, side[k, 0], side[k, 1]),
                    accel[k],
                    certified,
                    bound,
                    own,
                    normal,
                    rho,
                    poses,
                    body,
                    origin,
                )
                certified = max(certified, pairs)
        expiry[k] = s + certified
        # renewed at a check past its certificate's middle: the groups' checks fall together
        halfway[k] = s + 0.5 * certified if s + certified < 1.0 else np.inf


@inlined
def _certify_start(g: Advance) -> bool:
    """Every group's certificate from the segment's start (its clearances in ``memo_d``, each > 0): whether
    a group rests (closer than the stop clearance). Then the segment mostly stops at its first check, at its
    start, on that group: the resting groups are certified first, a group that the rate alone carries past
    the earliest of theirs gets only that (floor the stop clearance, halfway inf: deferred to
    :func:`_deferred`), the others in full; the first check falls where full certificates put it."""
    memo, floor, expiry, halfway, rate, todo = g.memo_d, g.floor, g.expiry, g.halfway, g.rate, g.todo
    G, stop = memo.shape[0], g.stop[0]
    m = 0
    for k in range(G):
        todo[m] = k
        m += 1 if memo[k] < stop else 0
    resting = m > 0
    # without a resting group (m = 0, first = 1) a group deferred here gets what _certify gives one whose
    # rate reaches the segment's end: floor the stop clearance, that certificate, halfway inf
    first = 1.0
    for rest in range(2):  # the resting groups, then the others: one site of the inlined _certify
        _certify(g, todo, m, 0.0, g.poses)
        if rest == 1:
            break
        for t in range(m):
            first = min(first, expiry[todo[t]])
        m = 0
        for k in range(G):
            if memo[k] < stop:
                continue
            cheap = _by_rate(memo[k], stop, rate[k])
            if cheap >= first:
                floor[k], expiry[k], halfway[k] = stop, cheap, np.inf
            else:
                todo[m] = k
                m += 1
    return resting


@inlined
def _deferred(g: Advance, todo: IntArray, m: int) -> int:
    """After a resting segment's first check passed (it evaluated todo[:m]): the groups deferred at its
    start (:func:`_certify_start`) appended to todo[m:], their end returned. Their full certificates are
    then made from the start, its placements (``memo_poses``) and twists (not yet the check's), its
    clearances, nearness and pair bounds still theirs (no check evaluated them)."""
    expiry, halfway, c = g.expiry, g.halfway, m
    for k in range(expiry.shape[0]):
        if halfway[k] == np.inf and expiry[k] < 1.0:
            todo[c] = k
            c += 1
    return c
