"""Compiled distance bounds between convex primitives placed on a robot's bodies (issue 26's geometric
collision backend).

A :class:`ShapeSet` holds, as plain arrays numba takes as they are, the tree kinematics of the bodies that
carry shapes, the shapes (sphere, capsule, box, cylinder, half-space: the kinds below) and the pairs to
check. :func:`body_placements` places the bodies at a configuration, :func:`pair_distance` bounds the
distance of one pair from below: closed forms for sphere/sphere, sphere/capsule, capsule/capsule,
sphere/box, sphere/cylinder and any shape against a half-space (its support function), and GJK on the
shapes' support functions (:mod:`gbds.robot._gjk`) for the rest. A cylinder lies in the capsule of its
radius and segment: against a cylinder, the points where the capsule's segment is closest (closed forms,
also against a box) give a lower bound and, from two points of the shapes there, an upper one, which meet
where the shapes stand side by side (:mod:`gbds.robot._cylinder_bounds`); GJK only where they do not. A
sphere and a capsule are a point and a segment grown by their radius: GJK works on those cores and the
radii are subtracted.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, helper, inlined, lean
from gbds._typing import FloatArray, IntArray
from gbds.robot._cylinder_bounds import _box_segment, _capsules, _closest_on_segments
from gbds.robot._gjk import Vec, axes_lower_bound, gjk_lower_bound

__all__ = [
    "BOX",
    "CAPSULE",
    "CYLINDER",
    "HALFSPACE",
    "JOINT_PRISMATIC",
    "JOINT_REVOLUTE",
    "SPHERE",
    "WORK",
    "ShapeSet",
    "body_placements",
    "distances",
    "pair_arrays",
    "pair_distance",
    "pair_separation_of",
    "pair_separation_to",
    "separations",
    "world_placements",
]

#: Shape kinds. ``size`` (3,): sphere (r, 0, 0); capsule (r, half length, 0) along its local z; box (3 half
#: extents); cylinder (r, half length, 0) along its local z; half-space: the solid below its placement's
#: plane z = 0 (the floor: the placement's z axis is its normal).
SPHERE, CAPSULE, BOX, CYLINDER, HALFSPACE = 0, 1, 2, 3, 4
#: The length of the pair kernels' scratch (:attr:`ShapeSet.work`): two placements and GJK's simplex.
WORK = 60
#: Joint kinds of :attr:`ShapeSet.joint_kind` (a continuous joint is revolute: gbds holds its angle).
JOINT_REVOLUTE, JOINT_PRISMATIC = 0, 1


class ShapeSet(NamedTuple):
    """The shapes of a robot and its scene, the kinematics that places them, and the pairs to check.

    Attributes:
        parent: each body's parent body (B,) int64 (-1: the world; parents come before children).
        joint_kind: each body's joint kind (B,) int64 (:data:`JOINT_REVOLUTE`, :data:`JOINT_PRISMATIC`).
        joint_axis: each joint's unit axis in its own frame (B, 3).
        joint_q: the configuration index of each body's joint (B,) int64 (-1: fixed).
        joint_placement: each joint's placement in its parent body's frame (B, 3, 4) [m]: rotation, then
            translation.
        body: each shape's body (S,) int64 (-1: the world: obstacles and the floor).
        kind: each shape's kind (S,) int64 (:data:`SPHERE` ... :data:`HALFSPACE`).
        placement: each shape's placement in its body's frame (S, 3, 4) [m].
        size: each shape's dimensions (S, 3) [m], as the kinds say.
        bound: the radius of a sphere about each shape's placement origin that holds it (S,) [m] (inf: a
            half-space).
        pairs: the shape pairs to check (Pp, 2) int64.
        pair_links: the body of each side of each pair (Pp, 2) int64 (-1: the world).
        work: the pair kernels' scratch (:data:`WORK`,), overwritten by each call that takes it (a
            kernel's allocation costs about as much as a pair's bound; the calls never overlap).
    """

    parent: NDArray[np.int64]
    joint_kind: NDArray[np.int64]
    joint_axis: FloatArray
    joint_q: NDArray[np.int64]
    joint_placement: FloatArray
    body: NDArray[np.int64]
    kind: NDArray[np.int64]
    placement: FloatArray
    size: FloatArray
    bound: FloatArray
    pairs: NDArray[np.int64]
    pair_links: NDArray[np.int64]
    work: FloatArray


@lean
def body_placements(q: FloatArray, shapes: ShapeSet, out: FloatArray) -> None:
    """The world placement of each body at a configuration.

    Args:
        q: the configuration (n,) [m, rad].
        shapes: the shape set.
        out: written with each body's world placement (B, 3, 4) [m].
    """
    for b in range(shapes.parent.shape[0]):
        M = shapes.joint_placement[b]
        x, y, z = shapes.joint_axis[b, 0], shapes.joint_axis[b, 1], shapes.joint_axis[b, 2]
        a = q[shapes.joint_q[b]] if shapes.joint_q[b] >= 0 else 0.0
        if shapes.joint_kind[b] == JOINT_REVOLUTE:
            # Rodrigues: R = I + s K + (1 - c) K^2, K = skew(axis)
            s, k = math.sin(a), 1.0 - math.cos(a)
            r00, r01, r02 = 1.0 - k * (y * y + z * z), k * x * y - s * z, k * x * z + s * y
            r10, r11, r12 = k * x * y + s * z, 1.0 - k * (x * x + z * z), k * y * z - s * x
            r20, r21, r22 = k * x * z - s * y, k * y * z + s * x, 1.0 - k * (x * x + y * y)
            t0 = t1 = t2 = 0.0
        else:
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
            t0, t1, t2 = x * a, y * a, z * a
        R = ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))
        # the joint's placement in the parent's frame, M (R, t), held in scalars: no scratch array
        L = (
            _joint_row(M, 0, R, t0, t1, t2),
            _joint_row(M, 1, R, t0, t1, t2),
            _joint_row(M, 2, R, t0, t1, t2),
        )
        p = shapes.parent[b]
        if p < 0:
            for i in range(3):
                for j in range(4):
                    out[b, i, j] = L[i][j]
        else:
            for i in range(3):
                a0, a1, a2 = out[p, i, 0], out[p, i, 1], out[p, i, 2]
                for j in range(4):
                    acc = a0 * L[0][j] + a1 * L[1][j] + a2 * L[2][j]
                    out[b, i, j] = acc + out[p, i, 3] if j == 3 else acc


@inlined
def _joint_row(
    M: FloatArray, i: int, R: tuple[Vec, Vec, Vec], t0: float, t1: float, t2: float
) -> tuple[float, float, float, float]:
    """Row i of M (R, t), M a joint's placement (3, 4), (R, t) its motion."""
    m0, m1, m2 = M[i, 0], M[i, 1], M[i, 2]
    return (
        m0 * R[0][0] + m1 * R[1][0] + m2 * R[2][0],
        m0 * R[0][1] + m1 * R[1][1] + m2 * R[2][1],
        m0 * R[0][2] + m1 * R[1][2] + m2 * R[2][2],
        m0 * t0 + m1 * t1 + m2 * t2 + M[i, 3],
    )


