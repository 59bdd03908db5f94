"""The exploration layer: what to reach for next. Goal Babbling on given targets, Direction Sampling,
active Direction Sampling with its frontier, learning-progress goals in regions (SAGG-RIAC), and the
target sets. It never sees the learner or the robot."""

from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import (
    EVENT_CUT,
    EVENT_HOME,
    EVENT_NEW_DIRECTION,
    EVENT_NEW_TARGET,
    REACH,
    Explorer,
    Proposal,
)
from gbds.exploration.frontier import Frontier
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.exploration.kernel_explorer import NEED_ROOM, ExplorerKernels, KernelExplorer
from gbds.exploration.progress import LearningProgress
from gbds.exploration.regions import Regions
from gbds.exploration.targets import (
    NAMED_SETS,
    TABLE2_SETS,
    grid,
    load_postures,
    load_targets,
    path,
    target_set,
)

__all__ = [
    "EVENT_CUT",
    "EVENT_HOME",
    "EVENT_NEW_DIRECTION",
    "EVENT_NEW_TARGET",
    "NAMED_SETS",
    "NEED_ROOM",
    "REACH",
    "TABLE2_SETS",
    "ActiveDirectionSampling",
    "DirectionSampling",
    "Explorer",
    "ExplorerKernels",
    "Frontier",
    "GoalBabbling",
    "KernelExplorer",
    "LearningProgress",
    "Proposal",
    "Regions",
    "grid",
    "load_postures",
    "load_targets",
    "path",
    "target_set",
]
