"""The geometric backend lets a robot pressed against itself move away (issue 26's coverage floor).

A Direction Sampling run on COMAN with the geometric backend (seed 2) is pressed against its pelvis by
sample 7,366: the torso's resting arm 0.3 um from the pelvis box by the backend's own bound, free by
coal. From there the backend moved none of the commands, returns home included, and the run stood still
to its end (10^5 samples: docs/collisions.md, the coverage at 10^5 samples). Since a group that starts
closer than the stop clearance ends its commands at the check before, runs no longer get there; from a
posture given there the gap along each pair's separating direction moves most segments away (21 of 27),
not all. The test holds it to moving along segments whose own clearance bound
grows from the start and that coal's fine sweep finds free all the way.
"""

from __future__ import annotations

import numpy as np
import pytest

from gbds import load_robot
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_geometric import GeometricBackend
from gbds.robot.collision_shapes import distances

#: Where that run stood still, as it saved the posture (float32 values) [m, rad].
PRESSED = [
    -0.1470340435127649,
    0.13953327676566446,
    -0.4829072324012231,
    0.3912807052736081,
    -0.6718225811015379,
    0.9033340586366978,
    -0.2687638251415336,
    0.05606887519250252,
    -1.6052574881129524,
]
#: The judge's sweep: coal at every 2 mrad of the largest joint's motion.
FINE = 0.002


@pytest.mark.xfail(
    strict=True,
    reason="issue 26: with the gap along the pair's direction 21 of the 27 segments go all the way, 6 "
    "none: at 3e-7 m the box-cylinder bound varies by ~1e-6 m a micro-step away (<= 0 there), or its "
    "direction has the pair close first (branch advnormal's report)",
)
def test_a_robot_pressed_against_itself_moves_away_from_the_contact() -> None:
    robot = load_robot("coman")
    coal = CoalBackend(robot)
    geometric = GeometricBackend(robot, matrix=coal.matrix)
    q = np.array(PRESSED)
    start = distances(q, geometric.shapes).min()
    assert 0.0 < start < 1e-6 and not coal.in_collision(q)  # pressed, free by either
    away = []
    for target in robot.sample(200, rng=1):
        if coal.last_free(q, target, step=FINE)[2]:
            continue  # coal finds a contact along it
        path = [q + s * (target - q) for s in np.linspace(0.0, 0.1, 11)]
        bound = np.array([distances(p, geometric.shapes).min() for p in path])
        if np.all(np.diff(bound) > 0):  # the backend's own clearance grows from the start
            away.append(geometric.last_free(q, target)[1])
    assert len(away) >= 3  # such segments exist
    assert min(away) >= 0.01, f"moved {np.round(away, 4).tolist()} of the segments"
