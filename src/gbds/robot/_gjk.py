"""GJK on support functions, returning a certified lower bound on the distance of two convex shapes.

The shapes are the kinds of :mod:`gbds.robot._shape_kernels` other than the half-space: a sphere is its
centre and a capsule its segment (their cores), grown by their radius, which is subtracted from the cores'
distance at the end. First, alternating projections: the point of B's core closest to a point of A's and
back, from B's centre; their distance is an upper bound, and the gap of the two cores along the line
between them (each core's extent along a direction in closed form) a lower bound. Most pairs of boxes
and cylinders placed close together meet the tolerance there in a few projections (a face against a
face: two). The others go on from the last pair of points with GJK, which walks the Minkowski difference
D = A - B of the cores towards the origin (Ericson's closest points on a segment, triangle and
tetrahedron); at each step, with v the current closest point and w = argmin over D of x . v, the plane
through w normal to v separates the origin from D by w . v / |v|: that separating-axis bound is a lower
bound on the distance whatever GJK's progress, and the best one seen is returned once it is within a
tolerance of |v| (an upper bound), or when the iterations run out (a bound still, only looser).
"""

from __future__ import annotations

import math

from gbds._numba import inlined, lean
from gbds._typing import FloatArray

__all__ = ["axes_lower_bound", "gjk_lower_bound"]

# the kinds of gbds.robot._shape_kernels (which imports this module)
_SPHERE, _CAPSULE, _BOX, _CYLINDER = 0, 1, 2, 3
#: The search stops when the upper bound exceeds the lower bound by less than this, relative to the
#: shapes' distance (the cores' less the radii) ...
_REL_TOL = 3e-4
#: ... plus this [m].
_ABS_TOL = 1e-7
#: The most alternating projections before GJK takes over.
_PROJECTIONS = 16
#: The most GJK steps (a smooth cylinder converges in 10-30).
_MAX_STEPS = 16
#: A line's or offset's three components; a gap held as :func:`_axis_gap` holds it.
Vec = tuple[float, float, float]
Held = tuple[float, float, float, float, float]
#: The faces of a tetrahedron (0, 1, 2, 3) and each face's opposite vertex.
_FACES = ((0, 1, 2, 3), (0, 2, 3, 1), (0, 3, 1, 2), (1, 3, 2, 0))


@inlined
def _support(
    kind: int, P: FloatArray, size: FloatArray, d0: float, d1: float, d2: float
) -> tuple[float, float, float]:
    """The point of a shape's core farthest along direction d (world) [m]."""
    c0, c1, c2 = P[0, 3], P[1, 3], P[2, 3]
    if kind == _SPHERE:
        return c0, c1, c2
    if kind == _BOX:
        for k in range(3):
            e = size[k] if d0 * P[0, k] + d1 * P[1, k] + d2 * P[2, k] >= 0.0 else -size[k]
            c0 += e * P[0, k]
            c1 += e * P[1, k]
            c2 += e * P[2, k]
        return c0, c1, c2
    along = d0 * P[0, 2] + d1 * P[1, 2] + d2 * P[2, 2]
    h = size[1] if along >= 0.0 else -size[1]
    c0, c1, c2 = c0 + h * P[0, 2], c1 + h * P[1, 2], c2 + h * P[2, 2]
    if kind == _CAPSULE:
        return c0, c1, c2
    return _disc(P, size[0], d0, d1, d2, c0, c1, c2, True)


@inlined
def _disc(
    P: FloatArray, r: float, d0: float, d1: float, d2: float, c0: float, c1: float, c2: float, rim: bool
) -> tuple[float, float, float]:
    """c plus d's part in the plane of P's x and y axes, taken to length r (rim) or shortened to it.

    The part is formed from d's components along the disc's own axes: d minus its axial part would keep an
    axial rounding residue that, normalised when d is nearly axial, moves the point off the rim.
    """
    x = d0 * P[0, 0] + d1 * P[1, 0] + d2 * P[2, 0]
    y = d0 * P[0, 1] + d1 * P[1, 1] + d2 * P[2, 1]
    norm = math.sqrt(x * x + y * y)
    if norm > r or (rim and norm > 0.0):
        x, y = r * x / norm, r * y / norm
    return c0 + x * P[0, 0] + y * P[0, 1], c1 + x * P[1, 0] + y * P[1, 1], c2 + x * P[2, 0] + y * P[2, 1]


