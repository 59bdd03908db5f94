"""The explorers by the name ``--method`` takes, the role's registry (:class:`~gbds._registry.Registry`).

An explorer's parameters are its constructor's: those named as the run's robot facts (``task_space``) or
resolved by the run (``targets``, a target set's name in the config) come from the run
(:mod:`gbds.runs.context`), every other one is a key of the config's ``explorer`` section, its default the
constructor's. An installed package adds explorers through entry points of the group ``gbds.explorers``.
"""

from __future__ import annotations

from gbds._registry import Registry
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import Explorer
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.exploration.progress import LearningProgress

__all__ = ["DEFAULT_EXPLORER", "EXPLORERS"]

#: Explorers by their name (``config.json``'s ``explorer.method``, ``gbds explore --method``).
EXPLORERS: Registry[Explorer] = Registry("explorer", group="gbds.explorers")
EXPLORERS.register("gb", GoalBabbling)
EXPLORERS.register("ds", DirectionSampling)
EXPLORERS.register("active", ActiveDirectionSampling)
EXPLORERS.register("progress", LearningProgress)
#: The explorer of a run whose config does not name one.
DEFAULT_EXPLORER = "ds"
