"""The robot layer: where a description comes from, and the reduced Pinocchio model that is the oracle."""

from gbds.robot.collision import CollisionChecker
from gbds.robot.collision_backends import COLLISION_BACKENDS
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_matrix import CollisionMatrix
from gbds.robot.descriptions import Description, builtin_robots, example_robots, resolve
from gbds.robot.home import home_issues, manipulability, suggest_home
from gbds.robot.joints import JointInfo
from gbds.robot.loading import add_planar_base, load_robot
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacle, Obstacles, load_obstacles
from gbds.robot.spec import load_robot_spec
from gbds.robot.task_space import DEFAULT_ORIENTATION_SCALE, TaskSpace
from gbds.robot.task_spaces import TASK_SPACES, task_space
from gbds.robot.urdf_check import check_urdf

__all__ = [
    "COLLISION_BACKENDS",
    "DEFAULT_ORIENTATION_SCALE",
    "TASK_SPACES",
    "CoalBackend",
    "CollisionChecker",
    "CollisionMatrix",
    "Description",
    "JointInfo",
    "Obstacle",
    "Obstacles",
    "Robot",
    "TaskSpace",
    "add_planar_base",
    "builtin_robots",
    "check_urdf",
    "example_robots",
    "home_issues",
    "load_obstacles",
    "load_robot",
    "load_robot_spec",
    "manipulability",
    "resolve",
    "suggest_home",
    "task_space",
]
