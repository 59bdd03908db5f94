"""The numba kernel of :mod:`gbds.analysis.delaunay`: Bowyer-Watson insertion of points into an
enclosing tetrahedron, one step per inlined helper (locate the point, grow its cavity, check that the
cavity is star-shaped, make room, re-triangulate and link, compact the result).

Each point is located by a stochastic visibility walk from the last tetrahedron created; its cavity (the
tetrahedra whose circumsphere holds it) is replaced by one new tetrahedron per boundary face, linked to
each other through an edge hash table. Predicates are plain floating point: whenever round-off could
make an insertion invalid the kernel gives up (:data:`BW_GAVE_UP`) and the caller falls back to Qhull.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, inlined
from gbds._typing import FloatArray

__all__ = ["BW_GAVE_UP", "BW_OK", "Int32Array", "bowyer_watson"]

#: int32 arrays: tetrahedra (M, 4) and their neighbours, as scipy's Delaunay gives them.
Int32Array = NDArray[np.int32]

BW_OK = 0
"""bowyer_watson's status: the triangulation is valid."""
BW_GAVE_UP = 1
"""bowyer_watson's status: it gave up (a cavity not star-shaped, a walk that did not end)."""
_BW_MAX_WALK = 1_000_000  # steps; a stochastic walk in BRIO order takes ~8
# what the walk of _locate found
_LOCATED = 0
_DUPLICATE = 1
_LOST = 2


# -- predicates --------------------------------------------------------------------------------------------


@inlined
def _orient(P: FloatArray, a: int, b: int, c: int, d: int) -> float:
    """6 x the signed volume of (a, b, c, d): > 0 when positively oriented."""
    ax, ay, az = P[a, 0], P[a, 1], P[a, 2]
    ux, uy, uz = P[b, 0] - ax, P[b, 1] - ay, P[b, 2] - az
    vx, vy, vz = P[c, 0] - ax, P[c, 1] - ay, P[c, 2] - az
    wx, wy, wz = P[d, 0] - ax, P[d, 1] - ay, P[d, 2] - az
    return ux * (vy * wz - vz * wy) + uy * (vz * wx - vx * wz) + uz * (vx * wy - vy * wx)


@inlined
def _insphere(P: FloatArray, a: int, b: int, c: int, d: int, e: int) -> float:
    """> 0 when point e is strictly inside the circumsphere of the positively oriented (a, b, c, d)
    (Shewchuk's insphere, sign flipped for this orientation convention)."""
    ex, ey, ez = P[e, 0], P[e, 1], P[e, 2]
    aex, aey, aez = P[a, 0] - ex, P[a, 1] - ey, P[a, 2] - ez
    bex, bey, bez = P[b, 0] - ex, P[b, 1] - ey, P[b, 2] - ez
    cex, cey, cez = P[c, 0] - ex, P[c, 1] - ey, P[c, 2] - ez
    dex, dey, dez = P[d, 0] - ex, P[d, 1] - ey, P[d, 2] - ez
    ab = aex * bey - bex * aey
    bc = bex * cey - cex * bey
    cd = cex * dey - dex * cey
    da = dex * aey - aex * dey
    ac = aex * cey - cex * aey
    bd = bex * dey - dex * bey
    abc = aez * bc - bez * ac + cez * ab
    bcd = bez * cd - cez * bd + dez * bc
    cda = cez * da + dez * ac + aez * cd
    dab = dez * ab + aez * bd + bez * da
    alift = aex * aex + aey * aey + aez * aez
    blift = bex * bex + bey * bey + bez * bez
    clift = cex * cex + cey * cey + cez * cez
    dlift = dex * dex + dey * dey + dez * dez
    return (alift * bcd - blift * cda) + (clift * dab - dlift * abc)