@inlined
def _extent(kind: int, P: FloatArray, size: FloatArray, n0: float, n1: float, n2: float) -> float:
    """The most of n . (x - c) over a shape's core, c its placement's origin (n any length, in the world)
    [m]: :func:`_frame_extent` of n's components along the shape's own axes (a cylinder's disc part from
    them: sqrt(|n|^2 - z^2) loses the digits where n is nearly axial)."""
    x = n0 * P[0, 0] + n1 * P[1, 0] + n2 * P[2, 0]
    y = n0 * P[0, 1] + n1 * P[1, 1] + n2 * P[2, 1]
    z = n0 * P[0, 2] + n1 * P[1, 2] + n2 * P[2, 2]
    return _frame_extent(kind, size, x, y, z)


@inlined
def _project(
    kind: int, P: FloatArray, size: FloatArray, x0: float, x1: float, x2: float
) -> tuple[float, float, float]:
    """The point of a shape's core closest to x (world) [m]."""
    c0, c1, c2 = P[0, 3], P[1, 3], P[2, 3]
    d0, d1, d2 = x0 - c0, x1 - c1, x2 - c2
    if kind == _BOX:
        for k in range(3):
            t = min(size[k], max(-size[k], d0 * P[0, k] + d1 * P[1, k] + d2 * P[2, k]))
            c0, c1, c2 = c0 + t * P[0, k], c1 + t * P[1, k], c2 + t * P[2, k]
    elif kind != _SPHERE:
        t = min(size[1], max(-size[1], d0 * P[0, 2] + d1 * P[1, 2] + d2 * P[2, 2]))
        c0, c1, c2 = c0 + t * P[0, 2], c1 + t * P[1, 2], c2 + t * P[2, 2]
        if kind != _CAPSULE:  # the disc: the radial part, shortened to the radius
            c0, c1, c2 = _disc(P, size[0], d0, d1, d2, c0, c1, c2, False)
    return c0, c1, c2


@inlined
def _gap(
    ka: int,
    A: FloatArray,
    sa: FloatArray,
    kb: int,
    B: FloatArray,
    sb: FloatArray,
    n0: float,
    n1: float,
    n2: float,
) -> tuple[float, float, float, float]:
    """The gap of two cores along the line of n [m] (the least of m . y over B's core less the most of m . x
    over A's, m = +-n / |n| whichever is larger) and m: a lower bound on the cores' distance whatever n."""
    norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    along = n0 * (B[0, 3] - A[0, 3]) + n1 * (B[1, 3] - A[1, 3]) + n2 * (B[2, 3] - A[2, 3])
    sign = 1.0 if along >= 0.0 else -1.0
    gap = (abs(along) - _extent(ka, A, sa, n0, n1, n2) - _extent(kb, B, sb, n0, n1, n2)) / norm
    return gap, sign * n0 / norm, sign * n1 / norm, sign * n2 / norm


@inlined
def _dot(W: FloatArray, i: int, x0: float, x1: float, x2: float) -> float:
    return W[i, 0] * x0 + W[i, 1] * x1 + W[i, 2] * x2


@inlined
def _on_edge(W: FloatArray, a: int, b: int, t: float, v: FloatArray, idx: FloatArray) -> int:
    """v = W[a] + t (W[b] - W[a]), held by vertices a and b; returns 2 (one vertex: t 0, 1 apart)."""
    for k in range(3):
        v[k] = W[a, k] + t * (W[b, k] - W[a, k])
    idx[0], idx[1] = a, b
    return 2


@inlined
def _row(dst: FloatArray, i: int, src: FloatArray, j: int) -> None:
    """dst[i] = src[j], element by element: a row assignment may copy its source through a temporary
    array, which the advancement's kernels, compiled without numba's runtime, cannot allocate."""
    for f in range(dst.shape[1]):
        dst[i, f] = src[j, f]


@inlined
def _at_vertex(W: FloatArray, a: int, v: FloatArray, idx: FloatArray) -> int:
    """v = W[a], held by vertex a alone; returns 1."""
    v[0], v[1], v[2] = W[a, 0], W[a, 1], W[a, 2]
    idx[0] = a
    return 1


