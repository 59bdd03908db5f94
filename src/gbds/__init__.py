"""gbds: a robot learns its own inverse kinematics by exploring.

Online Goal Babbling, Direction Sampling and Noise Scaling on any URDF robot, with Pinocchio as the
kinematics oracle.
"""

from gbds.evaluate import Evaluation, evaluate_model, reaching_errors
from gbds.exceptions import (
    CorruptRun,
    FrameNotFound,
    GbdsError,
    InvalidInput,
    JointNotFound,
    NameNotFound,
    NonFiniteError,
    RobotFileError,
    RobotNotFound,
    RunError,
    ShapeError,
    TargetSetNotFound,
    UnsupportedRobot,
    ViewerError,
    XacroError,
)
from gbds.explorers import ActiveDirectionSampling, DirectionSampling, Explorer, GoalBabbling, Proposal
from gbds.frontier import Frontier
from gbds.learner import InverseModel, LocalLinearMap
from gbds.noise import ExplorationNoise
from gbds.report import evaluate_run
from gbds.robot import JointInfo, Robot, add_planar_base, load_robot
from gbds.run import RunConfig, RunResult, explore, resume
from gbds.store import RunFolder
from gbds.targets import grid, load_targets, target_set
from gbds.voxels import OccupancyGrid, coverage, voxel_volume
from gbds.workspace import AlphaShape, alpha_volume, hull_volume, motor_babbling

__version__ = "0.1.0"

__all__ = [
    "ActiveDirectionSampling",
    "AlphaShape",
    "CorruptRun",
    "DirectionSampling",
    "Evaluation",
    "ExplorationNoise",
    "Explorer",
    "FrameNotFound",
    "Frontier",
    "GbdsError",
    "GoalBabbling",
    "InvalidInput",
    "InverseModel",
    "JointInfo",
    "JointNotFound",
    "LocalLinearMap",
    "NameNotFound",
    "NonFiniteError",
    "OccupancyGrid",
    "Proposal",
    "Robot",
    "RobotFileError",
    "RobotNotFound",
    "RunConfig",
    "RunError",
    "RunFolder",
    "RunResult",
    "ShapeError",
    "TargetSetNotFound",
    "UnsupportedRobot",
    "ViewerError",
    "XacroError",
    "__version__",
    "add_planar_base",
    "alpha_volume",
    "coverage",
    "evaluate_model",
    "evaluate_run",
    "explore",
    "grid",
    "hull_volume",
    "load_robot",
    "load_targets",
    "motor_babbling",
    "reaching_errors",
    "resume",
    "target_set",
    "voxel_volume",
]
