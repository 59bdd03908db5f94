"""End-effector frames as small triads, for task spaces with orientation: three short segments from the
frame's origin along its x (red), y (green) and z (blue) axes.

A target is drawn along the end-effector axes its task space fixes (:attr:`TaskSpace.frame_axes
<gbds.robot.task_space.TaskSpace.frame_axes>`): a pose task's targets are full frames, an axis task's
(``xyz+x|y|z``) only its tool axis, the one segment of that axis' colour. Many frames go as one
line-segments object (six vertices a frame); a frame that moves (the current answer's, keyed per
animation frame) is one triad at its node's origin. Every triad lies under the scene path
:data:`FRAMES`, which meshcat's controls can hide with one click.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from gbds._typing import FloatArray
from gbds.robot.task_space import TaskSpace
from gbds.viewer._meshcat import meshcat, mg

__all__ = [
    "FRAMES",
    "REACHED_FRAME",
    "TARGET_FRAMES",
    "TRIAD_LENGTH",
    "draw_target_frames",
    "draw_target_triad",
    "draw_triad",
    "frame_pose",
    "target_segments",
]

#: Scene paths: the triads' group, the targets' frames, the frame the current answer reaches.
FRAMES = "frames"
TARGET_FRAMES, REACHED_FRAME = f"{FRAMES}/targets", f"{FRAMES}/reached"
#: The length [m] of a triad's segments.
TRIAD_LENGTH = 0.03
#: The axes' colours, x red, y green, z blue (RGB in [0, 1]).
_AXIS_COLORS = np.eye(3, dtype=np.float32)


def _segments(vis: meshcat.Visualizer, vertices: FloatArray, colors: NDArray[np.float32]) -> None:
    """Set line segments (vertex pairs (2M, 3) [m], their colours (2M, 3)) as the object at ``vis``."""
    vis.set_object(
        mg.LineSegments(
            mg.PointsGeometry(np.asarray(vertices, dtype=np.float32).T, np.asarray(colors, np.float32).T),
            mg.LineBasicMaterial(vertexColors=True),
        )
    )


def target_segments(
    task_space: TaskSpace, X: FloatArray, length: float = TRIAD_LENGTH
) -> tuple[FloatArray, NDArray[np.float32]]:
    """The segments that draw targets' frames.

    Args:
        task_space: the robot's task space (with orientation).
        X: the targets' task vectors (N, k).
        length: the segments' length [m].

    Returns:
        Vertex pairs (2M, 3) [m] (per target of a pose task three, from its position along its rotation's
        columns; of an axis task one, along its tool axis) and their RGB colours (2M, 3).
    """
    origins = np.asarray(X, dtype=np.float64)[:, :3]
    axes = task_space.frame_directions(X)  # (N, axis, xyz)
    colors = _AXIS_COLORS[list(task_space.frame_axes)]
    ends = origins[:, None, :] + length * axes
    starts = np.broadcast_to(origins[:, None, :], ends.shape)
    vertices = np.stack([starts, ends], axis=2).reshape(-1, 3)
    rgb = np.broadcast_to(colors[None, :, None, :], (*ends.shape[:2], 2, 3)).reshape(-1, 3)
    return vertices, rgb


def draw_target_frames(
    vis: meshcat.Visualizer, task_space: TaskSpace, X: FloatArray, length: float = TRIAD_LENGTH
) -> None:
    """Draw targets' frames as one object at ``vis`` (:func:`target_segments`).

    Args:
        vis: the scene node to draw at.
        task_space: the robot's task space (with orientation).
        X: the targets' task vectors (N, k).
        length: the segments' length [m].
    """
    _segments(vis, *target_segments(task_space, X, length))


def draw_triad(
    vis: meshcat.Visualizer, length: float = TRIAD_LENGTH, axes: tuple[int, ...] = (0, 1, 2)
) -> None:
    """Draw one triad at the node's origin, along its axes (placed by the node's position and quaternion).

    Args:
        vis: the scene node to draw at.
        length: the segments' length [m].
        axes: the node's axes drawn (0 x, 1 y, 2 z): all three, or a tool axis alone.
    """
    vertices = np.zeros((2 * len(axes), 3))
    vertices[1::2] = length * np.eye(3)[list(axes)]
    _segments(vis, vertices, np.repeat(_AXIS_COLORS[list(axes)], 2, axis=0))


def draw_target_triad(vis: meshcat.Visualizer, task_space: TaskSpace, length: float = TRIAD_LENGTH) -> None:
    """Draw a target's frame at the node's origin, along the axes its task space fixes (a triad for a
    pose task, the tool axis' segment alone for an axis task), to be placed by
    :meth:`TaskSpace.frame_quaternions <gbds.robot.task_space.TaskSpace.frame_quaternions>`.

    Args:
        vis: the scene node to draw at.
        task_space: the robot's task space (with orientation).
        length: the segments' length [m].
    """
    draw_triad(vis, length, task_space.frame_axes)


def frame_pose(placement: pin.SE3) -> tuple[list[float], list[float]]:
    """A frame's placement as a node's keys.

    Args:
        placement: the frame's placement in the world.

    Returns:
        Its position (3,) [m] and quaternion (x, y, z, w).
    """
    return placement.translation.tolist(), pin.Quaternion(placement.rotation).coeffs().tolist()
