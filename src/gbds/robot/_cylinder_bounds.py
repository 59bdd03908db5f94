"""A pair's bound through a cylinder's capsule: a cylinder lies in the capsule of its radius and segment,
so the points where that segment is closest to the other shape's core (closed forms: two segments, a box
and a segment) give a lower bound on the shapes' distance and, from two points of the shapes there, an
upper one; they meet where the shapes stand side by side (legs, an arm beside the trunk), and GJK
(:mod:`gbds.robot._gjk`) takes over from them where they do not.
"""

from __future__ import annotations

import math

from gbds._numba import inlined
from gbds._typing import FloatArray
from gbds.robot._gjk import _BOX, _CAPSULE, _CYLINDER, Vec, _gap, _project, _settled

#: A bound from a cylinder's capsule (:func:`_held`): the bound, its direction, whether it is within GJK's
#: tolerance, and the cylinder's point where GJK starts otherwise.
CapsuleBound = tuple[float, float, float, float, bool, Vec]


@inlined
def _closest_on_segments(A: FloatArray, ha: float, B: FloatArray, hb: float) -> tuple[float, float]:
    """The closest points of two segments (half lengths ha, hb along A's and B's z axes through their
    origins; Ericson's, in the centred parametrisation): their parameters s on A's, t on B's [m]."""
    u0, u1, u2 = A[0, 2], A[1, 2], A[2, 2]
    v0, v1, v2 = B[0, 2], B[1, 2], B[2, 2]
    w0, w1, w2 = A[0, 3] - B[0, 3], A[1, 3] - B[1, 3], A[2, 3] - B[2, 3]
    b = u0 * v0 + u1 * v1 + u2 * v2
    d = u0 * w0 + u1 * w1 + u2 * w2
    e = v0 * w0 + v1 * w1 + v2 * w2
    denom = 1.0 - b * b
    s = min(ha, max(-ha, (b * e - d) / denom)) if denom > 1e-12 else 0.0
    t = b * s + e
    if t < -hb or t > hb:  # t clamped: s is then the best for that t
        t = min(hb, max(-hb, t))
        s = min(ha, max(-ha, b * t - d))
    return s, t


@inlined
def _rim(kind: int, P: FloatArray, r: float, p: Vec, x: Vec) -> Vec:
    """A point of a shape near the point p of its core, towards x: a cylinder's across its axis (on the
    mantle at p's height, p on its segment), a capsule's straight towards x, a box's p itself."""
    e0, e1, e2 = x[0] - p[0], x[1] - p[1], x[2] - p[2]
    if kind == _CYLINDER:
        z = e0 * P[0, 2] + e1 * P[1, 2] + e2 * P[2, 2]
        e0, e1, e2 = e0 - z * P[0, 2], e1 - z * P[1, 2], e2 - z * P[2, 2]
    norm = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    scale = r / norm if norm > 0.0 and kind != _BOX else 0.0
    return p[0] + scale * e0, p[1] + scale * e1, p[2] + scale * e2


@inlined
def _held(
    ka: int, A: FloatArray, sa: FloatArray, B: FloatArray, sb: FloatArray, a: Vec, b: Vec
) -> CapsuleBound:
    """From a point a of the first shape's core and b of the second's segment (a cylinder, held in the
    capsule of its radius and segment): a lower bound on the shapes' distance, the larger of their gaps
    along the line from a to b and along the line between two points of the shapes, x near a towards b
    (:func:`_rim`) and y the cylinder's point closest to x; its direction; and whether it is within
    GJK's tolerance of the distance, which |y - x| bounds from above. Where a and b are the cores'
    closest points within the segments' lengths (cylinders side by side, an arm beside the trunk) the
    bounds meet; and y, where GJK starts when they do not."""
    e0, e1, e2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    x = _rim(ka, A, sa[0], a, b)
    y = _project(_CYLINDER, B, sb, x[0], x[1], x[2])
    f0, f1, f2 = y[0] - x[0], y[1] - x[1], y[2] - x[2]
    upper = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    if e0 * e0 + e1 * e1 + e2 * e2 == 0.0 or upper == 0.0:  # the shapes meet there: GJK decides
        return -math.inf, 1.0, 0.0, 0.0, False, y
    radius = sa[0] if ka == _CAPSULE else 0.0  # the second is a cylinder: its radius is in its extent
    gap, n0, n1, n2 = _gap(ka, A, sa, _CYLINDER, B, sb, e0, e1, e2)
    other, m0, m1, m2 = _gap(ka, A, sa, _CYLINDER, B, sb, f0, f1, f2)
    if other > gap:
        gap, n0, n1, n2 = other, m0, m1, m2
    lower = gap - radius
    return lower, n0, n1, n2, lower > 0.0 and _settled(upper, lower, 0.0, math.inf), y


