"""Every built-in explorer's kernels against its pure-Python reference (tests/reference_explorers.py): the
same targets, events and home fractions bit for bit, and the generator left in the same state, with the
robot following, lagging and turning back; in 3-D, and in 6-D where the explorer supports poses."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from gbds.exploration import ActiveDirectionSampling, DirectionSampling, GoalBabbling, LearningProgress
from gbds.exploration.kernel_explorer import KernelExplorer
from gbds.robot.task_spaces import task_space
from tests import reference_explorers as ref
from tests.test_explorer import HOME

POSE_HOME = np.concatenate([HOME, [0.1, -0.2, 0.3]])
TARGETS = HOME + np.random.default_rng(4).uniform(-0.3, 0.3, (7, 3))
POSES = POSE_HOME + np.random.default_rng(5).uniform(-0.3, 0.3, (7, 6))
PAIRS: dict[str, tuple[Callable[[], KernelExplorer], Callable[[], Any], np.ndarray]] = {
    "ds": (lambda: DirectionSampling(home_period=37), lambda: ref.DirectionSampling(home_period=37), HOME),
    "ds6": (DirectionSampling, ref.DirectionSampling, POSE_HOME),
    "gb": (lambda: GoalBabbling(TARGETS, p_home=0.3), lambda: ref.GoalBabbling(TARGETS, p_home=0.3), HOME),
    "gb-pose": (
        lambda: GoalBabbling(POSES, steps=4, task_space=task_space("pose")),
        lambda: ref.GoalBabbling(POSES, steps=4, task_space=task_space("pose")),
        POSE_HOME,
    ),
    "active": (
        lambda: ActiveDirectionSampling(cell=0.05),
        lambda: ref.ActiveDirectionSampling(cell=0.05),
        HOME,
    ),
    "active-choices": (
        lambda: ActiveDirectionSampling(choices=3, transit_step=0.05),
        lambda: ref.ActiveDirectionSampling(choices=3, transit_step=0.05),
        HOME,
    ),
    "progress": (
        lambda: LearningProgress(max_goals=6, progress_window=4),
        lambda: ref.LearningProgress(max_goals=6, progress_window=4),
        HOME,
    ),
}


@pytest.mark.parametrize("name", list(PAIRS))
def test_kernels_are_the_reference_bit_for_bit(name: str) -> None:
    make, make_ref, home = PAIRS[name]
    explorer, reference = make(), make_ref()
    explorer.start(home, np.random.default_rng(9))
    reference.start(home, np.random.default_rng(9))
    moves = np.random.default_rng(1)
    x = home.copy()
    for t in range(4000):
        p, r = explorer.propose(), reference.propose()
        assert np.array_equal(p.x_star, r.x_star) and p.home == r.home and p.event == r.event, t
        # the robot follows with a lag, sometimes turns back (eq. 2), now and then jumps
        lag = 0.6 + 0.4 * moves.random()
        x = x + lag * (p.x_star - x) if moves.random() > 0.05 else x - 0.5 * (p.x_star - x)
        explorer.observe(x)
        reference.observe(x)
    assert explorer.rng.bit_generator.state == reference.rng.bit_generator.state
    if name == "progress":
        assert isinstance(explorer, LearningProgress)
        assert explorer.regions.n_goals > 100 and len(explorer.regions) > 4
        for got, want in zip(explorer.regions.goals(), reference.regions.goals(), strict=True):
            assert np.array_equal(got, want)
        assert np.array_equal(explorer.regions.interest, reference.regions.interest)
        assert np.array_equal(explorer.regions.lo, reference.regions.lo)