@lean
def _triangle(W: FloatArray, a: int, b: int, c: int, v: FloatArray, idx: FloatArray) -> int:
    """The point of triangle (W[a], W[b], W[c]) closest to the origin, into v; the vertices it needs
    (Ericson's Voronoi regions), into idx; returns their count."""
    ab0, ab1, ab2 = W[b, 0] - W[a, 0], W[b, 1] - W[a, 1], W[b, 2] - W[a, 2]
    ac0, ac1, ac2 = W[c, 0] - W[a, 0], W[c, 1] - W[a, 1], W[c, 2] - W[a, 2]
    d1, d2 = -_dot(W, a, ab0, ab1, ab2), -_dot(W, a, ac0, ac1, ac2)
    if d1 <= 0.0 and d2 <= 0.0:
        return _at_vertex(W, a, v, idx)
    d3, d4 = -_dot(W, b, ab0, ab1, ab2), -_dot(W, b, ac0, ac1, ac2)
    if d3 >= 0.0 and d4 <= d3:
        return _at_vertex(W, b, v, idx)
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        return _on_edge(W, a, b, d1 / (d1 - d3), v, idx)
    d5, d6 = -_dot(W, c, ab0, ab1, ab2), -_dot(W, c, ac0, ac1, ac2)
    if d6 >= 0.0 and d5 <= d6:
        return _at_vertex(W, c, v, idx)
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        return _on_edge(W, a, c, d2 / (d2 - d6), v, idx)
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
        return _on_edge(W, b, c, (d4 - d3) / ((d4 - d3) + (d5 - d6)), v, idx)
    denom = 1.0 / (va + vb + vc)
    s, t = vb * denom, vc * denom
    v[0], v[1], v[2] = W[a, 0] + s * ab0 + t * ac0, W[a, 1] + s * ab1 + t * ac1, W[a, 2] + s * ab2 + t * ac2
    idx[0], idx[1], idx[2] = a, b, c
    return 3


@lean
def _tetrahedron(W: FloatArray, v: FloatArray, idx: FloatArray, tv: FloatArray, tidx: FloatArray) -> int:
    """The point of tetrahedron W closest to the origin, into v, its vertices into idx; returns their
    count, 4 when the origin is inside (then v is unset)."""
    best = math.inf
    count = 4
    for a, b, c, d in _FACES:
        ab0, ab1, ab2 = W[b, 0] - W[a, 0], W[b, 1] - W[a, 1], W[b, 2] - W[a, 2]
        ac0, ac1, ac2 = W[c, 0] - W[a, 0], W[c, 1] - W[a, 1], W[c, 2] - W[a, 2]
        n0, n1, n2 = ab1 * ac2 - ab2 * ac1, ab2 * ac0 - ab0 * ac2, ab0 * ac1 - ab1 * ac0
        origin_side = -_dot(W, a, n0, n1, n2)
        far_side = _dot(W, d, n0, n1, n2) - _dot(W, a, n0, n1, n2)
        if origin_side * far_side > 0.0:  # the origin is on the inner side of this face
            continue
        k = _triangle(W, a, b, c, tv, tidx)
        dist = tv[0] * tv[0] + tv[1] * tv[1] + tv[2] * tv[2]
        if dist < best:
            best = dist
            v[0], v[1], v[2] = tv[0], tv[1], tv[2]
            for e in range(k):
                idx[e] = tidx[e]
            count = k
    return count


@lean
def _closest(
    W: FloatArray, n: int, v: FloatArray, scratch: FloatArray, idx: FloatArray, tidx: FloatArray
) -> int:
    """Reduce simplex W[:n] to the vertices that hold its point closest to the origin (into v); returns
    their count (4: the origin is inside the tetrahedron)."""
    if n == 1:
        v[0], v[1], v[2] = W[0, 0], W[0, 1], W[0, 2]
        return 1
    if n == 2:
        ab0, ab1, ab2 = W[1, 0] - W[0, 0], W[1, 1] - W[0, 1], W[1, 2] - W[0, 2]
        ll = ab0 * ab0 + ab1 * ab1 + ab2 * ab2
        t = -_dot(W, 0, ab0, ab1, ab2) / ll if ll > 0.0 else 0.0
        if t <= 0.0:
            v[0], v[1], v[2] = W[0, 0], W[0, 1], W[0, 2]
            return 1
        if t >= 1.0:
            _row(W, 0, W, 1)
            v[0], v[1], v[2] = W[0, 0], W[0, 1], W[0, 2]
            return 1
        v[0], v[1], v[2] = W[0, 0] + t * ab0, W[0, 1] + t * ab1, W[0, 2] + t * ab2
        return 2
    if n == 3:
        k = _triangle(W, 0, 1, 2, v, idx)
    else:
        k = _tetrahedron(W, v, idx, scratch[0], tidx)
        if k == 4:
            return 4
    for m in range(k):
        _row(scratch, 1 + m, W, int(idx[m]))
    for m in range(k):
        _row(W, m, scratch, 1 + m)
    return k