@inlined
def _compose(A: FloatArray, B: FloatArray, out: FloatArray) -> None:
    """out = A B for placements (3, 4): rotation, then translation."""
    for i in range(3):
        for j in range(4):
            acc = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
            out[i, j] = acc + A[i, 3] if j == 3 else acc


@inlined
def _shape_pose(placement: FloatArray, body: int, poses: FloatArray, out: FloatArray) -> None:
    """A shape's world placement (3, 4) from its placement on its body (-1: the world)."""
    if body < 0:
        for i in range(3):
            for j in range(4):
                out[i, j] = placement[i, j]
    else:
        _compose(poses[body], placement, out)


@inlined
def _centre(placement: FloatArray, body: IntArray, s: int, poses: FloatArray) -> tuple[float, float, float]:
    """A shape's placement origin in the world [m] (indexed element by element: no array views; one
    return: an early return in an inlined kernel costs numba a reference count of every array in reach)."""
    t0, t1, t2 = placement[s, 0, 3], placement[s, 1, 3], placement[s, 2, 3]
    b = body[s]
    c0, c1, c2 = t0, t1, t2
    if b >= 0:
        c0 = poses[b, 0, 0] * t0 + poses[b, 0, 1] * t1 + poses[b, 0, 2] * t2 + poses[b, 0, 3]
        c1 = poses[b, 1, 0] * t0 + poses[b, 1, 1] * t1 + poses[b, 1, 2] * t2 + poses[b, 1, 3]
        c2 = poses[b, 2, 0] * t0 + poses[b, 2, 1] * t1 + poses[b, 2, 2] * t2 + poses[b, 2, 3]
    return c0, c1, c2


