"""gbds: a robot learns its own inverse kinematics by exploring.

Online Goal Babbling, Direction Sampling and Noise Scaling on any URDF robot, with Pinocchio as the
kinematics oracle.
"""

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
    XacroError,
)
from gbds.robot import JointInfo, Robot, add_planar_base, load_robot

__version__ = "0.1.0"

__all__ = [
    "CorruptRun",
    "FrameNotFound",
    "GbdsError",
    "InvalidInput",
    "JointInfo",
    "JointNotFound",
    "NameNotFound",
    "NonFiniteError",
    "Robot",
    "RobotFileError",
    "RobotNotFound",
    "RunError",
    "ShapeError",
    "TargetSetNotFound",
    "UnsupportedRobot",
    "XacroError",
    "__version__",
    "add_planar_base",
    "load_robot",
]
