"""Collision checks (gbds.robot.collision, collision_matrix): real Pinocchio and coal on COMAN's primitives,
panda's meshes and its SRDF, and a two-link arm with a known answer."""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gbds.exceptions import GbdsWarning, InvalidInput, RobotFileError
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_matrix import REASONS, CollisionMatrix
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacle, Obstacles, load_obstacles
from tests.conftest import DATA

#: A matrix from few samples keeps the tests fast; the rules are the same as with 10^4.
SAMPLES = 300
#: COMAN with the right hand in its chest: shoulder raised forward, upper arm turned in, elbow bent.
COMAN_HAND_IN_CHEST = {"RShSag": -1.0, "RShLat": 0.0, "RShYaw": 0.8, "RElbj": -2.3}
#: panda upright with its elbow folded shut: the fingers against the first link.
PANDA_FOLDED = {"panda_joint2": 0.0, "panda_joint4": -3.0}


@pytest.fixture(scope="module")
def coman() -> Robot:
    return load_robot("coman")


@pytest.fixture(scope="module")
def panda() -> Robot:
    return load_robot("panda")


@pytest.fixture(scope="module")
def coman_checker(coman: Robot) -> CoalBackend:
    return CoalBackend(coman, samples=SAMPLES)


@pytest.fixture(scope="module")
def panda_checker(panda: Robot) -> CoalBackend:
    return CoalBackend(panda, samples=SAMPLES)


def posture(robot: Robot, values: dict[str, float]) -> np.ndarray:
    q = robot.home.copy()
    for name, value in values.items():
        q[robot.joint_names.index(name)] = value
    return q


def test_coman_home_is_free_with_every_pair_that_needs_no_sampling(coman: Robot) -> None:
    checker = CoalBackend(coman, samples=0)
    assert checker.matrix.counts() == dict.fromkeys(REASONS, 0) | {"enabled": 33, "rigid": 6, "adjacent": 6}
    assert not checker.in_collision(coman.home)
    assert checker.colliding_pairs(coman.home) == []


def test_coman_adjacent_and_rigid_links_are_excluded(coman_checker: CoalBackend) -> None:
    matrix = coman_checker.matrix
    # joined by one joint
    assert matrix.reason("Waist", "DWL") == "adjacent"
    assert matrix.reason("RShy", "RElb") == "adjacent"
    # WaistSag's link has no geometry: the links on either side of it are adjacent
    assert matrix.reason("DWL", "DWYTorso") == "adjacent"
    # the forearm and wrist joints are locked: one rigid body
    assert matrix.reason("RElb", "RWrMot3") == "rigid"
    assert matrix.reason("DWYTorso", "RWrMot3") == "enabled"
    # adjacency is between links, not bodies: the hand is two joints from the upper arm, so sampled
    assert matrix.reason("RShy", "RWrMot3") in ("enabled", "never")


def test_a_hand_driven_into_the_chest_collides_and_names_the_pair(
    coman: Robot, coman_checker: CoalBackend
) -> None:
    q = posture(coman, COMAN_HAND_IN_CHEST)
    assert coman_checker.in_collision(q)
    assert coman_checker.colliding_pairs(q) == [("DWYTorso", "RWrMot3")]


@pytest.mark.parametrize(("name", "target"), [("coman", COMAN_HAND_IN_CHEST), ("panda", PANDA_FOLDED)])
def test_last_free_stops_within_tol_of_the_first_contact_on_the_way(
    name: str, target: dict[str, float], request: pytest.FixtureRequest
) -> None:
    """From home towards a posture in collision: free up to q_plus (checked 10x finer than the sweep),
    in collision within tol beyond it."""
    robot: Robot = request.getfixturevalue(name)
    checker: CoalBackend = request.getfixturevalue(f"{name}_checker")
    q_to = posture(robot, target)
    tol = 1e-4
    q_plus, fraction, cut = checker.last_free(robot.home, q_to, tol=tol)
    span = float(np.max(np.abs(q_to - robot.home)))
    assert cut and 0.0 < fraction < 1.0 and not checker.in_collision(q_plus)
    np.testing.assert_allclose(q_plus, robot.home + fraction * (q_to - robot.home), rtol=0, atol=1e-15)
    assert checker.in_collision(robot.home + min(fraction + tol / span, 1.0) * (q_to - robot.home))
    before = np.linspace(0.0, fraction, math.ceil(fraction * span / 0.002) + 1)
    assert not checker.in_collision_batch(robot.home + before[:, None] * (q_to - robot.home)).any()