@inlined
def _unit(x0: float, x1: float, x2: float) -> tuple[float, float, float]:
    """x normalised (any unit vector for x = 0: the direction of a touching pair is immaterial)."""
    norm = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if norm > 0.0:
        return x0 / norm, x1 / norm, x2 / norm
    return 1.0, 0.0, 0.0


@inlined
def _halfspace(
    kind: int, P: FloatArray, size: FloatArray, H: FloatArray
) -> tuple[float, float, float, float]:
    """The signed distance of a shape to a half-space (the height of its lowest point above the plane)
    and the direction from the shape to the half-space (down the plane's normal)."""
    n0, n1, n2 = H[0, 2], H[1, 2], H[2, 2]
    height = n0 * (P[0, 3] - H[0, 3]) + n1 * (P[1, 3] - H[1, 3]) + n2 * (P[2, 3] - H[2, 3])
    along = n0 * P[0, 2] + n1 * P[1, 2] + n2 * P[2, 2]
    if kind == HALFSPACE:  # two half-spaces always meet unless parallel: no world pair is checked
        d = -math.inf
    elif kind == SPHERE:
        d = height - size[0]
    elif kind == BOX:
        extent = 0.0
        for k in range(3):
            extent += size[k] * abs(n0 * P[0, k] + n1 * P[1, k] + n2 * P[2, k])
        d = height - extent
    elif kind == CAPSULE:
        d = height - size[1] * abs(along) - size[0]
    else:
        d = height - size[1] * abs(along) - size[0] * math.sqrt(max(0.0, 1.0 - along * along))
    return d, -n0, -n1, -n2


@inlined
def _segment_point(
    P: FloatArray, h: float, x0: float, x1: float, x2: float
) -> tuple[float, float, float, float]:
    """The distance [m] from a point to the segment of half length h along P's z axis through P's origin,
    and the direction from the point to the segment's closest point."""
    d0, d1, d2 = x0 - P[0, 3], x1 - P[1, 3], x2 - P[2, 3]
    t = min(h, max(-h, d0 * P[0, 2] + d1 * P[1, 2] + d2 * P[2, 2]))
    e0, e1, e2 = t * P[0, 2] - d0, t * P[1, 2] - d1, t * P[2, 2] - d2
    u0, u1, u2 = _unit(e0, e1, e2)
    return math.sqrt(e0 * e0 + e1 * e1 + e2 * e2), u0, u1, u2


@inlined
def _segments(A: FloatArray, ha: float, B: FloatArray, hb: float) -> tuple[float, float, float, float]:
    """The distance [m] between two segments (as :func:`_closest_on_segments` takes them) and the
    direction from A's closest point to B's."""
    s, t = _closest_on_segments(A, ha, B, hb)
    w0, w1, w2 = A[0, 3] - B[0, 3], A[1, 3] - B[1, 3], A[2, 3] - B[2, 3]
    x0, x1, x2 = (
        t * B[0, 2] - s * A[0, 2] - w0,
        t * B[1, 2] - s * A[1, 2] - w1,
        t * B[2, 2] - s * A[2, 2] - w2,
    )
    n0, n1, n2 = _unit(x0, x1, x2)
    return math.sqrt(x0 * x0 + x1 * x1 + x2 * x2), n0, n1, n2