@inlined
def _orient_with(P: FloatArray, V: Int32Array, t: int, k: int, p: int) -> float:
    """_orient of tetrahedron t with its vertex k replaced by point p."""
    a, b, c, d = V[t, 0], V[t, 1], V[t, 2], V[t, 3]
    if k == 0:
        a = p
    elif k == 1:
        b = p
    elif k == 2:
        c = p
    else:
        d = p
    return _orient(P, a, b, c, d)


# -- the steps of one insertion ----------------------------------------------------------------------------


@inlined
def _locate(
    P: FloatArray, V: Int32Array, N: Int32Array, t: int, p: int, seed: np.uint32
) -> tuple[int, int, np.uint32]:
    """Visibility walk from tetrahedron t to the one holding point p, faces tried from a random one
    (xorshift ``seed``) so that it cannot cycle. Returns (t, _LOCATED / _DUPLICATE / _LOST, seed)."""
    located = False
    duplicate = False
    for _ in range(_BW_MAX_WALK):
        # a copy of a vertex makes the orientations below pure round-off: look for one first
        for k in range(4):
            q = V[t, k]
            if P[q, 0] == P[p, 0] and P[q, 1] == P[p, 1] and P[q, 2] == P[p, 2]:
                duplicate = True
        if duplicate:
            break
        seed ^= seed << np.uint32(13)
        seed ^= seed >> np.uint32(17)
        seed ^= seed << np.uint32(5)
        first = int(seed & np.uint32(3))
        moved = False
        for s in range(4):
            k = (first + s) & 3
            if _orient_with(P, V, t, k, p) < 0.0:
                t = N[t, k]
                moved = True
                break
        if not moved:
            located = True
            break
        if t < 0:  # p outside the enclosing tetrahedron
            break
    if duplicate:
        return t, _DUPLICATE, seed
    return t, (_LOCATED if located else _LOST), seed


@inlined
def _cavity(
    P: FloatArray,
    V: Int32Array,
    N: Int32Array,
    mark: Int32Array,
    t: int,
    p: int,
    stamp: int,
    cavity: Int32Array,
    face_t: Int32Array,
    face_k: Int32Array,
) -> tuple[Int32Array, Int32Array, Int32Array, int, int]:
    """The tetrahedra whose circumsphere holds p, grown from t (marked ``stamp`` in ``mark``), and the
    boundary faces of that cavity (tetrahedron ``face_t``, vertex opposite ``face_k``). Returns
    (cavity, face_t, face_k, n_cavity, n_faces): the buffers, grown where they were full."""
    mark[t] = stamp
    cavity[0] = t
    n_cavity = 1
    n_faces = 0
    i = 0
    while i < n_cavity:
        c = cavity[i]
        i += 1
        for k in range(4):
            nb = N[c, k]
            if nb >= 0 and mark[nb] == stamp:
                continue
            if (
                nb >= 0
                and mark[nb] != -stamp
                and _insphere(P, V[nb, 0], V[nb, 1], V[nb, 2], V[nb, 3], p) > 0.0
            ):
                mark[nb] = stamp
                if n_cavity == cavity.shape[0]:
                    cavity = np.concatenate((cavity, np.empty_like(cavity)))
                cavity[n_cavity] = nb
                n_cavity += 1
            else:
                if nb >= 0:
                    mark[nb] = -stamp
                if n_faces == face_t.shape[0]:
                    face_t = np.concatenate((face_t, np.empty_like(face_t)))
                    face_k = np.concatenate((face_k, np.empty_like(face_k)))
                face_t[n_faces] = c
                face_k[n_faces] = k
                n_faces += 1
    return cavity, face_t, face_k, n_cavity, n_faces


@inlined
def _star_shaped(
    P: FloatArray, V: Int32Array, face_t: Int32Array, face_k: Int32Array, n_faces: int, p: int
) -> bool:
    """Whether the cavity is star-shaped from p: every boundary face seen from inside."""
    # a loop, not all(...): numba compiles no generator here, and a NaN orientation must fail
    for f in range(n_faces):  # noqa: SIM110
        if _orient_with(P, V, face_t[f], face_k[f], p) <= 0.0:
            return False
    return True