def test_panda_home_is_free_and_a_folded_arm_collides(panda: Robot, panda_checker: CoalBackend) -> None:
    assert not panda_checker.in_collision(panda.home)
    q = posture(panda, PANDA_FOLDED)
    assert panda_checker.in_collision(q)
    assert panda_checker.colliding_pairs(q) == [
        ("panda_leftfinger", "panda_link1"),
        ("panda_link1", "panda_rightfinger"),
    ]


def srdf_disabled(robot: Robot) -> set[tuple[str, str]]:
    assert robot.description.srdf is not None
    root = ET.parse(robot.description.srdf).getroot()
    pairs = [(d.get("link1", ""), d.get("link2", "")) for d in root.iter("disable_collisions")]
    return {(min(a, b), max(a, b)) for a, b in pairs}


def test_pairs_the_srdf_disables_are_never_checked_nor_reported(
    panda: Robot, panda_checker: CoalBackend
) -> None:
    disabled = srdf_disabled(panda)
    assert len(disabled) == 35
    # every pair the SRDF names is disabled, by the SRDF or by a rule that comes first
    assert {panda_checker.matrix.reason(*pair) for pair in disabled} == {"srdf", "adjacent", "rigid"}
    assert not set(panda_checker.matrix.enabled()) & disabled
    reported = set()
    for q in panda.sample(300, 3):
        reported.update(panda_checker.colliding_pairs(q))
    assert reported, "some random postures of panda collide"
    assert not reported & disabled


