"""The replay of a saved run: :func:`replay` animates a run folder with meshcat, in the browser or as one
standalone HTML file.

It draws what the live view draws (the robot, the discovered positions coloured by time, x* and the arrow
to it, the home position, Goal Babbling's targets) as an animation with meshcat's play/seek controls, and
optionally a workspace behind; for a task space with orientation also the end-effector's frame at each
sample, FK(q), and the frame of x*, as small triads (:mod:`gbds.viewer.frames`), and Goal Babbling's
targets' frames. The robot and Goal Babbling's targets come from the run folder's own copies
(:mod:`gbds.runs.copies`), so a moved run folder replays. The cloud, every m-th sample up to
``max_points``, grows in chunks, each revealed at its frame; it is drawn under the robot, and the first
view frames the robot at home and its reach rather than the cloud. Sized for sharing, a standalone file
holds points as 16-bit grid coordinates and 8-bit colours, the animation's keys as float32 arrays, and
every command gzipped (:func:`gbds.viewer.server.standalone_page`).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray
from gbds.exceptions import GbdsError, InvalidInput
from gbds.exploration.explorer import EVENT_CUT
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacles
from gbds.runs.collisions import run_obstacles
from gbds.runs.copies import load_run_robot, training_targets
from gbds.runs.folder import RunFolder
from gbds.viewer._animation import CompactAnimation, key_posture, serve_until_interrupted, write_page
from gbds.viewer._meshcat import meshcat, mg
from gbds.viewer.frames import (
    FRAMES,
    REACHED_FRAME,
    TARGET_FRAMES,
    draw_target_frames,
    draw_target_triad,
    draw_triad,
    frame_pose,
)
from gbds.viewer.geometry import RobotGeometry
from gbds.viewer.obstacles import draw_obstacles
from gbds.viewer.scene import (
    CLOUD,
    DIRECTION,
    GROUND_TRUTH,
    GROUND_TRUTH_COLOR,
    TARGET,
    Embedding,
    arrow_pose,
    draw_points,
    draw_static_markers,
    frame_camera,
    robot_view,
    time_colors,
)
from gbds.viewer.server import MeshcatServer

__all__ = ["CUT_COLOR", "TARGET_FRAME", "replay"]

#: The colour of the samples whose command a collision cut short: red, which viridis (time) never is.
CUT_COLOR = (1.0, 0.0, 0.0)
#: The scene path of x*'s frame (a task space with orientation).
TARGET_FRAME = f"{FRAMES}/target"


def _robot_of_run(run: RunFolder) -> Robot:
    """The robot of a run folder, from the run's own copy of its description."""
    return load_run_robot(run)


def _training_targets(run: RunFolder, robot: Robot) -> FloatArray | None:
    """Goal Babbling's targets (M, k) [m] of a run (from the run's own copies), else None; a warning,
    and None, when they cannot be read."""
    try:
        return training_targets(run, robot)
    except GbdsError as exc:
        warnings.warn(f"the run's targets are not drawn: {exc}", stacklevel=2)
        return None


def _ground_truth(vis: meshcat.Visualizer, ground_truth: Any, embed: Embedding, size: float) -> None:
    """Draw a workspace mesh (translucent) or points (grey)."""
    import trimesh

    if isinstance(ground_truth, trimesh.Trimesh):
        vertices = np.asarray(ground_truth.vertices, dtype=np.float32)
        faces = np.asarray(ground_truth.faces, dtype=np.uint32)
        vis[GROUND_TRUTH].set_object(
            mg.TriangularMeshGeometry(vertices, faces),
            mg.MeshLambertMaterial(color=GROUND_TRUTH_COLOR, opacity=0.18, transparent=True),
        )
        return
    points = embed(ground_truth)
    draw_points(vis[GROUND_TRUTH], points, np.full(points.shape, 0.6, np.float32), 0.6 * size)


def _frames(n: int, every: int) -> NDArray[np.int64]:
    """Sample indices of the animation's frames: 0, every, 2 every, ..., and the last sample."""
    idx = np.arange(0, n, every, dtype=np.int64)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


def _draw_still(
    vis: meshcat.Visualizer,
    robot: Robot,
    geometry: RobotGeometry,
    targets: FloatArray | None,
    ground_truth: Any,
    size: float,
    frames: bool,
) -> None:
    """Draw the markers, Goal Babbling's targets (M, k) [m] (with ``frames``, their frames as triads) and
    the ground truth; point the camera at the robot at home, from where it and its reach are in view."""
    embed = Embedding(robot)
    targets3 = None if targets is None else embed(targets)
    home = embed(robot.home_position[None, :])[0]
    draw_static_markers(vis, home, targets3, size)
    if frames and targets is not None and len(targets):
        draw_target_frames(vis[TARGET_FRAMES], robot.task_space, targets)
    if ground_truth is not None:
        _ground_truth(vis, ground_truth, embed, size)
    frame_camera(vis, *robot_view(robot, geometry.bounds(robot.to_pinocchio(robot.home))))


