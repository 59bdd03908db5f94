"""The robot layer: where a description comes from, and the reduced Pinocchio model that is the oracle."""

from gbds.robot.descriptions import Description, builtin_robots, example_robots, resolve
from gbds.robot.model import JointInfo, Robot, add_planar_base, load_robot

__all__ = [
    "Description",
    "JointInfo",
    "Robot",
    "add_planar_base",
    "builtin_robots",
    "example_robots",
    "load_robot",
    "resolve",
]
