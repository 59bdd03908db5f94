"""The arrays of conservative advancement (:mod:`gbds.robot._advance_kernels`): the pairs grouped by the
two bodies they join, each group side's bounding sphere and chain of joints with their levers, the pairs'
shapes as flat arrays, and the kernels' scratch."""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from gbds._typing import FloatArray, IntArray
from gbds.robot._shape_kernels import BOX, HALFSPACE, JOINT_PRISMATIC, SPHERE, ShapeSet

__all__ = ["Advance", "advance_arrays", "groups", "levers"]


class Advance(NamedTuple):
    """What the advancement reads, and its scratch arrays (numba takes it as it is).

    A group is the pairs of shapes between two bodies (or a body and a part of the world: a fixed link,
    an obstacle, the floor); each side of a group has a bounding sphere fixed on its body, which holds
    every shape of the side.

    Attributes:
        shapes: the shapes and the pairs to check.
        group_pairs: the pairs' indices, group after group (Pp,) int64.
        group_start: where each group's pairs begin in ``group_pairs`` (G + 1,) int64.
        member: the two shapes of each pair, in ``group_pairs``' order (Pp, 2) int64.
        member_body: their bodies (Pp, 2) int64 (-1: the world).
        member_origin: their placements' origins in their bodies' frames (Pp, 2, 3) [m].
        member_bound: their bounding radii about those origins (Pp, 2) [m] (inf: a half-space).
        member_spheres: 1 where both are spheres (their bounding spheres are the shapes) (Pp,) int64.
        member_first: 1 where the first is a sphere (against a world box: its distance is exact) (Pp,) int64.
        member_rho: how far a shape's support point along a fixed direction can move as its body turns,
            per unit turn: its bounding radius, 0 for a sphere (its support point turns with its centre)
            and for a world shape (it does not turn) (Pp, 2) [m].
        side_body: each group side's body (G, 2) int64 (-1: the world).
        side_centre: its bounding sphere's centre in its body's frame (the world's) (G, 2, 3) [m].
        side_radius: its radius (G, 2) [m] (0 for a half-space).
        side_world: where a group's second side is a world shape taken as itself: 1 a half-space (the
            floor), 2 a box (a table); else 0 (G,) int64.
        side_frame: that shape's placement in the world (G, 3, 4) (a half-space's normal: its z axis).
        side_size: a box's half extents (G, 3) [m].
        side_reach: how far each side's sphere reaches from its body's origin (G, 2) [m].
        body_joint: for each body (the last row the world's), the configuration index of each moving joint
            from the body up to the root (B + 1, D) int64, -1 after the last.
        body_alpha, body_beta: each such joint's lever for a sphere on the body reaching R from its origin
            is alpha R + beta (B + 1, D) [1, m] (a revolute joint: its axis's norm, and that times the
            chain's joint-to-joint offsets from the body up to it; a prismatic one: 0 and its axis's norm).
        cut: for each group and side, how many entries of the side's chain lie below the two bodies'
            common ancestor (G, 2) int64.
        ancestor: each group's two bodies' common ancestor (G,) int64 (-1: the world).
        stop: the stop clearance (1,) [m].
        poses: scratch: the bodies' placements (B + 1, 3, 4), the last the world's: the identity, so
            that body -1 reads it.
        twists: scratch: each body's twist at the placed posture per unit of s along the segment, in the
            world: the velocity of the point at the world's origin and the turn rate (B + 1, 6), the last
            the world's (zero), so that body -1 reads it.
        pair_bound: scratch: each pair's bound at its group's last evaluation, in ``group_pairs``' order
            (Pp,) [m].
        pair_own: scratch: 1 where that bound is the shapes' own, 0 where it is their bounding spheres'
            (Pp,) int64.
        pair_normal: scratch: where it is the shapes' own, the unit direction from the first shape to the
            second that it is a gap along (Pp, 3).
        every: each group's index (G,) int64.
        todo: scratch: the groups a check evaluates (G,) int64.
        near: scratch: whether each group's bounding spheres were within
            :data:`~gbds.robot._advance_kernels.SPHERE_TRUST` at its last evaluation (its pairs' bounds
            then computed) (G,) int64.
        rate: scratch: each group's closing bound per unit of s (G,) [m].
        accel: scratch: each group's bound on the change of its twist bound per unit of s (G,) [m].
        expiry: scratch: where each group's certificate ends (G,).
        halfway: scratch: its middle (inf where it ends past the segment's end) (G,).
        floor: scratch: the clearance each group may not go below at its next check (G,) [m].
        memo_q: the posture last evaluated whole (n,) [m, rad].
        memo_d: its groups' clearances (G,) [m].
        memo_valid: (1,) int64: 1 when memo_q and memo_d hold.
        step: scratch: the segment's q_to - q_from (n,).
        plus: scratch: the loop's q+ (n,).
        prefix: scratch: along each body's chain (the world's last), the prefix sums of the segment's
            lever terms from which a side's rate and change bound follow in O(1): for e entries,
            sum |dq| alpha, sum |dq| beta, and the change bound's alpha and beta parts (B + 1, D + 1, 4).
        memo_poses: the bodies' placements at ``memo_q`` (B + 1, 3, 4).
        point: scratch: the posture of a check (n,).
        group_held: the shapes of each group's pairs, each once, group after group (H,) int64.
        held_start: where each group's shapes begin in ``group_held`` (G + 1,) int64.
        centres: scratch: the shapes' placement origins in the world, each written where its group's pairs
            are bounded (S, 3) [m].
        start_memo: scratch: the start's memo of the groups a resting segment's first check evaluates, kept
            before it (such a segment mostly stops there and ends at its start, whose memo it restores: its
            float32 re-check then needs no evaluation): their count, then group by group its index,
            ``memo_d``, ``near`` and, when near, its pairs' ``pair_bound``, ``pair_own`` and ``pair_normal``
            (at most 1 + 3 G + 5 Pp); one array, since each array of the tuple adds seven values or more to
            every call that takes it.
    """

    shapes: ShapeSet
    group_pairs: IntArray
    group_start: IntArray
    member: IntArray
    member_body: IntArray
    member_origin: FloatArray
    member_bound: FloatArray
    member_spheres: IntArray
    member_first: IntArray
    member_rho: FloatArray
    side_body: IntArray
    side_centre: FloatArray
    side_radius: FloatArray
    side_world: IntArray
    side_frame: FloatArray
    side_size: FloatArray
    side_reach: FloatArray
    body_joint: IntArray
    body_alpha: FloatArray
    body_beta: FloatArray
    cut: IntArray
    ancestor: IntArray
    stop: FloatArray
    poses: FloatArray
    twists: FloatArray
    pair_bound: FloatArray
    pair_own: IntArray
    pair_normal: FloatArray
    every: IntArray
    todo: IntArray
    near: IntArray
    rate: FloatArray
    accel: FloatArray
    expiry: FloatArray
    halfway: FloatArray
    floor: FloatArray
    memo_q: FloatArray
    memo_d: FloatArray
    memo_valid: IntArray
    step: FloatArray
    plus: FloatArray
    prefix: FloatArray
    memo_poses: FloatArray
    point: FloatArray
    group_held: IntArray
    held_start: IntArray
    centres: FloatArray
    start_memo: FloatArray