@inlined
def _box_point(
    P: FloatArray, size: FloatArray, x0: float, x1: float, x2: float
) -> tuple[float, float, float, float]:
    """The signed distance [m] from a point to a box (negative inside: minus the depth) and the direction
    from the point to the box's closest point."""
    d0, d1, d2 = x0 - P[0, 3], x1 - P[1, 3], x2 - P[2, 3]
    outside = 0.0
    depth = math.inf
    n0 = n1 = n2 = 0.0
    for k in range(3):
        along = d0 * P[0, k] + d1 * P[1, k] + d2 * P[2, k]
        e = abs(along) - size[k]
        if e > 0.0:
            outside += e * e
            push = -e if along > 0.0 else e  # back onto the face, along the box's axis k
            n0, n1, n2 = n0 + push * P[0, k], n1 + push * P[1, k], n2 + push * P[2, k]
        depth = min(depth, -e)
    u0, u1, u2 = _unit(n0, n1, n2)
    return (math.sqrt(outside) if outside > 0.0 else -depth), u0, u1, u2


@inlined
def _cylinder_point(
    P: FloatArray, size: FloatArray, x0: float, x1: float, x2: float
) -> tuple[float, float, float, float]:
    """The signed distance [m] from a point to a cylinder (negative inside: minus the depth) and the
    direction from the point to the cylinder's closest point."""
    d0, d1, d2 = x0 - P[0, 3], x1 - P[1, 3], x2 - P[2, 3]
    z = d0 * P[0, 2] + d1 * P[1, 2] + d2 * P[2, 2]
    r0, r1, r2 = d0 - z * P[0, 2], d1 - z * P[1, 2], d2 - z * P[2, 2]
    radial = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    dr = radial - size[0]
    dz = abs(z) - size[1]
    n0 = n1 = n2 = 0.0
    if dr > 0.0:  # back onto the mantle
        n0, n1, n2 = -dr * r0 / radial, -dr * r1 / radial, -dr * r2 / radial
    if dz > 0.0:  # back onto the disc
        push = -dz if z > 0.0 else dz
        n0, n1, n2 = n0 + push * P[0, 2], n1 + push * P[1, 2], n2 + push * P[2, 2]
    u0, u1, u2 = _unit(n0, n1, n2)
    d = math.sqrt(dr * dr + dz * dz) if dr > 0.0 and dz > 0.0 else max(dr, dz)
    return d, u0, u1, u2


@lean
def _separation_posed(
    ka: int,
    kb: int,
    Ma: FloatArray,
    Mb: FloatArray,
    ba: int,
    bb: int,
    sa: FloatArray,
    sb: FloatArray,
    poses: FloatArray,
    enough: float,
    work: FloatArray,
) -> tuple[float, float, float, float]:
    """A lower bound on the distance [m] of two shapes, ka <= kb (<= 0: they touch or overlap), from their
    placements Ma, Mb on bodies ba, bb, and a unit direction from the first to the second along which
    it is a gap (a kernel of its own: the sphere pairs' path in :func:`_pair_separation` forms no
    placement), ``work`` (:data:`WORK`,) its scratch. A pair with a cylinder second takes first the
    bound its capsule gives (:func:`_capsules`, :func:`_box_segment`), returned where it is at least
    ``enough`` or within GJK's tolerance; the others, where ``enough`` is finite, the separating axes'
    bound, returned where it is at least ``enough``; then GJK, seeded with that bound (it stops once an
    upper bound comes within the tolerance of it), from the capsule's point of the cylinder nearest the
    first shape (else from the second's centre)."""
    A, B = work[0:12].reshape((3, 4)), work[12:24].reshape((3, 4))
    _shape_pose(Ma, ba, poses, A)
    _shape_pose(Mb, bb, poses, B)
    if kb == HALFSPACE:
        return _halfspace(ka, A, sa, B)
    if ka == SPHERE:
        x0, x1, x2 = A[0, 3], A[1, 3], A[2, 3]
        if kb == CAPSULE:
            d, n0, n1, n2 = _segment_point(B, sb[1], x0, x1, x2)
            return d - sa[0] - sb[0], n0, n1, n2
        if kb == BOX:
            d, n0, n1, n2 = _box_point(B, sb, x0, x1, x2)
        else:
            d, n0, n1, n2 = _cylinder_point(B, sb, x0, x1, x2)
        return d - sa[0], n0, n1, n2
    if ka == CAPSULE and kb == CAPSULE:
        d, n0, n1, n2 = _segments(A, sa[1], B, sb[1])
        return d - sa[0] - sb[0], n0, n1, n2
    start = (B[0, 3], B[1, 3], B[2, 3])
    if kb == CYLINDER:  # the cylinder's capsule first (exact side by side), in the axes' place
        held = _capsules(ka, A, sa, B, sb) if ka != BOX else _box_segment(A, sa, B, sb)
        best, start = (held[0], held[1], held[2], held[3]), held[5]
        if held[4] or held[0] >= enough:
            return best
    elif enough < math.inf:
        best = axes_lower_bound(ka, A, sa, kb, B, sb, enough)
        if best[0] >= enough:
            return best
    else:  # the bound to the tolerance: GJK's
        best = (-math.inf, 1.0, 0.0, 0.0)
    return gjk_lower_bound(ka, A, sa, kb, B, sb, work[24:], enough, best, start)