def _draw_cloud(
    vis: meshcat.Visualizer,
    x: NDArray[np.float32],
    frames: NDArray[np.int64],
    max_chunks: int,
    max_points: int,
    size: float,
    cut: NDArray[np.bool_],
) -> tuple[NDArray[np.int64], list[str]]:
    """The cloud of x (N, 3) [m]: every m-th sample (m = ceil(N / max_points)), in chunks, chunk j holding
    those up to frame reveal[j], the samples whose command was cut short (``cut`` (N,)) in
    :data:`CUT_COLOR`; returns reveal and the chunks' scene paths."""
    n, n_frames = len(x), len(frames)
    n_chunks = min(n_frames, max_chunks)
    reveal = np.unique(np.round(np.linspace(0, n_frames - 1, n_chunks)).astype(np.int64))
    kept = np.arange(0, n, max(1, math.ceil(n / max_points)))  # at most max_points, over the whole run
    colors = time_colors(kept, n - 1)
    colors[cut[kept]] = CUT_COLOR
    ends = np.searchsorted(kept, frames[reveal], side="right")  # kept[:ends[j]] are up to frame reveal[j]
    shown, chunk_paths = [], []
    lo = 0
    for j, (f, hi) in enumerate(zip(reveal, ends, strict=True)):
        if hi == lo:  # no kept sample in this chunk: its frame's points come with the next chunk
            continue
        path = f"{CLOUD}/{j:04d}"
        # hidden by the animation's first key only: three.js re-applies a key only when its value changes,
        # so a "hidden" property that reached the page after the animation showed the chunk would stay
        draw_points(vis[path], x[kept[lo:hi]], colors[lo:hi], size)
        shown.append(f)
        chunk_paths.append(path)
        lo = hi
    return np.array(shown, dtype=np.int64), chunk_paths


def _animate_robot(
    anim: CompactAnimation,
    vis: meshcat.Visualizer,
    robot: Robot,
    geometry: RobotGeometry,
    frames: NDArray[np.int64],
    samples: tuple[FloatArray, NDArray[np.float32], NDArray[np.float32]],
    star_frames: FloatArray | None,
) -> None:
    """Key every frame: the robot's posture, x* and the arrow to it from the previous position; with
    ``star_frames`` (the orientations of x* at the frames as quaternions (F, 4), a task space with
    orientation) the end-effector's frame FK(q) and x*'s frame.

    samples: q (N, n) and the embedded x, x_star (N, 3) [m].
    """
    q, x, x_star = samples
    for f, s in enumerate(frames):
        with anim.at_frame(vis, f) as frame:
            key_posture(frame, robot, geometry, q[s])
            frame[TARGET].set_property("position", "vector3", x_star[s].astype(np.float64).tolist())
            position, quaternion, scale = arrow_pose(x[max(s - 1, 0)], x_star[s])
            frame[DIRECTION].set_property("position", "vector3", position)
            frame[DIRECTION].set_property("quaternion", "quaternion", quaternion)
            frame[DIRECTION].set_property("scale", "vector3", scale)
            if star_frames is not None:
                position, quaternion = frame_pose(robot.placement(q[s]))
                frame[REACHED_FRAME].set_property("position", "vector3", position)
                frame[REACHED_FRAME].set_property("quaternion", "quaternion", quaternion)
                frame[TARGET_FRAME].set_property("position", "vector3", x_star[s].astype(np.float64).tolist())
                frame[TARGET_FRAME].set_property("quaternion", "quaternion", star_frames[f].tolist())


def _animate_cloud(
    anim: CompactAnimation,
    vis: meshcat.Visualizer,
    chunk_paths: list[str],
    reveal: NDArray[np.int64],
    last: int,
) -> None:
    """Key the chunks' visibility: hidden until their frame in ``reveal``, shown to the ``last`` frame."""
    for path, f in zip(chunk_paths, reveal, strict=True):
        if f == 0:
            continue
        # keys at the start and the end too: every clip lasts the whole animation
        for key, visible in ((0, False), (int(f), True), (last, True)):
            with anim.at_frame(vis, key) as frame:
                frame[path].set_property("visible", "boolean", visible)


