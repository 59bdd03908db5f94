"""The compiled distance bounds (gbds.robot._shape_kernels, _gjk) against coal's distances, every pair of
kinds on random placements, and the bodies' placements against Pinocchio's."""

from __future__ import annotations

import itertools

import coal
import numpy as np
import pinocchio as pin
import pytest

from gbds.robot._shape_kernels import (
    BOX,
    CAPSULE,
    CYLINDER,
    HALFSPACE,
    SPHERE,
    WORK,
    ShapeSet,
    distances,
    separations,
    world_placements,
)
from gbds.robot.collision_matrix import REASONS, CollisionMatrix, build_matrix
from gbds.robot.collision_shapes import shape_set
from gbds.robot.geometry import reduced_geometry
from gbds.robot.loading import load_robot

KINDS = (SPHERE, CAPSULE, BOX, CYLINDER, HALFSPACE)
#: Random placements per pair of kinds.
PLACEMENTS = 400


def random_shape(kind: int, rng: np.random.Generator) -> tuple[np.ndarray, coal.CollisionGeometry]:
    """A shape of a kind with random dimensions [m]: its size row and coal's geometry."""
    r, h = rng.uniform(0.01, 0.1), rng.uniform(0.005, 0.15)
    if kind == SPHERE:
        return np.array([r, 0.0, 0.0]), coal.Sphere(r)
    if kind == CAPSULE:
        return np.array([r, h, 0.0]), coal.Capsule(r, 2 * h)
    if kind == BOX:
        half = rng.uniform(0.005, 0.12, 3)
        return half, coal.Box(*(2 * half))
    if kind == CYLINDER:
        return np.array([r, h, 0.0]), coal.Cylinder(r, 2 * h)
    return np.zeros(3), coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)


def random_placement(rng: np.random.Generator) -> pin.SE3:
    return pin.SE3(
        pin.Quaternion(rng.normal(size=4)).normalized().toRotationMatrix(), rng.uniform(-0.2, 0.2, 3)
    )


def world_pair(kinds: tuple[int, ...], sizes: list[np.ndarray], placements: list[pin.SE3]) -> ShapeSet:
    """Two shapes in the world, one pair."""
    empty = np.zeros(0, dtype=np.int64)
    poses = np.array([np.hstack([M.rotation, M.translation[:, None]]) for M in placements])
    bound = np.full(2, np.inf)
    return ShapeSet(
        empty, empty, np.zeros((0, 3)), empty, np.zeros((0, 3, 4)),
        np.array([-1, -1]), np.array(kinds, dtype=np.int64), poses, np.array(sizes), bound,
        np.array([[0, 1]]), np.array([[-1, -1]]), np.empty(WORK),
    )  # fmt: skip


def coal_answer(shapes: list[coal.CollisionGeometry], placements: list[pin.SE3]) -> tuple[float, bool]:
    """coal's distance and collision of two placed shapes (a half-space as coal's, n . x <= d)."""
    tf = []
    for shape, M in zip(shapes, placements, strict=True):
        if isinstance(shape, coal.Halfspace):  # coal's half-space in the world: the plane of M's z axis
            n = M.rotation[:, 2]
            shape.n, shape.d = n, float(n @ M.translation)
            M = pin.SE3.Identity()
        tf.append(coal.Transform3s(M.rotation, M.translation))
    distance = coal.distance(
        shapes[0], tf[0], shapes[1], tf[1], coal.DistanceRequest(), coal.DistanceResult()
    )
    result = coal.CollisionResult()
    coal.collide(shapes[0], tf[0], shapes[1], tf[1], coal.CollisionRequest(), result)
    return float(distance), bool(result.isCollision())


@pytest.mark.parametrize(
    "kinds", [k for k in itertools.combinations_with_replacement(KINDS, 2) if k != (HALFSPACE, HALFSPACE)]
)
def test_every_pair_of_kinds_is_a_lower_bound_close_to_coals_distance(kinds: tuple[int, int]) -> None:
    rng = np.random.default_rng(sum(kinds) * 7 + kinds[0])
    separated = overlapping = 0
    for trial in range(PLACEMENTS):
        made = [random_shape(k, rng) for k in kinds]
        placements = [random_placement(rng) for _ in kinds]
        order = (1, 0) if trial % 2 else (0, 1)  # both orders of the pair
        shapes = world_pair(
            tuple(kinds[i] for i in order), [made[i][0] for i in order], [placements[i] for i in order]
        )
        ours = float(distances(np.zeros(0), shapes)[0])
        theirs, collide = coal_answer([made[0][1], made[1][1]], placements)
        if abs(theirs) < 1e-6:
            continue  # touching: either answer is right
        assert (ours <= 0) == collide, (kinds, ours, theirs)
        if not collide:
            separated += 1
            assert ours <= theirs + 1e-9, (kinds, ours, theirs)
            assert ours >= theirs - max(1e-5, 2e-3 * theirs), (
                kinds,
                ours,
                theirs,
            )  # the search stops at 0.03 %
        else:
            overlapping += 1
    assert separated > PLACEMENTS / 10 and overlapping > PLACEMENTS / 20  # both cases were tried