@inlined
def _pair_separation(
    pairs: IntArray,
    kind: IntArray,
    size: FloatArray,
    placement: FloatArray,
    body: IntArray,
    p: int,
    poses: FloatArray,
    enough: float,
    work: FloatArray,
) -> tuple[float, float, float, float]:
    """:func:`pair_separation_to`'s body, inlined into it and into :func:`pair_separation_of` (one call
    each, not two)."""
    i, j = pairs[p, 0], pairs[p, 1]
    flip = kind[i] > kind[j]  # the kernels take the lower kind first
    if flip:
        i, j = j, i
    if kind[j] == SPHERE:  # most pairs of a sphere cover: no placement formed
        a0, a1, a2 = _centre(placement, body, i, poses)
        b0, b1, b2 = _centre(placement, body, j, poses)
        e0, e1, e2 = b0 - a0, b1 - a1, b2 - a2
        n0, n1, n2 = _unit(e0, e1, e2)
        d = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) - size[i, 0] - size[j, 0]
    else:
        d, n0, n1, n2 = _separation_posed(
            kind[i],
            kind[j],
            placement[i],
            placement[j],
            body[i],
            body[j],
            size[i],
            size[j],
            poses,
            enough,
            work,
        )
    sign = -1.0 if flip else 1.0
    return d, sign * n0, sign * n1, sign * n2


@helper
def pair_separation_of(
    pairs: IntArray,
    kind: IntArray,
    size: FloatArray,
    placement: FloatArray,
    body: IntArray,
    p: int,
    poses: FloatArray,
) -> tuple[float, float, float, float]:
    """A lower bound on pair p's distance and a direction it is a gap along, on the arrays it reads
    (``pairs``, ``kind``, ``size``, ``placement`` and ``body`` of the shape set): a call of its own, which
    the advancement makes rarely (inlined in a branch it would cost numba reference counts at every pair).

    Args:
        pairs: the shape set's pairs (Pp, 2).
        kind: its shapes' kinds (S,).
        size: their dimensions (S, 3) [m].
        placement: their placements on their bodies (S, 3, 4) [m].
        body: their bodies (S,) (-1: the world).
        p: the pair's index.
        poses: the bodies' world placements (B, 3, 4) [m].

    Returns:
        (d, n0, n1, n2): the bound d [m], as :func:`pair_distance`'s, and a unit direction n (world, from
        the pair's first shape towards its second) such that the least of n . y over the second's points
        less the most of n . x over the first's is at least d (any unit n when d <= 0).
    """
    return _pair_separation(pairs, kind, size, placement, body, p, poses, math.inf, np.empty(WORK))