@inlined
def _frame_extent(kind: int, size: FloatArray, x: float, y: float, z: float) -> float:
    """The most of n . (p - c) over a shape's core from n's components (x, y, z) along the shape's own
    axes (n any length) [m]."""
    if kind == _BOX:
        return size[0] * abs(x) + size[1] * abs(y) + size[2] * abs(z)
    e = size[1] * abs(z) if kind != _SPHERE else 0.0
    if kind == _CYLINDER:
        e += size[0] * math.sqrt(x * x + y * y)
    return e


@inlined
def _axis_gap(ka: int, sa: FloatArray, kb: int, sb: FloatArray, a: Vec, b: Vec, t: Vec, best: Held) -> Held:
    """The larger of ``best`` and the cores' gap along a line n, given by its components along the first
    shape's axes (a) and the second's (b), t the centres' offset along the first's. A gap is held as
    (g |n|, |n|^2, n signed towards the second): compared without a square root, one taken at the end.
    Lines shorter than 1e-6 are passed over (parallel axes' cross product is no line)."""
    norm2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
    if norm2 <= 1e-12:
        return best
    along = a[0] * t[0] + a[1] * t[1] + a[2] * t[2]
    scaled = abs(along) - _frame_extent(ka, sa, a[0], a[1], a[2]) - _frame_extent(kb, sb, b[0], b[1], b[2])
    held, held2 = best[0], best[1]
    if scaled > 0.0:
        larger = held <= 0.0 or scaled * scaled * held2 > held * held * norm2
    else:
        larger = held <= 0.0 and scaled * scaled * held2 < held * held * norm2
    if larger:
        sign = 1.0 if along >= 0.0 else -1.0
        return scaled, norm2, sign * a[0], sign * a[1], sign * a[2]
    return best


@inlined
def _enough(best: Held, at_least: float) -> bool:
    """Whether a held gap (as :func:`_axis_gap` holds it) is at least ``at_least`` > 0 [m]."""
    return best[0] > 0.0 and best[0] * best[0] >= at_least * at_least * best[1]


@inlined
def _cross(x: Vec, y: Vec) -> Vec:
    """x cross y."""
    return x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]


@inlined
def _unit_axis(k: int) -> Vec:
    """The k-th axis of a shape's own frame, in that frame."""
    return 1.0 if k == 0 else 0.0, 1.0 if k == 1 else 0.0, 1.0 if k == 2 else 0.0