@pytest.mark.parametrize(
    "kinds", [k for k in itertools.combinations_with_replacement(KINDS, 2) if HALFSPACE not in k]
)
def test_every_bound_stays_below_coals_distance_at_touching_placements(kinds: tuple[int, int]) -> None:
    """The second shape moved along coal's closest points to within +-1 mm of contact: grazing, touching
    and slightly overlapping, where the alternating projections and GJK meet their hardest cases."""
    rng = np.random.default_rng(sum(kinds) * 13 + kinds[0])
    near = 0
    for _ in range(PLACEMENTS):
        made = [random_shape(k, rng) for k in kinds]
        placements = [random_placement(rng) for _ in kinds]
        tf = [coal.Transform3s(M.rotation, M.translation) for M in placements]
        result = coal.DistanceResult()
        gap = coal.distance(made[0][1], tf[0], made[1][1], tf[1], coal.DistanceRequest(), result)
        if gap <= 0:
            continue
        towards = result.getNearestPoint1() - result.getNearestPoint2()
        shift = towards / np.linalg.norm(towards) * (gap - rng.uniform(-1e-3, 1e-3))
        placements[1] = pin.SE3(placements[1].rotation, placements[1].translation + shift)
        shapes = world_pair(kinds, [made[0][0], made[1][0]], placements)
        ours = float(distances(np.zeros(0), shapes)[0])
        theirs, collide = coal_answer([made[0][1], made[1][1]], placements)
        assert ours <= max(theirs, 0.0) + 1e-9, (kinds, ours, theirs)  # overlapping: <= 0, not a depth
        assert not collide or ours <= 0, (kinds, ours, theirs)
        # loose by at most 0.1 mm at contact: GJK's step cap on two cylinders' rims (up to 0.06 mm seen)
        assert collide or ours >= theirs - 1e-4, (kinds, ours, theirs)
        near += not collide
    assert PLACEMENTS / 4 < near < PLACEMENTS * 3 / 4  # both sides of contact were tried


def support(kind: int, M: pin.SE3, size: np.ndarray, n: np.ndarray) -> float:
    """The most of n . x over a placed shape's points [m] (a half-space: finite only along its normal)."""
    centre, z = float(n @ M.translation), float(n @ M.rotation[:, 2])
    if kind == SPHERE:
        return centre + size[0]
    if kind == CAPSULE:
        return centre + size[1] * abs(z) + size[0]
    if kind == BOX:
        return centre + float(np.abs(n @ M.rotation) @ size)
    if kind == CYLINDER:  # the disc's part from n's components along its own axes: sqrt(1 - z^2) is
        # ill-conditioned where n is nearly axial (a 1e-16 residue in z is 1e-8 in the root)
        return centre + size[1] * abs(z) + size[0] * float(np.hypot(*(n @ M.rotation[:, :2])))
    return centre if np.allclose(n, M.rotation[:, 2], atol=1e-12) else np.inf


@pytest.mark.parametrize(
    "kinds", [k for k in itertools.combinations_with_replacement(KINDS, 2) if k != (HALFSPACE, HALFSPACE)]
)
def test_every_bound_is_a_gap_along_its_direction(kinds: tuple[int, int]) -> None:
    rng = np.random.default_rng(sum(kinds) * 11 + kinds[1])
    apart = 0
    for trial in range(PLACEMENTS):
        order = (1, 0) if trial % 2 else (0, 1)  # both orders of the pair
        ordered = tuple(kinds[i] for i in order)
        sizes = [random_shape(k, rng)[0] for k in ordered]
        placements = [random_placement(rng) for _ in ordered]
        shapes = world_pair(ordered, sizes, placements)
        d, *direction = separations(np.zeros(0), shapes, np.inf)[0]
        n = np.array(direction)
        assert d == distances(np.zeros(0), shapes)[0]
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
        if d <= 0:
            continue
        apart += 1
        gap = -support(ordered[1], placements[1], sizes[1], -n) - support(
            ordered[0], placements[0], sizes[0], n
        )
        assert gap >= d - 1e-12, (ordered, d, gap)
    assert apart > PLACEMENTS / 10


def test_a_sphere_over_a_half_space_is_its_height_minus_its_radius() -> None:
    above = pin.SE3(np.eye(3), np.array([0.3, -0.2, 0.75]))
    floor = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.4), np.array([0.0, 0.0, 0.5]))
    shapes = world_pair((SPHERE, HALFSPACE), [np.array([0.1, 0, 0]), np.zeros(3)], [above, floor])
    assert distances(np.zeros(0), shapes)[0] == pytest.approx(0.15, abs=1e-15)