@inlined
def _grow_mesh(
    V: Int32Array, N: Int32Array, mark: Int32Array, free: Int32Array, cap: int, used: int, n_faces: int
) -> tuple[Int32Array, Int32Array, Int32Array, Int32Array, int]:
    """Room for ``n_faces`` more tetrahedra: (V, N, mark, free, cap), doubled when full."""
    if used + n_faces > cap:
        cap *= 2
        V = np.concatenate((V, np.empty_like(V)))
        N = np.concatenate((N, np.empty_like(N)))
        mark = np.concatenate((mark, np.zeros_like(mark)))
        free = np.concatenate((free, np.empty_like(free)))
    return V, N, mark, free, cap


@inlined
def _grow_table(
    h_size: int,
    n_faces: int,
    h_stamp: Int32Array,
    h_a: Int32Array,
    h_b: Int32Array,
    h_t: Int32Array,
    h_j: Int32Array,
) -> tuple[int, Int32Array, Int32Array, Int32Array, Int32Array, Int32Array]:
    """The edge hash table, at least 8 x ``n_faces`` slots: (h_size, h_stamp, h_a, h_b, h_t, h_j)."""
    if h_size < 8 * n_faces:
        h_size = 2 * h_size
        while h_size < 8 * n_faces:
            h_size *= 2
        h_stamp = np.zeros(h_size, np.int32)
        h_a = np.empty(h_size, np.int32)
        h_b = np.empty(h_size, np.int32)
        h_t = np.empty(h_size, np.int32)
        h_j = np.empty(h_size, np.int32)
    return h_size, h_stamp, h_a, h_b, h_t, h_j


@inlined
def _link(
    V: Int32Array,
    N: Int32Array,
    s: int,
    k: int,
    stamp: int,
    h_size: int,
    h_stamp: Int32Array,
    h_a: Int32Array,
    h_b: Int32Array,
    h_t: Int32Array,
    h_j: Int32Array,
) -> None:
    """Link the new tetrahedron s (p at vertex k) to the other new ones: the face opposite vertex
    j != k holds p and an edge of the cavity boundary, shared by exactly one other new tetrahedron,
    found through the edge -> (tetrahedron, face) hash table."""
    for j in range(4):
        if j == k:
            continue
        x = -1
        y = -1
        for m in range(4):
            if m != j and m != k:
                if x < 0:
                    x = V[s, m]
                else:
                    y = V[s, m]
        if x > y:
            x, y = y, x
        h = ((x * 73856093) ^ (y * 19349663)) & (h_size - 1)
        while True:
            if h_stamp[h] != stamp:
                h_stamp[h] = stamp
                h_a[h] = x
                h_b[h] = y
                h_t[h] = s
                h_j[h] = j
                break
            if h_a[h] == x and h_b[h] == y:
                N[s, j] = h_t[h]
                N[h_t[h], h_j[h]] = s
                break
            h = (h + 1) & (h_size - 1)


@inlined
def _compact(V: Int32Array, N: Int32Array, used: int, n: int) -> tuple[Int32Array, Int32Array]:
    """The live tetrahedra of P[:n] alone (none touching the enclosing vertices), renumbered, with their
    neighbours: (simplices, neighbours)."""
    index = np.full(used, -1, np.int32)
    m = 0
    for t in range(used):
        if V[t, 0] >= 0 and V[t, 0] < n and V[t, 1] < n and V[t, 2] < n and V[t, 3] < n:
            index[t] = m
            m += 1
    simplices = np.empty((m, 4), np.int32)
    neighbours = np.empty((m, 4), np.int32)
    for t in range(used):
        if index[t] >= 0:
            for j in range(4):
                simplices[index[t], j] = V[t, j]
                neighbours[index[t], j] = index[N[t, j]] if N[t, j] >= 0 else -1
    return simplices, neighbours


