"""A component built from its config section and what the run supplies, by its parameters' names: the
robot's facts, target sets resolved from their names (the run's copies first), the section's values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gbds._registry import Registry
from gbds.exceptions import GbdsError
from gbds.exploration.targets import target_set
from gbds.robot.model import Robot
from gbds.robot.task_space import TaskSpace
from gbds.runs.context import RESOLVED, ROBOT_FACTS, RunContext, TargetSets, construct


class Needy:
    """A component that takes every fact a run supplies.

    Args:
        targets: a target set (M, k) [m].
        task_space: the robot's task space.
        q_home: the home posture (n,).
        n_task: k.
        gain: a parameter of its own.
    """

    def __init__(
        self, targets: np.ndarray, task_space: TaskSpace, q_home: np.ndarray, n_task: int, gain: float = 2.0
    ) -> None:
        self.targets, self.task_space, self.q_home, self.n_task, self.gain = (
            targets,
            task_space,
            q_home,
            n_task,
            gain,
        )


def test_a_component_gets_the_runs_facts_by_the_names_of_its_parameters(coman: Robot) -> None:
    registry: Registry[Needy] = Registry("needy")
    registry.register("needy", Needy)
    section = {"kind": "needy", "targets": "cube27", "gain": 3.0}
    built = construct(registry, "kind", section, RunContext(coman, TargetSets(coman)))
    assert built.gain == 3.0 and built.n_task == coman.n_task and built.task_space is coman.task_space
    assert np.array_equal(built.q_home, coman.home)
    assert np.array_equal(built.targets, target_set("cube27", coman.home_position))
    assert RESOLVED["targets"].default == "grid45" and {"task_space", "q_home", "n_task"} <= set(ROBOT_FACTS)


def test_target_sets_load_each_once_and_read_the_runs_copies(coman: Robot, tmp_path: Path) -> None:
    copy = tmp_path / "copy.csv"
    np.savetxt(copy, [[0.1, 0.2, 0.3]], delimiter=",")
    sets = TargetSets(coman, {"original.csv": copy})
    assert sets("grid45") is sets("grid45") and sets("grid45").shape == (45, 3)
    assert np.array_equal(sets("original.csv"), [[0.1, 0.2, 0.3]])  # the file itself is gone
    with pytest.raises(GbdsError, match="missing.csv"):
        sets("missing.csv")