@lean
def axes_lower_bound(
    ka: int, A: FloatArray, sa: FloatArray, kb: int, B: FloatArray, sb: FloatArray, enough: float
) -> tuple[float, float, float, float]:
    """A separating-axis bound on the distance of two placed shapes (not half-spaces): the largest gap of
    their cores along the line between their centres, each shape's face normals (a box) or axis (a
    cylinder, a capsule), and the cross products of the first's with the second's, less the radii (a
    sphere's, a capsule's), taken in that order and returned at the first at least ``enough``. The gap
    along any line is a lower bound on the distance; every line's components along both shapes' axes
    come from the nine products of their axes (the boxes' classic separating-axis test), a fraction of
    :func:`gjk_lower_bound`'s cost.

    Args:
        ka, A, sa, kb, B, sb: as :func:`gjk_lower_bound`'s.
        enough: a bound at least this [m] is returned as soon as it is found (> 0 to take effect).

    Returns:
        (d, n0, n1, n2): the bound d [m] (<= 0 where no axis separates them) and the unit direction n
        (world, from the first shape towards the second) it is a gap along.
    """
    radii = (sa[0] if ka <= _CAPSULE else 0.0) + (sb[0] if kb <= _CAPSULE else 0.0)
    at_least = max(enough + radii, 0.0) if enough > -math.inf else 0.0
    e0, e1, e2 = B[0, 3] - A[0, 3], B[1, 3] - A[1, 3], B[2, 3] - A[2, 3]
    R = (  # R[k][l]: A's axis k . B's axis l
        (
            A[0, 0] * B[0, 0] + A[1, 0] * B[1, 0] + A[2, 0] * B[2, 0],
            A[0, 0] * B[0, 1] + A[1, 0] * B[1, 1] + A[2, 0] * B[2, 1],
            A[0, 0] * B[0, 2] + A[1, 0] * B[1, 2] + A[2, 0] * B[2, 2],
        ),
        (
            A[0, 1] * B[0, 0] + A[1, 1] * B[1, 0] + A[2, 1] * B[2, 0],
            A[0, 1] * B[0, 1] + A[1, 1] * B[1, 1] + A[2, 1] * B[2, 1],
            A[0, 1] * B[0, 2] + A[1, 1] * B[1, 2] + A[2, 1] * B[2, 2],
        ),
        (
            A[0, 2] * B[0, 0] + A[1, 2] * B[1, 0] + A[2, 2] * B[2, 0],
            A[0, 2] * B[0, 1] + A[1, 2] * B[1, 1] + A[2, 2] * B[2, 1],
            A[0, 2] * B[0, 2] + A[1, 2] * B[1, 2] + A[2, 2] * B[2, 2],
        ),
    )
    t = (  # the centres' offset along A's axes, and along B's
        A[0, 0] * e0 + A[1, 0] * e1 + A[2, 0] * e2,
        A[0, 1] * e0 + A[1, 1] * e1 + A[2, 1] * e2,
        A[0, 2] * e0 + A[1, 2] * e1 + A[2, 2] * e2,
    )
    u = (
        B[0, 0] * e0 + B[1, 0] * e1 + B[2, 0] * e2,
        B[0, 1] * e0 + B[1, 1] * e1 + B[2, 1] * e2,
        B[0, 2] * e0 + B[1, 2] * e1 + B[2, 2] * e2,
    )
    best = _axis_gap(ka, sa, kb, sb, t, u, t, (-math.inf, 1.0, 1.0, 0.0, 0.0))
    first = 0 if ka == _BOX else 2  # a cylinder's or capsule's one axis is its z
    second = 0 if kb == _BOX else 2
    for k in range(first, 3):
        if not _enough(best, at_least):
            best = _axis_gap(ka, sa, kb, sb, _unit_axis(k), R[k], t, best)
    for m in range(second, 3):
        if not _enough(best, at_least):
            best = _axis_gap(ka, sa, kb, sb, (R[0][m], R[1][m], R[2][m]), _unit_axis(m), t, best)
    for k in range(first, 3):
        for m in range(second, 3):
            if not _enough(best, at_least):
                a = _cross(_unit_axis(k), (R[0][m], R[1][m], R[2][m]))
                best = _axis_gap(ka, sa, kb, sb, a, _cross(R[k], _unit_axis(m)), t, best)
    scaled, norm2, a0, a1, a2 = best
    norm = math.sqrt(norm2)
    a0, a1, a2 = a0 / norm, a1 / norm, a2 / norm
    n0 = a0 * A[0, 0] + a1 * A[0, 1] + a2 * A[0, 2]
    n1 = a0 * A[1, 0] + a1 * A[1, 1] + a2 * A[1, 2]
    n2 = a0 * A[2, 0] + a1 * A[2, 1] + a2 * A[2, 2]
    return scaled / norm - radii, n0, n1, n2


@inlined
def _settled(upper: float, lower: float, radii: float, enough: float) -> bool:
    """Whether a search for the cores' distance may stop: its upper and lower bounds on it [m] within the
    tolerance, relative to the shapes' distance (the cores' less ``radii``), or the shapes' lower bound at
    least ``enough``."""
    return upper - lower <= _REL_TOL * max(upper - radii, 0.0) + _ABS_TOL or lower - radii >= enough