def test_body_placements_place_every_primitive_as_pinocchio_does() -> None:
    robot = load_robot("coman")  # primitives only: shape s is geometry s
    shapes = shape_set(robot, "self")
    model, geometry = reduced_geometry(robot, pin.GeometryType.COLLISION)
    data, gdata = model.createData(), pin.GeometryData(geometry)
    assert len(shapes.kind) == geometry.ngeoms
    for q in robot.sample(50, rng=2):
        poses = world_placements(q, shapes)
        pin.framesForwardKinematics(model, data, robot.to_pinocchio(q))
        pin.updateGeometryPlacements(model, data, geometry, gdata)
        for s in range(geometry.ngeoms):
            b, M = shapes.body[s], shapes.placement[s]
            R = M[:, :3] if b < 0 else poses[b, :, :3] @ M[:, :3]
            t = M[:, 3] if b < 0 else poses[b, :, :3] @ M[:, 3] + poses[b, :, 3]
            assert np.allclose(R, gdata.oMg[s].rotation, atol=1e-12)
            assert np.allclose(t, gdata.oMg[s].translation, atol=1e-12)


def test_body_placements_are_pinocchios_joint_placements_on_panda() -> None:
    robot = load_robot("panda")
    model, geometry = reduced_geometry(robot, pin.GeometryType.COLLISION)
    arrays = build_matrix(robot, model, geometry, 0, 0).arrays()
    arrays["reasons"][:] = REASONS.index("never")  # no pairs: the placements need none (nor sampling)
    shapes = shape_set(robot, "self", matrix=CollisionMatrix.from_arrays(arrays))
    assert len(shapes.pairs) == 0
    data = model.createData()
    for q in robot.sample(50, rng=3):
        poses = world_placements(q, shapes)
        pin.forwardKinematics(model, data, robot.to_pinocchio(q))
        for b in range(len(shapes.parent)):  # panda's bodies are its joints 1..7 in order
            assert np.allclose(poses[b, :, :3], data.oMi[b + 1].rotation, atol=1e-12)
            assert np.allclose(poses[b, :, 3], data.oMi[b + 1].translation, atol=1e-12)


def _touching(
    made: list[tuple[np.ndarray, coal.CollisionGeometry]], placements: list[pin.SE3], rng: np.random.Generator
) -> list[pin.SE3]:
    """The second shape moved along coal's closest points to within +-1 mm of contact (unmoved where the
    shapes overlap)."""
    tf = [coal.Transform3s(M.rotation, M.translation) for M in placements]
    result = coal.DistanceResult()
    gap = coal.distance(made[0][1], tf[0], made[1][1], tf[1], coal.DistanceRequest(), result)
    if gap <= 0:
        return placements
    towards = result.getNearestPoint1() - result.getNearestPoint2()
    shift = towards / np.linalg.norm(towards) * (gap - rng.uniform(-1e-3, 1e-3))
    return [placements[0], pin.SE3(placements[1].rotation, placements[1].translation + shift)]


@pytest.mark.parametrize("kinds", list(itertools.combinations_with_replacement((CAPSULE, BOX, CYLINDER), 2)))
def test_a_bound_sought_only_up_to_enough_is_a_lower_bound_and_a_gap_along_its_direction(
    kinds: tuple[int, int],
) -> None:
    """pair_separation_to on random and touching placements, with enough from -inf (the first separating
    axis found) to above coal's distance: never above coal's distance, <= 0 where coal finds a contact,
    a gap along its direction, and either at least ``enough`` or as close to the distance as GJK's."""
    rng = np.random.default_rng(sum(kinds) * 17 + kinds[0])
    reached = short = 0
    for trial in range(2 * PLACEMENTS):
        made = [random_shape(k, rng) for k in kinds]
        placements = [random_placement(rng) for _ in kinds]
        if trial % 2:
            placements = _touching(made, placements, rng)
        theirs, collide = coal_answer([made[0][1], made[1][1]], placements)
        shapes = world_pair(kinds, [made[0][0], made[1][0]], placements)
        for enough in (-np.inf, theirs * rng.uniform(0.0, 1.2), theirs - 1e-5):
            d, *direction = separations(np.zeros(0), shapes, enough)[0]
            n = np.array(direction)
            assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
            if d > 0:  # the exact support functions along n confirm the gap
                gap = -support(kinds[1], placements[1], made[1][0], -n) - support(
                    kinds[0], placements[0], made[0][0], n
                )
                assert gap >= d - 1e-12, (kinds, d, gap)
            # above coal's distance, or a contact by coal, only within coal's own precision (a box 0.4 um
            # from a cylinder, the gap along n confirmed above, is a contact to coal)
            assert d <= max(theirs, 0.0) + 1e-6, (kinds, enough, d, theirs)
            assert not collide or d <= 1e-6, (kinds, enough, d, theirs)
            if d >= enough:
                reached += 1
            else:  # the exact bound fell short of enough: it is GJK's, to its tolerance
                short += 1
                assert collide or d >= theirs - max(1e-4, 2e-3 * theirs), (kinds, enough, d, theirs)
    assert reached > PLACEMENTS / 4 and short > PLACEMENTS / 10  # both ends were tried