@entry
def bowyer_watson(P: FloatArray) -> tuple[Int32Array, Int32Array, int]:
    """Delaunay tetrahedralisation by Bowyer-Watson insertion, in plain floating point.

    Args:
        P: the points (n + 4, 3) [m]: P[:n] are inserted in row order into the enclosing positively
            oriented tetrahedron P[n:].

    Returns:
        The positively oriented tetrahedra (M, 4) of P[:n] alone, their neighbours (M, 4) (row j: across
        the face opposite vertex j, -1 on the hull) and the status: :data:`BW_OK`, or
        :data:`BW_GAVE_UP` (empty arrays) when round-off could have made an insertion invalid.
    """
    n = P.shape[0] - 4
    cap = 7 * n + 1024  # a tetrahedralisation of n random points has ~6.7 n tetrahedra
    V = np.empty((cap, 4), np.int32)  # vertices; V[t, 0] = -1 marks a free slot
    N = np.empty((cap, 4), np.int32)  # neighbours
    mark = np.zeros(cap, np.int32)  # p + 1: in the cavity of point p; -(p + 1): tested, outside
    free = np.empty(cap, np.int32)
    n_free = 0
    used = 1
    for j in range(4):
        V[0, j] = n + j
        N[0, j] = -1
    cavity = np.empty(256, np.int32)
    face_t = np.empty(256, np.int32)  # boundary faces of the cavity: tetrahedron and vertex opposite
    face_k = np.empty(256, np.int32)
    created = np.empty(256, np.int32)
    # edge -> (new tetrahedron, face) hash table linking the new tetrahedra to each other
    h_size = 1024
    h_stamp = np.zeros(h_size, np.int32)
    h_a = np.empty(h_size, np.int32)
    h_b = np.empty(h_size, np.int32)
    h_t = np.empty(h_size, np.int32)
    h_j = np.empty(h_size, np.int32)
    seed = np.uint32(2463534242)
    last = 0
    for p in range(n):
        stamp = p + 1
        t, found, seed = _locate(P, V, N, last, p, seed)
        if found == _DUPLICATE:  # like Qhull's coplanar points: not a vertex
            continue
        if found == _LOST:
            return V[:0], N[:0], BW_GAVE_UP
        cavity, face_t, face_k, n_cavity, n_faces = _cavity(
            P, V, N, mark, t, p, stamp, cavity, face_t, face_k
        )
        if not _star_shaped(P, V, face_t, face_k, n_faces, p):
            return V[:0], N[:0], BW_GAVE_UP
        V, N, mark, free, cap = _grow_mesh(V, N, mark, free, cap, used, n_faces)
        if created.shape[0] < n_faces:
            created = np.empty(2 * n_faces, np.int32)
        h_size, h_stamp, h_a, h_b, h_t, h_j = _grow_table(h_size, n_faces, h_stamp, h_a, h_b, h_t, h_j)
        # one new tetrahedron per boundary face: the cavity tetrahedron with p instead of vertex k
        for f in range(n_faces):
            if n_free > 0:
                n_free -= 1
                s = free[n_free]
            else:
                s = used
                used += 1
            created[f] = s
            c, k = face_t[f], face_k[f]
            for j in range(4):
                V[s, j] = V[c, j]
            V[s, k] = p
            nb = N[c, k]
            N[s, k] = nb
            if nb >= 0:
                for j in range(4):
                    if N[nb, j] == c:
                        N[nb, j] = s
            _link(V, N, s, k, stamp, h_size, h_stamp, h_a, h_b, h_t, h_j)
        for i in range(n_cavity):
            V[cavity[i], 0] = -1
            free[n_free] = cavity[i]
            n_free += 1
        last = created[0]
    simplices, neighbours = _compact(V, N, used, n)
    return simplices, neighbours, BW_OK
