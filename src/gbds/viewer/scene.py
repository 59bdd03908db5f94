"""The scene primitives shared by the live view and the replay: scene paths, colours, points, spheres,
the arrow to x*, the camera, the static markers, the growing point cloud and the embedding of task
positions in 3D.

Positions [m] are drawn in the world frame; task spaces of fewer than three axes are drawn in 3D with the
missing coordinates of the end-effector at home. Samples are coloured by time (viridis: early dark, late
yellow).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from matplotlib import colormaps
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray
from gbds.exceptions import ShapeError
from gbds.robot.model import Robot
from gbds.viewer._meshcat import meshcat, mg, mtf

__all__ = [
    "CLOUD",
    "DIRECTION",
    "GROUND_TRUTH",
    "GROUND_TRUTH_COLOR",
    "HOME",
    "ROBOT",
    "TARGET",
    "TARGETS",
    "Cloud",
    "Embedding",
    "arrow_matrix",
    "arrow_pose",
    "draw_points",
    "draw_sphere",
    "draw_static_markers",
    "frame_camera",
    "rgb",
    "time_colors",
    "workspace_box",
]

#: Scene paths under meshcat's root ``/meshcat``.
ROBOT, CLOUD, TARGET, DIRECTION, HOME, TARGETS, GROUND_TRUTH = (
    "robot",
    "cloud",
    "target",
    "direction",
    "home",
    "targets",
    "ground_truth",
)
#: Colours 0xRRGGBB of x*, the arrow to it, the home position, Goal Babbling's targets, the ground truth.
TARGET_COLOR, DIRECTION_COLOR, HOME_COLOR, TARGETS_COLOR = 0xD62728, 0xFF7F0E, 0x2CA02C, 0xE377C2
GROUND_TRUTH_COLOR = 0x808080


class Embedding:
    """Task positions (N, k) -> world positions (N, 3): missing axes take the end-effector's at home.

    Args:
        robot: The robot whose task axes and home posture q_home define the embedding.
    """

    def __init__(self, robot: Robot) -> None:
        self.axes = ["xyz".index(a) for a in robot.task_axes]
        self.fill = np.asarray(robot.placement(robot.home).translation, dtype=np.float64)

    def __call__(self, x: ArrayLike) -> NDArray[np.float32]:
        """Embed task positions.

        Args:
            x: Task positions (N, k) [m], or world positions (N, 3) [m] (taken as they are).

        Returns:
            World positions (N, 3) [m], float32.

        Raises:
            ShapeError: ``x`` is not (N, k) nor (N, 3).
        """
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] not in (len(self.axes), 3):
            raise ShapeError(f"positions must have shape (N, {len(self.axes)}) or (N, 3), got {x.shape}")
        if x.shape[1] == 3:
            return x.astype(np.float32)
        out = np.tile(self.fill, (len(x), 1))
        out[:, self.axes] = x
        return out.astype(np.float32)


def time_colors(index: NDArray[Any], span: float) -> NDArray[np.float32]:
    """Viridis colours of sample indices.

    Args:
        index: Sample indices (N,).
        span: The index drawn yellow (and every later one); 0 is dark violet.

    Returns:
        RGB colours (N, 3) in [0, 1].
    """
    u = np.clip(np.asarray(index, dtype=np.float64) / max(span, 1.0), 0.0, 1.0)
    return np.asarray(colormaps["viridis"](u)[:, :3], dtype=np.float32)


def draw_points(
    vis: meshcat.Visualizer, position: NDArray[np.float32], color: NDArray[np.float32], size: float
) -> None:
    """Set a point cloud as the object at ``vis``.

    Args:
        vis: The scene node to draw at.
        position: Points (N, 3) [m].
        color: Their RGB colours (N, 3) in [0, 1].
        size: Point size [m].
    """
    # (3, N) Fortran-ordered is what meshcat packs point by point
    vis.set_object(
        mg.PointsGeometry(np.asarray(position, dtype=np.float32).T, np.asarray(color, dtype=np.float32).T),
        mg.PointsMaterial(size=size),
    )


def rgb(color: int) -> NDArray[np.float32]:
    """A colour as floats.

    Args:
        color: 0xRRGGBB.

    Returns:
        (3,) red, green, blue in [0, 1].
    """
    return np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], np.float32) / np.float32(255)


def draw_sphere(vis: meshcat.Visualizer, radius: float, color: int, opacity: float = 1.0) -> None:
    """Set a sphere at the node's origin as the object at ``vis``.

    Args:
        vis: The scene node to draw at.
        radius: Radius [m].
        color: 0xRRGGBB.
        opacity: In [0, 1]; below 1 the sphere is transparent.
    """
    vis.set_object(
        mg.Sphere(radius), mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1.0)
    )


def arrow_pose(start: FloatArray, end: FloatArray) -> tuple[list[float], list[float], list[float]]:
    """The pose that stretches meshcat's unit cylinder (along y, centred) from ``start`` to ``end``.

    Args:
        start: The arrow's tail (3,) [m].
        end: Its head (3,) [m].

    Returns:
        Position (3,) [m], quaternion (x, y, z, w) and scale (3,); a flat cylinder at ``start`` when the
        two points coincide.
    """
    v = np.asarray(end, dtype=np.float64) - np.asarray(start, dtype=np.float64)
    length = float(np.linalg.norm(v))
    if length < 1e-9:
        return (np.asarray(start, dtype=np.float64).tolist(), [0.0, 0.0, 0.0, 1.0], [1.0, 1e-6, 1.0])
    q = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), v / length).coeffs()
    middle = (np.asarray(start, dtype=np.float64) + v / 2).tolist()
    return middle, q.tolist(), [1.0, length, 1.0]


def arrow_matrix(start: FloatArray, end: FloatArray) -> FloatArray:
    """:func:`arrow_pose` as one transform.

    Args:
        start: The arrow's tail (3,) [m].
        end: Its head (3,) [m].

    Returns:
        The homogeneous transform (4, 4), rotation and scale in its upper left block.
    """
    position, (x, y, z, w), scale = arrow_pose(start, end)
    T = mtf.quaternion_matrix([w, x, y, z])
    T[:3, :3] = T[:3, :3] * np.asarray(scale)
    T[:3, 3] = position
    return np.asarray(T)


def frame_camera(vis: meshcat.Visualizer, lo: FloatArray, hi: FloatArray) -> None:
    """Point the camera at a box from the front, the side and above.

    Args:
        vis: The scene's root.
        lo: The box's lower corner (3,) [m].
        hi: Its upper corner (3,) [m].
    """
    centre = (np.asarray(lo) + np.asarray(hi)) / 2
    size = max(float(np.max(np.asarray(hi) - np.asarray(lo))), 0.3)
    ox, oy, oz = size * np.array([0.7, 0.55, 0.4])
    vis["/Cameras/default"].set_transform(mtf.translation_matrix(centre))
    # the camera sits in meshcat's y-up frame (a +90 deg turn about x): world (x, y, z) is (x, z, -y) there
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(ox), float(oz), float(-oy)])


def draw_static_markers(
    vis: meshcat.Visualizer, home: NDArray[np.float32], targets: NDArray[np.float32] | None, size: float
) -> None:
    """Draw the home position, the marker of x*, the arrow to it and Goal Babbling's targets.

    Args:
        vis: The scene's root.
        home: The end-effector's position at home (3,) [m].
        targets: Goal Babbling's targets (M, 3) [m], or None.
        size: The point size [m] the markers are scaled by.
    """
    draw_sphere(vis[HOME], 2.5 * size, HOME_COLOR)
    vis[HOME].set_transform(mtf.translation_matrix(home))
    draw_sphere(vis[TARGET], 2.0 * size, TARGET_COLOR)
    vis[DIRECTION].set_object(mg.Cylinder(1.0, 0.35 * size), mg.MeshLambertMaterial(color=DIRECTION_COLOR))
    if targets is not None and len(targets):
        vis[TARGETS].set_object(
            mg.PointsGeometry(targets.T, np.tile(rgb(TARGETS_COLOR)[:, None], len(targets))),
            mg.PointsMaterial(size=3.0 * size),
        )


def workspace_box(robot: Robot, embed: Embedding) -> tuple[FloatArray, FloatArray]:
    """A box around the robot's workspace, for the camera.

    Args:
        robot: The robot.
        embed: Its embedding of task positions in 3D.

    Returns:
        Lower and upper corners (3,), (3,) [m] of the end-effector positions at 2000 random configurations
        (seed 0) and at home.
    """
    # fk, not fk_batch: a fresh process would spend longer loading fk_batch's compiled code
    x = embed(np.array([robot.fk(q) for q in robot.sample(2000, np.random.default_rng(0))]))
    x = np.vstack([x, embed(robot.home_position[None, :])])
    return x.min(axis=0).astype(np.float64), x.max(axis=0).astype(np.float64)


class Cloud:
    """A growing point cloud sent in increments under ``CLOUD``.

    Increments are merged FANOUT at a time, so that the scene holds O(log N) objects and each point is
    re-sent a few times; merged objects stop growing at ``max_chunk`` points.

    Args:
        vis: The scene's root.
        size: Point size [m].
        max_chunk: Points of an object beyond which it is never merged again.
    """

    FANOUT = 8

    def __init__(self, vis: meshcat.Visualizer, size: float, max_chunk: int = 200_000) -> None:
        self.vis, self.size, self.max_chunk = vis, size, max_chunk
        self.levels: list[list[tuple[str, NDArray[np.float32], NDArray[np.float32]]]] = []
        self.count = 0

    def add(self, position: NDArray[np.float32], color: NDArray[np.float32]) -> None:
        """Append points.

        Args:
            position: Points (N, 3) [m].
            color: Their RGB colours (N, 3) in [0, 1].
        """
        if len(position):
            self._push(0, position, color)

    def _push(self, level: int, position: NDArray[np.float32], color: NDArray[np.float32]) -> None:
        name = f"{CLOUD}/{level}-{self.count}"
        self.count += 1
        draw_points(self.vis[name], position, color, self.size)
        if len(position) >= self.max_chunk:
            return  # frozen: never merged again
        while len(self.levels) <= level:
            self.levels.append([])
        items = self.levels[level]
        items.append((name, position, color))
        if len(items) == self.FANOUT:
            self.levels[level] = []
            # the merged object first, then the parts: the cloud never flickers
            self._push(
                level + 1, np.concatenate([p for _, p, _ in items]), np.concatenate([c for _, _, c in items])
            )
            for old, _, _ in items:
                self.vis[old].delete()
