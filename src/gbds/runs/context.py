"""What a run supplies to its components' constructors besides their config section, by parameter name.

A registered component (an explorer, a learner) is built from its config section and the run's context:
a constructor parameter named as one of :data:`ROBOT_FACTS` (``task_space``, ``q_home``, ``n_task``, ...)
gets that fact of the run's robot and is never part of the config; one named as one of :data:`RESOLVED`
(``targets``) is a plain value in the config (a target set's name or file) that the run turns into what the
constructor takes (the targets (M, k) [m]); every other parameter is the section's value. So a new
component declares what it needs by its parameters' names, and no builder function is written per
component.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from operator import attrgetter
from pathlib import Path
from typing import Any, TypeVar

from gbds._registry import Registry
from gbds._typing import FloatArray
from gbds.exploration.targets import load_targets
from gbds.robot.model import Robot

__all__ = ["RESOLVED", "ROBOT_FACTS", "Resolved", "RunContext", "TargetSets", "construct"]

T = TypeVar("T")

#: Constructor parameters that a run supplies from its robot, by name.
ROBOT_FACTS: dict[str, Callable[[Robot], Any]] = {
    "robot": lambda robot: robot,
    "task_space": attrgetter("task_space"),
    "q_home": attrgetter("home"),
    "x_home": attrgetter("home_position"),
    "n_joints": attrgetter("n_joints"),
    "n_task": attrgetter("n_task"),
    "lower": attrgetter("lower"),
    "upper": attrgetter("upper"),
}


class TargetSets:
    """Target sets of one robot by name or file, each loaded once (Goal Babbling's targets are usually
    the learning curve's too).

    Args:
        robot: the robot the named sets are placed around.
        files: files to read instead of the ones named, by the name the config gives them (a run
            folder's copies).
    """

    def __init__(self, robot: Robot, files: Mapping[str, Path] | None = None) -> None:
        self.robot = robot
        self.files = dict(files or {})
        self._loaded: dict[str, FloatArray] = {}

    def __call__(self, spec: str) -> FloatArray:
        """The targets of ``spec``.

        Args:
            spec: a target set's name or file, as the config gives it.

        Returns:
            The targets (N, k) [m].
        """
        if spec not in self._loaded:
            self._loaded[spec] = load_targets(self.files.get(spec, spec), self.robot)
        return self._loaded[spec]


@dataclass(frozen=True)
class Resolved:
    """A constructor parameter whose config value the run resolves into what the constructor takes.

    Attributes:
        default: its value in a config that does not give it.
        help: what the config's value is, for the options' help.
        resolve: the constructor's argument, from the run's context and the config's value.
    """

    default: Any
    help: str
    resolve: Callable[[RunContext, Any], Any]


@dataclass(frozen=True)
class RunContext:
    """What a run supplies to constructors: its robot's facts and its target sets.

    Attributes:
        robot: the run's robot.
        targets: its target sets.
    """

    robot: Robot
    targets: TargetSets

    def argument(self, name: str, section: Mapping[str, Any]) -> Any:
        """The value of one constructor parameter.

        Args:
            name: the parameter.
            section: the component's config section (complete: every parameter it configures).

        Returns:
            The robot's fact, the resolved config value, or the config value.
        """
        if name in ROBOT_FACTS:
            return ROBOT_FACTS[name](self.robot)
        if name in RESOLVED:
            return RESOLVED[name].resolve(self, section[name])
        return section[name]


#: Constructor parameters given in the config as names that the run resolves, by name.
RESOLVED = {
    "targets": Resolved(
        "grid45", "a named set (grid45, ...) or a CSV/.npy file", lambda context, spec: context.targets(spec)
    )
}


def construct(registry: Registry[T], key: str, section: Mapping[str, Any], context: RunContext) -> T:
    """A component built from its config section and the run's context.

    Args:
        registry: the role's registry.
        key: the section's entry naming the component (``"method"``, ``"kind"``).
        section: the component's config section, complete.
        context: what the run supplies.

    Returns:
        The component.
    """
    name = section[key]
    arguments = {p: context.argument(p, section) for p in registry.parameters(name)}
    return registry[name](**arguments)
