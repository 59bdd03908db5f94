"""Conservative advancement (gbds.robot._advance_kernels) on small shape sets with known answers: where it
stops, the move-apart rule, the closing bounds, the memo."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gbds.robot._advance_arrays import advance_arrays
from gbds.robot._advance_bounds import segment_rates
from gbds.robot._advance_kernels import collides_batch, group_clearances, last_free
from gbds.robot._shape_kernels import JOINT_PRISMATIC, JOINT_REVOLUTE, SPHERE, WORK, ShapeSet, distances

STOP = 1e-3


def _placement(t: list[float]) -> np.ndarray:
    M = np.zeros((3, 4))
    M[:, :3] = np.eye(3)
    M[:, 3] = t
    return M


def _arm(obstacle: list[float], radius: float = 0.1) -> ShapeSet:
    """Two revolute joints about z (the second 0.5 m out), a ball of 5 cm at 1 m, one in the middle of
    the second link, and a world ball of ``radius`` at ``obstacle``."""
    return ShapeSet(
        parent=np.array([-1, 0]),
        joint_kind=np.array([JOINT_REVOLUTE, JOINT_REVOLUTE]),
        joint_axis=np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]),
        joint_q=np.array([0, 1]),
        joint_placement=np.array([_placement([0, 0, 0]), _placement([0.5, 0, 0])]),
        body=np.array([1, -1, 1]),
        kind=np.full(3, SPHERE),
        placement=np.array([_placement([0.5, 0, 0]), _placement(obstacle), _placement([0.25, 0, 0])]),
        size=np.array([[0.05, 0, 0], [radius, 0, 0], [0.05, 0, 0]]),
        bound=np.array([0.05, radius, 0.05]),
        pairs=np.array([[0, 1], [2, 1]]),
        pair_links=np.array([[1, -1], [1, -1]]),
        work=np.empty(WORK),
    )


def _advance(shapes: ShapeSet, q_from: list[float], q_to: list[float]) -> tuple[np.ndarray, float, bool]:
    g = advance_arrays(shapes, np.zeros(2), STOP)
    out = np.zeros(2)
    fraction, cut = last_free(g, np.array(q_from, dtype=float), np.array(q_to, dtype=float), out)
    return out, fraction, cut


def test_stops_just_before_the_contact_and_the_path_is_free() -> None:
    # the ball at 1 m from the axis turns towards a ball of 0.1 m at 1 m, 45 deg away: the spheres touch
    # where the centres are 0.15 m apart, at theta = 45 deg - 2 asin(0.075)
    shapes = _arm([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0])
    contact = math.pi / 4 - 2 * math.asin(0.075)
    q_plus, fraction, cut = _advance(shapes, [0.0, 0.0], [math.pi / 2, 0.0])
    assert cut and 0.0 < fraction < 1.0
    assert q_plus[0] == pytest.approx(fraction * math.pi / 2)
    assert q_plus[0] < contact
    clearance = distances(q_plus, shapes).min()
    assert 0.0 < clearance < STOP  # it went as far as the stop clearance allows
    path = np.linspace(0.0, q_plus[0], 4001)
    assert min(distances(np.array([t, 0.0]), shapes).min() for t in path) > 0.0


def test_a_free_segment_reaches_its_end_exactly() -> None:
    shapes = _arm([-1.0, -1.0, 0.0])
    q_to = [0.7, -0.3]
    q_plus, fraction, cut = _advance(shapes, [0.0, 0.0], q_to)
    assert (fraction, cut) == (1.0, False)
    assert q_plus.tolist() == q_to


def test_a_start_in_contact_does_not_move() -> None:
    shapes = _arm([1.0, 0.0, 0.0])
    q_plus, fraction, cut = _advance(shapes, [0.0, 0.0], [0.5, 0.0])
    assert (fraction, cut) == (0.0, True)
    assert q_plus.tolist() == [0.0, 0.0]


def test_a_pair_closer_than_the_stop_may_move_apart_but_not_closer() -> None:
    # the balls 0.3 mm apart at the start (less than the stop clearance)
    shapes = _arm([1.0 + 0.15 + 3e-4, 0.0, 0.0])
    assert 0.0 < distances(np.zeros(2), shapes).min() < STOP
    _, fraction, cut = _advance(shapes, [0.0, 0.0], [0.4, 0.0])  # turning away
    assert (fraction, cut) == (1.0, False)
    _, fraction, cut = _advance(shapes, [0.0, 0.0], [0.0, 0.0])  # no motion: stays
    assert not cut
    shapes = _arm([math.cos(0.2) * 1.1503, math.sin(0.2) * 1.1503, 0.0])
    _, fraction, cut = _advance(shapes, [0.0, 0.0], [0.4, 0.0])  # towards it
    assert cut and fraction < 0.5


def test_a_segment_that_starts_resting_stops_before_the_next_contact() -> None:
    # the tip ball rests 0.3 mm from one world ball and turns away from it towards another
    ahead = [math.cos(0.3) * 1.14, math.sin(0.3) * 1.14, 0.0]
    arm = _arm([1.0 + 0.15 + 3e-4, 0.0, 0.0])
    shapes = arm._replace(
        body=np.array([1, -1, 1, -1]),
        kind=np.full(4, SPHERE),
        placement=np.concatenate([arm.placement, [_placement(ahead)]]),
        size=np.concatenate([arm.size, [[0.1, 0, 0]]]),
        bound=np.array([0.05, 0.1, 0.05, 0.1]),
        pairs=np.array([[0, 1], [2, 1], [0, 3], [2, 3]]),
        pair_links=np.array([[1, -1]] * 4),
    )
    assert 0.0 < distances(np.zeros(2), shapes)[0] < STOP
    q_plus, fraction, cut = _advance(shapes, [0.0, 0.0], [0.5, 0.0])
    assert cut and 0.0 < fraction < 0.6
    path = np.linspace(0.0, fraction, 2001)[:, None] * np.array([0.5, 0.0])
    assert min(distances(q, shapes).min() for q in path) > 0.0
    assert distances(q_plus, shapes)[2] < 0.01  # it stopped at the ball ahead, not where it started


@pytest.mark.parametrize("seed", [0, 1])
def test_the_closing_bound_holds_along_random_segments(seed: int) -> None:
    """The certificates' premise: no pair's clearance falls faster than its rate, and each pair's distance
    stays above the gap d - c s - M s^2 / 2 along the direction between its group's bounding spheres, and
    along its own, held in the common ancestor's frame (sphere distances are exact), on a chain with a
    prismatic joint between two revolute ones."""
    shapes = ShapeSet(
        parent=np.array([-1, 0, 1]),
        joint_kind=np.array([JOINT_REVOLUTE, JOINT_PRISMATIC, JOINT_REVOLUTE]),
        joint_axis=np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
        joint_q=np.array([0, 1, 2]),
        joint_placement=np.array([_placement([0, 0, 0.3]), _placement([0.2, 0, 0]), _placement([0, 0.1, 0])]),
        body=np.array([2, 0, -1, 1]),
        kind=np.full(4, SPHERE),
        placement=np.array(
            [
                _placement([0.4, 0, 0.1]),
                _placement([0.1, 0, 0]),
                _placement([0.5, 0.5, 0.5]),
                _placement([0, 0, 0]),
            ]
        ),
        size=np.array([[0.03, 0, 0], [0.05, 0, 0], [0.1, 0, 0], [0.02, 0, 0]]),
        bound=np.array([0.03, 0.05, 0.1, 0.02]),
        pairs=np.array([[0, 1], [0, 2], [3, 2], [0, 3]]),
        pair_links=np.array([[2, 0], [2, -1], [1, -1], [2, 1]]),
        work=np.empty(WORK),
    )
    travel = np.array([0.0, 0.3, 0.0])
    g = advance_arrays(shapes, travel, STOP)
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, 2001)
    apart = False
    for _ in range(20):
        q_from = rng.uniform([-3, -0.3, -3], [3, 0.3, 3])
        q_to = rng.uniform([-3, -0.3, -3], [3, 0.3, 3])
        dq = q_to - q_from
        rate, gap, closing, change, own, along, fastest = segment_rates(g, q_from, q_to)
        d = np.array([distances(q_from + t * dq, shapes) for t in s])
        local = np.abs(np.diff(d, axis=0)) / (s[1] - s[0])  # (steps, pairs)
        speed = local.max(axis=0)
        for k in range(len(rate)):  # each group's pairs close no faster than the group's bounds
            members = g.group_pairs[g.group_start[k] : g.group_start[k + 1]]
            assert (speed[members] <= rate[k] * (1 + 1e-9) + 1e-12).all()
            # the gap along the spheres' line held in the common ancestor: below each pair's distance
            held = gap[k] - closing[k] * s - change[k] * s**2 / 2
            assert (d[:, members] >= held[:, None] - 1e-12).all()
            held = own[g.group_start[k] : g.group_start[k + 1]] - np.outer(
                s, along[g.group_start[k] : g.group_start[k + 1]]
            )
            assert (d[:, members] >= held - change[k] * s[:, None] ** 2 / 2 - 1e-12).all()
            apart |= closing[k] < 0.0
            # the skip of a near group's pairs' certificate: no pair closes faster than the group's speed
            pairs = slice(g.group_start[k], g.group_start[k + 1])
            assert (np.abs(along[pairs]) <= fastest[k] * (1 + 1e-9)).all()
            assert abs(closing[k]) <= fastest[k] * (1 + 1e-9) <= rate[k] * (1 + 1e-6)
        clear = np.array([group_clearances(g, q_from + t * dq) for t in s[::50]])
        for k in range(len(rate)):  # a group's clearance bounds its pairs' distances from below
            members = g.group_pairs[g.group_start[k] : g.group_start[k + 1]]
            assert (clear[:, k] <= d[::50][:, members].min(axis=1) + 1e-12).all()
        out = np.zeros(3)
        fraction, _ = last_free(g, q_from, q_to, out)
        if distances(q_from, shapes).min() > 0.0:
            reached = s <= fraction
            assert d[reached].min() > 0.0  # free along the way, at this resolution too
    assert apart  # the bound along the line is negative somewhere: moving apart


def test_the_answers_do_not_depend_on_the_calls_before() -> None:
    shapes = _arm([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0])
    g = advance_arrays(shapes, np.zeros(2), STOP)
    a, b, c = np.array([0.1, 0.0]), np.array([0.5, 0.2]), np.array([-0.4, 0.1])
    out1, out2 = np.zeros(2), np.zeros(2)
    assert distances(b, shapes).min() > 0.0
    first = last_free(g, b, c, out1)
    last_free(g, a, b, np.zeros(2))  # ends at b: its distances are memoised
    again = last_free(g, b, c, out2)
    assert first == again and out1.tobytes() == out2.tobytes()
    found = np.zeros(3, dtype=bool)
    collides_batch(g, np.array([[0.0, 0.0], [math.pi / 4 - 0.3, 0.0], [math.pi / 4, 0.0]]), found)
    assert found.tolist() == [False, False, True]