@inlined
def _capsules(ka: int, A: FloatArray, sa: FloatArray, B: FloatArray, sb: FloatArray) -> CapsuleBound:
    """:func:`_held` of a capsule or cylinder and a cylinder at their segments' closest points (closed
    form)."""
    s, t = _closest_on_segments(A, sa[1], B, sb[1])
    a = (A[0, 3] + s * A[0, 2], A[1, 3] + s * A[1, 2], A[2, 3] + s * A[2, 2])
    b = (B[0, 3] + t * B[0, 2], B[1, 3] + t * B[1, 2], B[2, 3] + t * B[2, 2])
    return _held(ka, A, sa, B, sb, a, b)


@inlined
def _slope(A: FloatArray, sa: FloatArray, p: Vec, u: Vec, t: float) -> float:
    """Half the derivative in t of the squared distance from the point p + t u to a box (A, sa), p and u
    along the box's axes: nondecreasing (the squared distance is convex, piecewise quadratic)."""
    slope = 0.0
    for k in range(3):
        x = p[k] + t * u[k]
        if x > sa[k]:
            slope += u[k] * (x - sa[k])
        elif x < -sa[k]:
            slope += u[k] * (x + sa[k])
    return slope


@inlined
def _box_segment(A: FloatArray, sa: FloatArray, B: FloatArray, sb: FloatArray) -> CapsuleBound:
    """:func:`_held` of a box and a cylinder at the closest points of the box and the cylinder's segment
    (closed form: the squared distance along the segment is convex and piecewise quadratic; its slope,
    linear between the points where the segment crosses a face's plane, vanishes between the last of
    those below zero and the first above; a box face beside a cylinder's side is then exact)."""
    e0, e1, e2 = B[0, 3] - A[0, 3], B[1, 3] - A[1, 3], B[2, 3] - A[2, 3]
    p = (  # the segment's centre and direction along the box's axes
        A[0, 0] * e0 + A[1, 0] * e1 + A[2, 0] * e2,
        A[0, 1] * e0 + A[1, 1] * e1 + A[2, 1] * e2,
        A[0, 2] * e0 + A[1, 2] * e1 + A[2, 2] * e2,
    )
    u = (
        A[0, 0] * B[0, 2] + A[1, 0] * B[1, 2] + A[2, 0] * B[2, 2],
        A[0, 1] * B[0, 2] + A[1, 1] * B[1, 2] + A[2, 1] * B[2, 2],
        A[0, 2] * B[0, 2] + A[1, 2] * B[1, 2] + A[2, 2] * B[2, 2],
    )
    h = sb[1]
    lo, hi = -h, h
    f_lo, f_hi = _slope(A, sa, p, u, lo), _slope(A, sa, p, u, hi)
    if f_lo < 0.0 < f_hi:
        for k in range(3):
            if u[k] != 0.0:
                for side in (-1.0, 1.0):
                    t = (side * sa[k] - p[k]) / u[k]
                    if lo < t < hi:
                        f = _slope(A, sa, p, u, t)
                        if f <= 0.0:
                            lo, f_lo = t, f
                        else:
                            hi, f_hi = t, f
        t = lo - f_lo * (hi - lo) / (f_hi - f_lo) if f_hi > f_lo else lo
    else:
        t = lo if f_lo >= 0.0 else hi
    b = (B[0, 3] + t * B[0, 2], B[1, 3] + t * B[1, 2], B[2, 3] + t * B[2, 2])
    a = _project(_BOX, A, sa, b[0], b[1], b[2])
    return _held(_BOX, A, sa, B, sb, a, b)