def groups(
    shapes: ShapeSet, parts: IntArray
) -> tuple[IntArray, IntArray, IntArray, FloatArray, FloatArray, IntArray, FloatArray, FloatArray]:
    """The pairs grouped by the two bodies they join, and each group side's bounding sphere.

    Args:
        shapes: the shape set.
        parts: each shape's part (S,) int64: the world's shapes of one part (a fixed link, an obstacle)
            are one group side; a part's single box or half-space is taken as itself.

    Returns:
        (group_pairs (Pp,), group_start (G + 1,), side_body (G, 2), side_centre (G, 2, 3) [m],
        side_radius (G, 2) [m], side_world (G,), side_frame (G, 3, 4), side_size (G, 3)), as
        :class:`Advance` names them.
    """
    keys: dict[tuple[int, int], list[int]] = {}
    for p, (a, b) in enumerate(shapes.pairs):
        # the world's shapes by part: a fixed link's lie together, the scene's obstacles apart
        side = [int(shapes.body[s]) if shapes.body[s] >= 0 else -2 - int(parts[s]) for s in (a, b)]
        keys.setdefault((side[0], side[1]), []).append(p)
    order = list(keys.values())
    G = len(order)
    side_body = np.full((G, 2), -1, dtype=np.int64)
    side_centre, side_radius = np.zeros((G, 2, 3)), np.zeros((G, 2))
    side_world = np.zeros(G, dtype=np.int64)
    side_frame, side_size = np.zeros((G, 3, 4)), np.zeros((G, 3))
    for g, members in enumerate(order):
        for k in range(2):
            held = sorted({int(shapes.pairs[p, k]) for p in members})
            s = held[0]
            one = k == 1 and len(held) == 1 and shapes.body[s] < 0
            if one and shapes.kind[s] in (HALFSPACE, BOX):  # a world box or half-space: itself
                side_body[g, k] = -1
                side_centre[g, k] = shapes.placement[s][:, 3]
                side_world[g] = 1 if shapes.kind[s] == HALFSPACE else 2
                side_frame[g], side_size[g] = shapes.placement[s], shapes.size[s]
                continue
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
    return group_pairs, group_start, side_body, side_centre, side_radius, side_world, side_frame, side_size


