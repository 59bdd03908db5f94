"""The robot layer: where a description comes from, and the reduced Pinocchio model that is the oracle."""

from gbds.robot.descriptions import Description, builtin_robots, example_robots, resolve
from gbds.robot.loading import add_planar_base, load_robot
from gbds.robot.model import JointInfo, Robot
from gbds.robot.spec import load_robot_spec

__all__ = [
    "Description",
    "JointInfo",
    "Robot",
    "add_planar_base",
    "builtin_robots",
    "example_robots",
    "load_robot",
    "load_robot_spec",
    "resolve",
]
