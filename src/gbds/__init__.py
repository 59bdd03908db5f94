"""gbds: a robot learns its own inverse kinematics by exploring.

Online Goal Babbling, Direction Sampling and Noise Scaling on any URDF robot, with Pinocchio as the
kinematics oracle.
"""

from gbds._version import __version__
from gbds.analysis.alpha_shape import AlphaShape, alpha_volume, hull_volume
from gbds.analysis.errors import Evaluation, evaluate_model
from gbds.analysis.ground_truth import TRUTH_SEED, ground_truth_points, motor_babbling
from gbds.analysis.report import evaluate_run
from gbds.exceptions import (
    AmbiguousEndEffector,
    CorruptRun,
    DiskFull,
    ForeignFile,
    FrameNotFound,
    GbdsError,
    GbdsWarning,
    InvalidInput,
    JointNotFound,
    ModelFileError,
    NameNotFound,
    NonFiniteError,
    ObstacleFileError,
    RobotFileError,
    RobotNotFound,
    RunError,
    RunLocked,
    ShapeError,
    TargetSetNotFound,
    UnsafeXacro,
    UnsupportedRobot,
    ViewerError,
    WriteError,
    XacroError,
)
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import Explorer, Proposal
from gbds.exploration.frontier import Frontier
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.exploration.kernel_explorer import ExplorerKernels, KernelExplorer
from gbds.exploration.progress import LearningProgress
from gbds.exploration.targets import grid, load_targets, target_set
from gbds.ik.region import ExploredRegion
from gbds.ik.solution import IKSolution
from gbds.ik.solver import LearnedIK
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import FastInverseModel, InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.robot.collision import CollisionChecker
from gbds.robot.collision_backends import COLLISION_BACKENDS
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_geometric import GeometricBackend
from gbds.robot.collision_matrix import CollisionMatrix
from gbds.robot.joints import JointInfo
from gbds.robot.loading import add_planar_base, load_robot
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacles, load_obstacles
from gbds.robot.task_space import TaskSpace
from gbds.runs.config import RunConfig
from gbds.runs.evaluation import reaching_errors
from gbds.runs.folder import RunFolder
from gbds.runs.run import RunResult, explore, resume
from gbds.voxels import coverage, voxel_volume

__all__ = [
    "COLLISION_BACKENDS",
    "TRUTH_SEED",
    "ActiveDirectionSampling",
    "AlphaShape",
    "AmbiguousEndEffector",
    "CoalBackend",
    "CollisionChecker",
    "CollisionMatrix",
    "CorruptRun",
    "DirectionSampling",
    "DiskFull",
    "Evaluation",
    "ExplorationNoise",
    "ExploredRegion",
    "Explorer",
    "ExplorerKernels",
    "FastInverseModel",
    "ForeignFile",
    "FrameNotFound",
    "Frontier",
    "GbdsError",
    "GbdsWarning",
    "GeometricBackend",
    "GoalBabbling",
    "IKSolution",
    "InvalidInput",
    "InverseModel",
    "JointInfo",
    "JointNotFound",
    "KernelExplorer",
    "LearnedIK",
    "LearningProgress",
    "LocalLinearMap",
    "ModelFileError",
    "NameNotFound",
    "NonFiniteError",
    "ObstacleFileError",
    "Obstacles",
    "Proposal",
    "Robot",
    "RobotFileError",
    "RobotNotFound",
    "RunConfig",
    "RunError",
    "RunFolder",
    "RunLocked",
    "RunResult",
    "ShapeError",
    "TargetSetNotFound",
    "TaskSpace",
    "UnsafeXacro",
    "UnsupportedRobot",
    "ViewerError",
    "WriteError",
    "XacroError",
    "__version__",
    "add_planar_base",
    "alpha_volume",
    "coverage",
    "evaluate_model",
    "evaluate_run",
    "explore",
    "grid",
    "ground_truth_points",
    "hull_volume",
    "load_obstacles",
    "load_robot",
    "load_targets",
    "motor_babbling",
    "reaching_errors",
    "resume",
    "target_set",
    "voxel_volume",
]