@pytest.mark.parametrize("kinds", [(CAPSULE, CYLINDER), (BOX, CYLINDER), (CYLINDER, CYLINDER)])
def test_cylinders_side_by_side_are_bounded_at_their_distance(kinds: tuple[int, int]) -> None:
    """Two cylinders (or a capsule or a box and a cylinder) nearly parallel beside each other, as COMAN's
    legs and arms stand, from touching to 5 cm apart: the bound (their capsules' closed form, GJK where
    it falls short) is coal's distance within GJK's tolerance, a gap along its direction, and <= 0 in
    contact."""
    rng = np.random.default_rng(29 + kinds[0])
    separated = touching = 0
    for _ in range(PLACEMENTS):
        made = [random_shape(k, rng) for k in kinds]
        tilt = [pin.exp3(rng.normal(scale=0.15, size=3)) for _ in kinds]
        apart = made[0][0][0] + made[1][0][0] + rng.uniform(-2e-3, 0.05)
        placements = [
            pin.SE3(tilt[0], np.zeros(3)),
            pin.SE3(tilt[1], np.array([apart, 0.0, rng.uniform(-0.05, 0.05)])),
        ]
        theirs, collide = coal_answer([made[0][1], made[1][1]], placements)
        shapes = world_pair(kinds, [made[0][0], made[1][0]], placements)
        for enough in (np.inf, theirs * rng.uniform(0.0, 1.2)):
            d, *direction = separations(np.zeros(0), shapes, enough)[0]
            n = np.array(direction)
            assert d <= max(theirs, 0.0) + 1e-9, (kinds, d, theirs)
            assert not collide or d <= 1e-9, (kinds, d, theirs)
            if d > 0:
                gap = -support(kinds[1], placements[1], made[1][0], -n) - support(
                    kinds[0], placements[0], made[0][0], n
                )
                assert gap >= d - 1e-12, (kinds, d, gap)
            if enough == np.inf and not collide:
                assert d >= theirs - max(1e-6, 2e-3 * theirs), (kinds, d, theirs)
        separated += not collide
        touching += collide
    assert separated > PLACEMENTS / 2 and touching > PLACEMENTS / 50  # both sides of contact were tried


def test_a_cylinders_end_face_towards_a_box_is_bounded_at_its_distance() -> None:
    """A cylinder standing on a box's face, its axis along the face's normal up to about 0.3 rad off, its
    disc from 2 mm into the box to 5 cm above it (the case the capsule's bound does not settle: GJK from
    the capsule's bound): never above coal's distance, <= 0 in contact, a gap along its direction, coal's
    distance within GJK's tolerance where sought to the end, at least ``enough`` or that otherwise."""
    rng = np.random.default_rng(31)
    separated = touching = 0
    for _ in range(3 * PLACEMENTS):
        made = [random_shape(k, rng) for k in (BOX, CYLINDER)]
        half, (r, h, _) = made[0][0], made[1][0]
        box = random_placement(rng)
        axis = pin.exp3(rng.normal(scale=0.15, size=3))
        lift = rng.uniform(-2e-3, 0.05) + half[2] + h * abs(axis[2, 2]) + r * np.hypot(*axis[2, :2])
        centre = np.array([rng.uniform(-half[0], half[0]), rng.uniform(-half[1], half[1]), lift])
        placements = [box, box * pin.SE3(axis, centre)]
        theirs, collide = coal_answer([made[0][1], made[1][1]], placements)
        shapes = world_pair((BOX, CYLINDER), [made[0][0], made[1][0]], placements)
        for enough in (np.inf, theirs * rng.uniform(0.0, 1.2)):
            d, *direction = separations(np.zeros(0), shapes, enough)[0]
            n = np.array(direction)
            assert d <= max(theirs, 0.0) + 1e-9, (d, theirs)
            assert not collide or d <= 1e-9, (d, theirs)
            if d > 0:
                gap = -support(CYLINDER, placements[1], made[1][0], -n) - support(
                    BOX, placements[0], made[0][0], n
                )
                assert gap >= d - 1e-12, (d, gap)
            if not collide and (enough == np.inf or d < enough):
                assert d >= theirs - max(1e-6, 2e-3 * theirs), (enough, d, theirs)
        separated += not collide
        touching += collide
    assert separated > PLACEMENTS and touching > PLACEMENTS / 20  # both sides of contact were tried