def levers(
    shapes: ShapeSet, side_body: IntArray, travel: FloatArray
) -> tuple[IntArray, FloatArray, FloatArray, IntArray, IntArray]:
    """The posture-independent closing bounds of every group (see the module), per body: a side's lever
    for joint j is alpha_j R + beta_j, linear in its sphere's reach R from its body's origin.

    Args:
        shapes: the shape set (its bodies' kinematics).
        side_body: each group side's body (G, 2) (-1: the world).
        travel: each configuration index's largest |q| (n,) [m] for a prismatic joint (its limits),
            else 0: a prismatic joint between a revolute one and a shape lengthens the lever.

    Returns:
        (body_joint (B + 1, D), body_alpha (B + 1, D), body_beta (B + 1, D) [m], cut (G, 2),
        ancestor (G,)), as :class:`Advance` names them.
    """
    B = len(shapes.parent)
    chains: list[list[tuple[int, float, float]]] = []
    paths: list[list[int]] = []
    for b0 in range(B):
        chain, path, b, offset = [], [], b0, 0.0
        while b >= 0:
            axis = float(np.linalg.norm(shapes.joint_axis[b]))
            j = int(shapes.joint_q[b])
            prismatic = shapes.joint_kind[b] == JOINT_PRISMATIC
            if j >= 0:
                chain.append((j, 0.0, axis) if prismatic else (j, axis, axis * offset))
                path.append(b)
            offset += float(np.linalg.norm(shapes.joint_placement[b][:, 3]))
            offset += travel[j] * axis if j >= 0 and prismatic else 0.0
            b = int(shapes.parent[b])
        chains.append(chain)
        paths.append(path)
    depth = max([len(c) for c in chains] + [1])
    body_joint = np.full((B + 1, depth), -1, dtype=np.int64)  # the last row the world's: no joints
    body_alpha, body_beta = np.zeros((B + 1, depth)), np.zeros((B + 1, depth))
    for row, chain in enumerate(chains):
        for k, (j, alpha, beta) in enumerate(chain):
            body_joint[row, k], body_alpha[row, k], body_beta[row, k] = j, alpha, beta
    cut = np.zeros(side_body.shape, dtype=np.int64)
    ancestor = np.full(len(side_body), -1, dtype=np.int64)
    for g in range(len(side_body)):
        above = [_ancestors(shapes, int(b)) for b in side_body[g]]
        ancestor[g] = next((c for c in above[0] if c in above[1]), -1)
        for k in range(2):
            # the moving bodies below the common ancestor: the chain's first entries
            path = paths[side_body[g, k]] if side_body[g, k] >= 0 else []
            cut[g, k] = path.index(ancestor[g]) if ancestor[g] in path else len(path)
    return body_joint, body_alpha, body_beta, cut, ancestor


