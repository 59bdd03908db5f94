"""The viewer layer: meshcat in a browser. The server, the robot's geometry, scene primitives, the live
view of a running exploration, the replay of a run folder and the view of the learned inverse's answers.
It reads runs, never the loop."""

from gbds.exceptions import ViewerError
from gbds.viewer.geometry import RobotGeometry
from gbds.viewer.live import LiveView
from gbds.viewer.replay import replay
from gbds.viewer.server import MeshcatServer
from gbds.viewer.solutions import show_solutions

__all__ = ["LiveView", "MeshcatServer", "RobotGeometry", "ViewerError", "replay", "show_solutions"]