@lean
def gjk_lower_bound(
    ka: int,
    A: FloatArray,
    sa: FloatArray,
    kb: int,
    B: FloatArray,
    sb: FloatArray,
    work: FloatArray,
    enough: float,
    seed: tuple[float, float, float, float],
    start: Vec,
) -> tuple[float, float, float, float]:
    """A lower bound on the distance between two placed shapes (not half-spaces), never above it, and the
    direction it is a gap along.

    Args:
        ka: the first shape's kind (sphere, capsule, box or cylinder).
        A: its world placement (3, 4) [m].
        sa: its size (3,) [m].
        kb: the second shape's kind.
        B: its world placement (3, 4) [m].
        sb: its size (3,) [m].
        work: scratch space (>= 36,), overwritten (one allocation for the caller's whole pair).
        enough: a bound at least this [m] is returned as soon as it is found (the caller needs no
            more: a pair that cannot lower its group's least); inf: to the tolerance.
        seed: a lower bound found before, (d, n0, n1, n2) as returned here (-inf: none): the search
            starts from it, and stops where an upper bound comes within the tolerance of it (the
            separating axes' bound is often the distance, the projections' points soon near it).
        start: a point of the second shape's core where the alternating projections start (world) [m]
            (its centre, or a point near the first: fewer projections).

    Returns:
        (d, n0, n1, n2): the bound d [m] (<= 0 when the shapes touch or overlap) and a unit direction n
        (world, from the first shape towards the second) along which the second's points lie at least d
        beyond the first's (the best separating plane found).
    """
    radii = (sa[0] if ka <= _CAPSULE else 0.0) + (sb[0] if kb <= _CAPSULE else 0.0)
    lower, n0, n1, n2 = seed[0] + radii, seed[1], seed[2], seed[3]  # the cores' gap
    a0, a1, a2 = A[0, 3], A[1, 3], A[2, 3]
    b0, b1, b2 = start
    for _ in range(_PROJECTIONS):
        a0, a1, a2 = _project(ka, A, sa, b0, b1, b2)
        b0, b1, b2 = _project(kb, B, sb, a0, a1, a2)
        e0, e1, e2 = b0 - a0, b1 - a1, b2 - a2
        upper = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        if upper == 0.0:  # a point of A's core in B's: they overlap
            return (min(lower, 0.0) if lower > -math.inf else 0.0) - radii, n0, n1, n2
        gap, m0, m1, m2 = _gap(ka, A, sa, kb, B, sb, e0, e1, e2)
        if gap > lower:
            lower, n0, n1, n2 = gap, m0, m1, m2
        if _settled(upper, lower, radii, enough):
            return lower - radii, n0, n1, n2
    W = work[0:12].reshape((4, 3))
    scratch = work[12:27].reshape((5, 3))
    v, idx, tidx = work[27:30], work[30:33], work[33:36]  # simplex indices held as floats: one buffer
    v[0], v[1], v[2] = a0 - b0, a1 - b1, a2 - b2  # a point of D: GJK goes on from the projections
    n = 0
    for _ in range(_MAX_STEPS):
        a0, a1, a2 = _support(ka, A, sa, -v[0], -v[1], -v[2])
        b0, b1, b2 = _support(kb, B, sb, v[0], v[1], v[2])
        w0, w1, w2 = a0 - b0, a1 - b1, a2 - b2
        norm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        gap = (w0 * v[0] + w1 * v[1] + w2 * v[2]) / norm  # A's least along v less B's most
        if gap > lower:
            lower, n0, n1, n2 = gap, -v[0] / norm, -v[1] / norm, -v[2] / norm  # from A towards B
        if _settled(norm, lower, radii, enough):
            break
        repeated = False
        for m in range(n):  # no progress left: the bound stands
            repeated |= W[m, 0] == w0 and W[m, 1] == w1 and W[m, 2] == w2
        if repeated:
            break
        W[n, 0], W[n, 1], W[n, 2] = w0, w1, w2
        n = _closest(W, n + 1, v, scratch, idx, tidx)
        if n == 4 or v[0] * v[0] + v[1] * v[1] + v[2] * v[2] < 1e-30:  # the origin is in D: overlap
            lower = min(lower, 0.0)
            break
    return lower - radii, n0, n1, n2