def _ancestors(shapes: ShapeSet, b: int) -> list[int]:
    """A body and its ancestors, from it up to the root (empty for the world)."""
    out = []
    while b >= 0:
        out.append(b)
        b = int(shapes.parent[b])
    return out


def advance_arrays(
    shapes: ShapeSet, travel: FloatArray, stop: float, parts: IntArray | None = None
) -> Advance:
    """The advancement's arrays for a shape set.

    Args:
        shapes: the shape set.
        travel: each configuration index's largest |q| for a prismatic joint, else 0 (n,) [m].
        stop: the stop clearance [m], > 0.
        parts: each shape's part (S,) int64, as :func:`groups` takes it (None: each world shape a part of
            its own).

    Returns:
        The arrays, scratch included (one user at a time).
    """
    parts = np.arange(len(shapes.body), dtype=np.int64) if parts is None else parts
    group_pairs, group_start, side_body, side_centre, side_radius, world, frame, size = groups(shapes, parts)
    reach = np.linalg.norm(side_centre, axis=2) + side_radius
    body_joint, body_alpha, body_beta, cut, ancestor = levers(shapes, side_body, travel)
    n, G = len(travel), len(side_body)
    # the members' and the chains' arrays flat: in numba each access to a field of the nested shape set
    # counts a reference to every one of its arrays
    member = shapes.pairs[group_pairs]
    held = [np.unique(member[a:b]) for a, b in itertools.pairwise(group_start)]
    return Advance(
        shapes=shapes,
        group_pairs=group_pairs,
        group_start=group_start,
        member=member,
        member_body=shapes.body[member],
        member_origin=np.ascontiguousarray(shapes.placement[member][..., 3]),
        member_bound=shapes.bound[member],
        member_spheres=((shapes.kind[member] == SPHERE).all(axis=1)).astype(np.int64),
        member_first=(shapes.kind[member[:, 0]] == SPHERE).astype(np.int64),
        member_rho=np.where(
            (shapes.kind[member] == SPHERE) | (shapes.body[member] < 0), 0.0, shapes.bound[member]
        ),
        side_body=side_body,
        side_centre=side_centre,
        side_radius=side_radius,
        side_world=world,
        side_frame=frame,
        side_size=size,
        side_reach=reach,
        body_joint=body_joint,
        body_alpha=body_alpha,
        body_beta=body_beta,
        cut=cut,
        ancestor=ancestor,
        stop=np.array([stop]),
        poses=np.concatenate([np.zeros((len(shapes.parent), 3, 4)), np.eye(3, 4)[None]]),
        twists=np.zeros((len(shapes.parent) + 1, 6)),
        pair_bound=np.zeros(len(group_pairs)),
        pair_own=np.zeros(len(group_pairs), dtype=np.int64),
        pair_normal=np.zeros((len(group_pairs), 3)),
        every=np.arange(G, dtype=np.int64),
        todo=np.zeros(G, dtype=np.int64),
        near=np.zeros(G, dtype=np.int64),
        rate=np.zeros(G),
        accel=np.zeros(G),
        expiry=np.zeros(G),
        halfway=np.zeros(G),
        floor=np.zeros(G),
        memo_q=np.zeros(n),
        memo_d=np.zeros(G),
        memo_valid=np.zeros(1, dtype=np.int64),
        step=np.zeros(n),
        plus=np.zeros(n),
        prefix=np.zeros((len(shapes.parent) + 1, body_joint.shape[1] + 1, 4)),
        memo_poses=np.concatenate([np.zeros((len(shapes.parent), 3, 4)), np.eye(3, 4)[None]]),
        point=np.zeros(n),
        group_held=np.concatenate([np.zeros(0, dtype=np.int64), *held]),
        held_start=np.cumsum([0] + [len(h) for h in held]).astype(np.int64),
        centres=np.zeros((len(shapes.body), 3)),
        start_memo=np.zeros(3 * G + 1 + 5 * len(group_pairs)),
    )