@pytest.mark.parametrize("name", ["coman", "panda"])
def test_the_batch_agrees_with_the_single_check(name: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(name)
    checker: CoalBackend = request.getfixturevalue(f"{name}_checker")
    Q = robot.sample(200, 5)
    batch = checker.in_collision_batch(Q)
    assert batch.shape == (200,) and batch.dtype == bool
    assert 0 < batch.sum() < 200
    assert batch.tolist() == [checker.in_collision(q) for q in Q]
    assert batch.tolist() == [bool(checker.colliding_pairs(q)) for q in Q]


def test_answers_do_not_depend_on_the_postures_checked_before(
    coman: Robot, coman_checker: CoalBackend
) -> None:
    """With coal's cached GJK guess, 3 of these postures were judged by the posture checked before them
    (one 5 cm deep called free): each pair now starts afresh."""
    Q = coman.sample(1000, 0)
    forward = coman_checker.in_collision_batch(Q)
    backward = coman_checker.in_collision_batch(Q[::-1])[::-1]
    assert forward.tolist() == backward.tolist() == [bool(coman_checker.colliding_pairs(q)) for q in Q]


def test_the_matrix_round_trip_gives_the_same_checker(
    tmp_path: Path, coman: Robot, coman_checker: CoalBackend
) -> None:
    arrays: dict[str, Any] = coman_checker.matrix.arrays()
    np.savez(tmp_path / "matrix.npz", **arrays)
    with np.load(tmp_path / "matrix.npz") as stored:
        matrix = CollisionMatrix.from_arrays(stored)
    rebuilt = CoalBackend(coman, matrix=matrix)
    assert matrix.samples == SAMPLES and matrix.seed == 0
    assert np.array_equal(matrix.pairs, coman_checker.matrix.pairs)
    assert np.array_equal(matrix.reasons, coman_checker.matrix.reasons)
    Q = coman.sample(300, 7)
    assert np.array_equal(rebuilt.in_collision_batch(Q), coman_checker.in_collision_batch(Q))
    assert [rebuilt.colliding_pairs(q) for q in Q[:50]] == [coman_checker.colliding_pairs(q) for q in Q[:50]]


def test_a_matrix_is_refused_for_another_robot_or_when_malformed(
    coman: Robot, panda_checker: CoalBackend
) -> None:
    with pytest.raises(InvalidInput, match="not coman's"):
        CoalBackend(coman, matrix=panda_checker.matrix)
    arrays = dict(panda_checker.matrix.arrays())
    with pytest.raises(InvalidInput, match="reason codes"):
        CollisionMatrix.from_arrays({**arrays, "reasons": np.full(len(arrays["reasons"]), 9)})
    with pytest.raises(InvalidInput, match="needs seed"):
        CollisionMatrix.from_arrays({k: v for k, v in arrays.items() if k != "seed"})


def test_the_matrix_is_deterministic_and_prunes_by_sampling(coman: Robot) -> None:
    first = CoalBackend(coman, samples=200, seed=4).matrix
    again = CoalBackend(coman, samples=200, seed=4).matrix
    assert np.array_equal(first.reasons, again.reasons)
    counts = first.counts()
    # the shoulder's links turn about axes through their centres: never near the torso
    assert first.reason("DWYTorso", "RShr") == "never"
    assert counts["never"] > 0 and counts["enabled"] + counts["never"] + counts["always"] == 33


def arm() -> Robot:
    return load_robot(DATA / "two_link_arm.urdf", task_axes="xy", home=[0.0, 0.0])


def wall(y0: float) -> Obstacles:
    """The wall of tests/data/obstacles_wall.json: its face is the plane y = y0."""
    scene = load_obstacles(DATA / "obstacles_wall.json")
    (item,) = scene.items
    assert item.position[1] - item.dimensions[1] / 2 == pytest.approx(y0)
    return scene


def test_a_colliding_command_is_cut_at_the_first_contact() -> None:
    """The ball (radius 0.05 m, 1 m from the axis) turns about j1 towards a wall at y = 0.6 m: first contact
    at sin(j1) = 0.55."""
    checker = CoalBackend(arm(), mode="all", obstacles=wall(0.6), samples=0)
    contact = math.asin(0.55)
    q_to = np.array([1.2, 0.0])
    for tol in (1e-3, 1e-6):
        q_plus, fraction, cut = checker.last_free(np.zeros(2), q_to, tol=tol)
        assert cut and not checker.in_collision(q_plus)
        assert contact - tol <= q_plus[0] <= contact and q_plus[1] == 0.0
        assert fraction == pytest.approx(q_plus[0] / 1.2, abs=1e-15)
        assert checker.colliding_pairs(np.array([contact + tol, 0.0])) == [("link2", "wall")]
    # a command that stops short of the wall is executed as it is
    q_plus, fraction, cut = checker.last_free(np.zeros(2), np.array([0.3, 0.2]))
    assert not cut and fraction == 1.0 and q_plus.tolist() == [0.3, 0.2]


def test_a_segment_that_passes_through_an_obstacle_is_cut_before_it() -> None:
    """A ball on the arm's ball's path, with the commanded end beyond it and free."""
    ball = Obstacle("ball", "sphere", (0.05,), (1.0, 0.0, 0.0))
    checker = CoalBackend(arm(), mode="all", obstacles=Obstacles((ball,)), samples=0)
    start, end = np.array([-0.5, 0.0]), np.array([0.5, 0.0])
    assert not checker.in_collision(start) and not checker.in_collision(end)
    q_plus, _, cut = checker.last_free(start, end, tol=1e-6)
    # the balls (radius 0.05 m each, centres 1 m from the axis) touch when the chord between them is 0.1 m
    assert cut and -2 * math.asin(0.05) - 1e-6 <= q_plus[0] <= -2 * math.asin(0.05)
    with pytest.raises(InvalidInput, match=r"q_from is in collision \(ball-link2\)"):
        checker.last_free(np.zeros(2), end)


def test_the_self_mode_ignores_obstacles_and_refuses_them(coman: Robot) -> None:
    with pytest.raises(InvalidInput, match="collision mode 'all'"):
        CoalBackend(coman, obstacles=Obstacles(), samples=0)
    with pytest.raises(InvalidInput, match="one of self, all"):
        CoalBackend(coman, mode="none", samples=0)  # type: ignore[arg-type]
    clash = Obstacle("Waist", "sphere", (0.1,), (3.0, 0.0, 0.0))
    with pytest.raises(InvalidInput, match="name of a link"):
        CoalBackend(coman, mode="all", obstacles=Obstacles((clash,)), samples=0)


@pytest.mark.parametrize(
    ("name", "table"),
    [
        # a table top in front of COMAN at its hand's height, and one in front of panda
        ("coman", Obstacle("table", "box", (0.3, 0.6, 0.06), (0.35, -0.15, 0.55))),
        ("panda", Obstacle("table", "box", (0.3, 0.8, 0.06), (0.55, 0.0, 0.35))),
    ],
)
def test_postures_with_the_hand_inside_a_table_collide_with_it(
    name: str, table: Obstacle, request: pytest.FixtureRequest
) -> None:
    robot: Robot = request.getfixturevalue(name)
    checker = CoalBackend(robot, mode="all", obstacles=Obstacles((table,)), samples=0)
    Q = robot.sample(4000, 11)
    inside = np.all(np.abs(robot.fk_batch(Q) - table.position) < np.array(table.dimensions) / 2, axis=1)
    assert inside.sum() >= 5
    for q in Q[inside]:
        assert any("table" in pair for pair in checker.colliding_pairs(q))
    assert not checker.in_collision(robot.home)


def test_the_floor_collides_with_what_goes_below_it(panda: Robot) -> None:
    """panda's base link stands on z = 0: paired with nothing (no joint moves it); its hand below z =
    0.3 m collides with a floor raised there."""
    assert not CoalBackend(panda, mode="all", obstacles=Obstacles(floor=0.0), samples=0).in_collision(
        panda.home
    )
    checker = CoalBackend(panda, mode="all", obstacles=Obstacles(floor=0.3), samples=0)
    Q = panda.sample(500, 2)
    low = panda.fk_batch(Q)[:, 2] < 0.3
    assert low.any()
    for q in Q[low]:
        assert any("floor" in pair for pair in checker.colliding_pairs(q))


def test_a_robot_without_collision_geometry_warns_that_nothing_is_checked() -> None:
    robot = load_robot(DATA / "planar20.urdf", task_axes="xy", home=np.full(20, 0.1))
    with pytest.warns(GbdsWarning, match="no <collision> elements"):
        checker = CoalBackend(robot)
    assert checker.n_pairs == 0 and not checker.in_collision(robot.home)


def test_an_unreadable_srdf_is_named(tmp_path: Path) -> None:
    robot = load_robot("panda")
    bad = tmp_path / "panda.srdf"
    bad.write_text('<robot name="panda"><disable_collisions link1="panda_link0" ')
    robot.description = dataclasses.replace(robot.description, srdf=bad)
    with pytest.raises(RobotFileError, match=r"panda.srdf: its disabled collisions cannot be read"):
        CoalBackend(robot, samples=0)


def _reference_last_free(checker: CoalBackend, q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    """last_free's definition, every enabled pair checked (no broad phase) one posture at a time."""
    delta = q_to - q_from
    span = float(np.max(np.abs(delta)))
    checks = max(1, math.ceil(span / 0.02))
    free = 0.0
    for k in range(1, checks + 1):
        hit = k / checks
        if checker.colliding_pairs(q_from + hit * delta):
            while hit - free > 1e-3 / span:
                mid = 0.5 * (free + hit)
                free, hit = (free, mid) if checker.colliding_pairs(q_from + mid * delta) else (mid, hit)
            return q_from + free * delta
        free = hit
    return q_to


@pytest.mark.parametrize("name", ["coman_checker", "panda_checker"])
def test_the_broad_phase_and_the_batched_sweep_give_the_answers_of_every_pair(
    name: str, request: pytest.FixtureRequest
) -> None:
    """The broad phases (the naive one of a single check, the pooled AABB trees of the batch and the sweep)
    skip only pairs whose boxes are apart, and the batched sweep stops at the first colliding check: the
    same postures as checking every enabled pair one posture at a time."""
    checker: CoalBackend = request.getfixturevalue(name)
    robot = checker.robot
    Q = robot.sample(400, 7)
    every = np.array([bool(checker.colliding_pairs(q)) for q in Q])
    assert np.array_equal(checker.in_collision_batch(Q), every) and 0 < every.sum() < len(Q)
    assert np.array_equal([checker.in_collision(q) for q in Q], every)
    model, geometry = checker.geometry_model  # what a benchmark builds its own managers on
    assert len(geometry.collisionPairs) == checker.n_pairs and model.nq == robot.model.nq
    rng = np.random.default_rng(3)
    cut = 0
    for q_to in Q[:60]:
        q_from = robot.clip(robot.home + 0.3 * rng.standard_normal(robot.n_joints))
        if checker.in_collision(q_from):
            continue
        q_plus, _, was_cut = checker.last_free(q_from, q_to)
        assert np.array_equal(q_plus, _reference_last_free(checker, q_from, q_to))
        cut += was_cut
    assert cut > 0