def _build_replay(
    vis: meshcat.Visualizer,
    run: RunFolder,
    every: int | None,
    ground_truth: Any,
    show_targets: bool,
    fps: float,
    max_points: int,
    max_chunks: int,
    point_size: float,
    kind: str,
    obstacles: Obstacles | None,
    show_frames: bool,
) -> None:
    if (every is not None and every < 1) or not fps > 0 or max_points < 1 or max_chunks < 2:
        raise InvalidInput(
            f"need every >= 1, fps > 0, max_points >= 1, max_chunks >= 2; got {every}, {fps}, {max_points}, "
            f"{max_chunks}"
        )
    robot = _robot_of_run(run)
    samples = run.samples()
    n = len(samples["weight"])
    every = every or max(1, math.ceil(n / 300))
    embed = Embedding(robot)
    x = embed(samples["x"])
    x_star = embed(samples["x_star"])
    q = np.asarray(samples["q"], dtype=np.float64)
    frames = _frames(n, every)

    geometry = RobotGeometry(robot, kind)
    geometry.load(vis)
    geometry.display(robot.to_pinocchio(q[0]))
    obstacles = obstacles if obstacles is not None else run_obstacles(run)
    if obstacles is not None:
        draw_obstacles(vis, obstacles)
    targets = _training_targets(run, robot) if show_targets else None
    triads = show_frames and bool(robot.task_space.frame_axes)
    _draw_still(vis, robot, geometry, targets, ground_truth, point_size, triads)
    cut = (samples["event"] & EVENT_CUT) != 0
    reveal, chunk_paths = _draw_cloud(vis, x, frames, max_chunks, max_points, point_size, cut)

    anim = CompactAnimation(default_framerate=fps)
    star_frames = None
    if triads:
        draw_triad(vis[REACHED_FRAME])
        draw_target_triad(vis[TARGET_FRAME], robot.task_space)
        star_frames = robot.task_space.frame_quaternions(samples["x_star"][frames])
    _animate_robot(anim, vis, robot, geometry, frames, (q, x, x_star), star_frames)
    _animate_cloud(anim, vis, chunk_paths, reveal, len(frames) - 1)
    if len(frames) > 1:  # a single frame is a still: three.js chokes on clips of no duration
        vis.set_animation(anim, play=True, repetitions=1)


def replay(
    run_dir: str | Path,
    html: str | Path | None = None,
    every: int | None = None,
    ground_truth: Any = None,
    show_targets: bool = True,
    *,
    fps: float = 30.0,
    max_points: int = 200_000,
    max_chunks: int = 48,
    point_size: float = 0.012,
    port: int | None = None,
    geometry: str = "visual",
    obstacles: Obstacles | None = None,
    show_frames: bool = True,
) -> Path | None:
    """Animate a saved run with meshcat.

    The animation shows the robot's postures, the growing point cloud (coloured by time; the samples whose
    command a collision cut short in red), x* and the arrow to it, the home position and Goal Babbling's
    targets, with meshcat's play/seek controls (Animations folder of the menu).
    With ``html``, it is written to one standalone HTML file (meshcat's JavaScript inlined; works offline
    from file://). Without, it is served on 127.0.0.1, the URL printed to stderr, until Ctrl-C.

    Args:
        run_dir: The run folder.
        html: The HTML file to write, or None to serve.
        every: Samples per animation frame (default: about 300 frames).
        ground_truth: A workspace drawn behind: a ``trimesh.Trimesh`` (translucent) or points (M, 3) or
            (M, k) [m] (grey).
        show_targets: Draw Goal Babbling's targets (``config["explorer"]["targets"]``, else the run's
            copy of the set ``config["targets"]``).
        fps: Animation frames per second [Hz].
        max_points: Points of the cloud at most: every m-th sample of the N, m = ceil(N / max_points), so
            that the cloud spans the whole run and the HTML file stays small (9 bytes a point).
        max_chunks: Steps in which the cloud grows (>= 2).
        point_size: Point size [m].
        port: The web port when serving (default: the first free of 7000-7009, else any free one).
        geometry: The robot drawn by its ``"visual"`` or its ``"collision"`` geometry.
        obstacles: Obstacles and a floor drawn in the scene (:func:`gbds.robot.obstacles.load_obstacles`);
            None: those of the run's copy, for a run explored with collisions "all".
        show_frames: for a task space with orientation, draw the end-effector's frame at each sample (FK(q)),
            x*'s frame and Goal Babbling's targets' frames as small triads (x red, y green, z blue, 3 cm);
            False: none of them.

    Returns:
        The HTML file's path, or None once serving ended with Ctrl-C.

    Raises:
        RunError: ``run_dir`` is not a run folder, or its config names no robot (``CorruptRun``: the
            run's copy of its robot is missing or changed).
        InvalidInput: ``every``, ``fps``, ``max_points`` or ``max_chunks`` out of range, or an unknown
            geometry.
        ViewerError: The server did not start, or the HTML file cannot be written.
    """
    run = RunFolder.open(run_dir)
    with MeshcatServer(port=port if html is None else 0) as server:
        _build_replay(
            server.visualizer(),
            run,
            every,
            ground_truth,
            show_targets,
            fps,
            max_points,
            max_chunks,
            point_size,
            geometry,
            obstacles,
            show_frames,
        )
        if html is not None:
            return write_page(server, html, f"gbds replay: {run.path.name}")
        serve_until_interrupted(server, f"replay of {run.path}")
        return None
