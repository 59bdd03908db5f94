"""The postures a lab would command: :func:`show_solutions` moves the robot through the learned inverse's
answers to a target set (a line, a circle, a grid) in meshcat, one frame per target.

Every target is drawn as a point, green where its answer reached it and red where not; the current
target carries the marker of x*, and the robot stands in the answer's posture. For a task space with
orientation every target's frame is a small triad (:mod:`gbds.viewer.frames`), and so is the frame the
current answer reaches, FK(q), which moves with the robot. Served in the browser
until Ctrl-C, or written as one standalone HTML file, like the replay of a run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._validation import as_matrix
from gbds.exceptions import InvalidInput, ShapeError
from gbds.ik.solution import IKSolution
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacles
from gbds.viewer._animation import CompactAnimation, key_posture, serve_until_interrupted, write_page
from gbds.viewer._meshcat import meshcat
from gbds.viewer.frames import REACHED_FRAME, TARGET_FRAMES, draw_target_frames, draw_triad, frame_pose
from gbds.viewer.geometry import RobotGeometry
from gbds.viewer.obstacles import draw_obstacles
from gbds.viewer.scene import (
    TARGET,
    TARGETS,
    Embedding,
    draw_points,
    draw_sphere,
    frame_camera,
    rgb,
    robot_view,
)
from gbds.viewer.server import MeshcatServer

__all__ = ["CURRENT_COLOR", "REACHED_COLOR", "UNREACHED_COLOR", "show_solutions"]

#: Colours 0xRRGGBB of the targets whose answers reached them, of the others, and of the current one.
REACHED_COLOR, UNREACHED_COLOR, CURRENT_COLOR = 0x2CA02C, 0xD62728, 0xFF7F0E


def _target_colors(reached: NDArray[np.bool_]) -> NDArray[np.float32]:
    """(M, 3) RGB in [0, 1]: green where reached, red where not."""
    return np.where(reached[:, None], rgb(REACHED_COLOR), rgb(UNREACHED_COLOR)).astype(np.float32)


def _build_solutions(
    vis: meshcat.Visualizer,
    robot: Robot,
    targets: ArrayLike,
    solution: IKSolution,
    fps: float,
    point_size: float,
    kind: str,
    obstacles: Obstacles | None,
    show_frames: bool,
) -> None:
    """Draw the targets and key one frame per target: the robot in its answer, x* on the target (and
    for a task space with orientation, ``show_frames`` True, the targets' frames and the frame reached).

    Args:
        vis: the scene's root (a meshcat visualizer).
        robot: the robot the answers are for.
        targets: the targets (M, k) [m].
        solution: the batch answer to them (``LearnedIK.solve``).
        fps: frames (targets) per second [Hz], > 0.
        point_size: the targets' point size [m], > 0.
        kind: the robot drawn by its ``"visual"`` or its ``"collision"`` geometry.
        obstacles: obstacles and a floor drawn in the scene.
        show_frames: draw the targets' and the answers' frames as triads (task spaces with orientation).

    Returns:
        Nothing: the scene holds the drawing and its animation.
    """
    X = as_matrix(targets, robot.n_task, "targets")
    Q = np.asarray(solution.q, dtype=np.float64)
    if Q.ndim != 2 or len(Q) != len(X):
        raise ShapeError(f"the solution must hold one posture per target: {np.shape(Q)} for {len(X)} targets")
    if not fps > 0 or not point_size > 0:
        raise InvalidInput(f"need fps > 0 and point_size > 0, got {fps} and {point_size}")
    embed = Embedding(robot)
    X3 = embed(X)
    geometry = RobotGeometry(robot, kind)
    geometry.load(vis)
    geometry.display(robot.to_pinocchio(Q[0]))
    if obstacles is not None:
        draw_obstacles(vis, obstacles)
    draw_points(vis[TARGETS], X3, _target_colors(np.asarray(solution.reached, dtype=bool)), point_size)
    draw_sphere(vis[TARGET], 2.0 * point_size, CURRENT_COLOR)
    frame_camera(vis, *robot_view(robot, geometry.bounds(robot.to_pinocchio(robot.home))))
    triads = show_frames and bool(robot.task_space.frame_axes)
    if triads:
        draw_target_frames(vis[TARGET_FRAMES], robot.task_space, X)
        draw_triad(vis[REACHED_FRAME])
        vis[REACHED_FRAME].set_transform(robot.placement(Q[0]).homogeneous)
    anim = CompactAnimation(default_framerate=fps)
    for f, q in enumerate(Q):
        with anim.at_frame(vis, f) as frame:
            key_posture(frame, robot, geometry, q)
            frame[TARGET].set_property("position", "vector3", X3[f].astype(np.float64).tolist())
            if triads:
                position, quaternion = frame_pose(robot.placement(q))
                frame[REACHED_FRAME].set_property("position", "vector3", position)
                frame[REACHED_FRAME].set_property("quaternion", "quaternion", quaternion)
    if len(Q) > 1:  # a single frame is a still: three.js chokes on clips of no duration
        vis.set_animation(anim, play=True, repetitions=1)


def show_solutions(
    robot: Robot,
    targets: ArrayLike,
    solution: IKSolution,
    html: str | Path | None = None,
    *,
    fps: float = 10.0,
    point_size: float = 0.012,
    port: int | None = None,
    geometry: str = "visual",
    obstacles: Obstacles | None = None,
    show_frames: bool = True,
) -> Path | None:
    """Move the robot through the answers to a target set in meshcat (played once, with play/seek controls).

    Args:
        robot: the robot the answers are for.
        targets: the targets (M, k): task vectors.
        solution: the batch answer to them (``LearnedIK.solve``).
        html: the HTML file to write, or None to serve on 127.0.0.1 until Ctrl-C.
        fps: targets shown per second [Hz].
        point_size: the targets' point size [m].
        port: the web port when serving (default: the first free of 7000-7009, else any free one).
        geometry: the robot drawn by its ``"visual"`` or its ``"collision"`` geometry.
        obstacles: obstacles and a floor drawn in the scene (:func:`gbds.robot.obstacles.load_obstacles`).
        show_frames: for a task space with orientation, draw every target's frame and the frame each answer
            reaches as small triads (x red, y green, z blue, 3 cm); False: neither.

    Returns:
        The HTML file's path, or None once serving ended with Ctrl-C.

    Raises:
        ShapeError: the solution does not hold one posture per target.
        InvalidInput: ``fps`` or ``point_size`` not positive, or an unknown geometry.
        ViewerError: the server did not start, or the HTML file cannot be written.
    """
    with MeshcatServer(port=port if html is None else 0) as server:
        _build_solutions(
            server.visualizer(), robot, targets, solution, fps, point_size, geometry, obstacles, show_frames
        )
        if html is not None:
            return write_page(server, html, f"gbds ik: {robot.name}, {len(solution.q)} targets")
        serve_until_interrupted(server, f"the answers for {robot.name}")
        return None