@lean
def pair_separation_to(
    pairs: IntArray,
    kind: IntArray,
    size: FloatArray,
    placement: FloatArray,
    body: IntArray,
    p: int,
    poses: FloatArray,
    enough: float,
    work: FloatArray,
) -> tuple[float, float, float, float]:
    """:func:`pair_separation_of` sought only up to ``enough``: a pair of boxes, cylinders or capsules
    first takes its separating axes' bound, and GJK stops at a bound this large (the advancement's pair
    loop asks for a pair's bound only to learn whether it lowers its group's least).

    Args:
        pairs, kind, size, placement, body, p, poses: as :func:`pair_separation_of`'s.
        enough: the bound that suffices [m].
        work: scratch (:data:`WORK`,), overwritten (:attr:`ShapeSet.work`: no allocation a call).

    Returns:
        (d, n0, n1, n2) as :func:`pair_separation_of` gives them, d below its bound only where d >= enough.
    """
    return _pair_separation(pairs, kind, size, placement, body, p, poses, enough, work)


@inlined
def pair_arrays(
    shapes: ShapeSet,
) -> tuple[IntArray, IntArray, FloatArray, FloatArray, IntArray, FloatArray]:
    """The arrays :func:`pair_separation_to` reads (``pairs``, ``kind``, ``size``, ``placement``, ``body``)
    and its scratch (``work``), for a caller to take out of the shape set once, outside any branch (numba
    counts references of the arrays read in one).

    Args:
        shapes: the shape set.

    Returns:
        (pairs, kind, size, placement, body, work), the shape set's arrays of those names.
    """
    return shapes.pairs, shapes.kind, shapes.size, shapes.placement, shapes.body, shapes.work


@inlined
def pair_distance(shapes: ShapeSet, p: int, poses: FloatArray) -> float:
    """A lower bound on the distance [m] between the two shapes of a pair, never above the true distance.

    Args:
        shapes: the shape set.
        p: the pair's index in ``shapes.pairs``.
        poses: the bodies' world placements (B, 3, 4) (:func:`body_placements`).

    Returns:
        The bound [m]: <= 0 when the shapes touch or overlap (then it is minus a bound on the depth, or 0).
    """
    # the arrays, not the shape set, go further: a kernel that takes the whole tuple costs ~80 ns a call;
    # the set's scratch, not an allocation a call
    pairs, kind, size, placement, body, work = pair_arrays(shapes)
    return pair_separation_to(pairs, kind, size, placement, body, p, poses, math.inf, work)[0]


@entry
def world_placements(q: FloatArray, shapes: ShapeSet) -> FloatArray:
    """:func:`body_placements` for Python callers.

    Args:
        q: the configuration (n,) float64 [m, rad].
        shapes: the shape set.

    Returns:
        Each body's world placement (B, 3, 4) [m].
    """
    poses = np.empty((shapes.parent.shape[0], 3, 4))
    body_placements(q, shapes, poses)
    return poses


@entry
def separations(q: FloatArray, shapes: ShapeSet, enough: float) -> FloatArray:
    """:func:`pair_separation_to` for every pair at a configuration.

    Args:
        q: the configuration (n,) float64 [m, rad].
        shapes: the shape set.
        enough: the bound that suffices [m] (inf: :func:`pair_separation_of`'s).

    Returns:
        (Pp, 4): each pair's bound [m] and unit direction (world, from its first shape to its second).
    """
    poses = world_placements(q, shapes)
    out = np.empty((shapes.pairs.shape[0], 4))
    for p in range(shapes.pairs.shape[0]):
        d, n0, n1, n2 = pair_separation_to(
            shapes.pairs,
            shapes.kind,
            shapes.size,
            shapes.placement,
            shapes.body,
            p,
            poses,
            enough,
            shapes.work,
        )
        out[p, 0], out[p, 1], out[p, 2], out[p, 3] = d, n0, n1, n2
    return out


@entry
def distances(q: FloatArray, shapes: ShapeSet) -> FloatArray:
    """The lower bound of :func:`pair_distance` for every pair at a configuration.

    Args:
        q, shapes: as :func:`separations`'s.

    Returns:
        (Pp,) [m], one per pair of ``shapes.pairs``.
    """
    return separations(q, shapes, math.inf)[:, 0].copy()
