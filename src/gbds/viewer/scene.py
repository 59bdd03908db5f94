"""The scene primitives shared by the live view and the replay: scene paths, colours, points, spheres,
the arrow to x*, the camera, the static markers, the growing point cloud and the embedding of task
positions in 3D.

Positions [m] are drawn in the world frame; task spaces of fewer than three axes are drawn in 3D with the
missing coordinates of the end-effector at home. Samples are coloured by time (viridis: early dark, late
yellow).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pinocchio as pin
from matplotlib import colormaps
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray
from gbds.exceptions import ShapeError
from gbds.robot.model import Robot
from gbds.viewer._meshcat import meshcat, mg, mtf, umsgpack

__all__ = [
    "CAMERA_DIRECTION",
    "CAMERA_FOV",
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
    "reach_points",
    "rgb",
    "robot_view",
    "time_colors",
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
#: The vertical field of view of meshcat's camera [deg], and the direction it looks from (world).
CAMERA_FOV = 75.0
CAMERA_DIRECTION = np.array([0.7, 0.55, 0.4]) / np.linalg.norm([0.7, 0.55, 0.4])
#: Colours 0xRRGGBB of x*, the arrow to it, the home position, Goal Babbling's targets, the ground truth.
TARGET_COLOR, DIRECTION_COLOR, HOME_COLOR, TARGETS_COLOR = 0xD62728, 0xFF7F0E, 0x2CA02C, 0xE377C2
GROUND_TRUTH_COLOR = 0x808080


class Embedding:
    """Task vectors (N, k) -> world positions (N, 3): missing axes take the end-effector's at home (an
    orientation's coordinates are left out).

    Args:
        robot: The robot whose task axes and home posture q_home define the embedding.
    """

    def __init__(self, robot: Robot) -> None:
        self.axes = robot.task_space.position_index.tolist()
        self.k = robot.n_task
        self.fill = np.asarray(robot.placement(robot.home).translation, dtype=np.float64)

    def __call__(self, x: ArrayLike) -> NDArray[np.float32]:
        """Embed task positions.

        Args:
            x: Task vectors (N, k) (their positions [m]), or world positions (N, 3) [m] (taken as they are).

        Returns:
            World positions (N, 3) [m], float32.

        Raises:
            ShapeError: ``x`` is not (N, k) nor (N, 3).
        """
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] not in (self.k, 3):
            raise ShapeError(f"positions must have shape (N, {self.k}) or (N, 3), got {x.shape}")
        if x.shape[1] == self.k:
            x = x[:, : len(self.axes)]  # the position coordinates come first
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


class _CompactPoints(mg.PointsGeometry):  # type: ignore[misc]
    """Points as 16-bit coordinates on a grid over their box and 8-bit colours: 9 bytes a point where
    meshcat's float32 points take 24 (the node's transform maps the grid back to metres)."""

    def __init__(self, grid: NDArray[np.uint16], color: NDArray[np.uint8]) -> None:
        super().__init__(grid, color)

    def lower(self, object_data: Any) -> dict[str, Any]:
        """meshcat's JSON of the geometry: typed arrays, the colours normalized to [0, 1] by the page."""
        position = {"itemSize": 3, "type": "Uint16Array", "normalized": False}
        color = {"itemSize": 3, "type": "Uint8Array", "normalized": True}
        position["array"] = umsgpack.Ext(0x14, np.ascontiguousarray(self.position).tobytes())
        color["array"] = umsgpack.Ext(0x12, np.ascontiguousarray(self.color).tobytes())
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {"attributes": {"position": position, "color": color}},
        }


class _UnderMaterial(mg.PointsMaterial):  # type: ignore[misc]
    """Points of a size [m] that write no depth: what is drawn after them is drawn over them."""

    def lower(self, object_data: Any) -> dict[str, Any]:
        """meshcat's JSON of the material."""
        out: dict[str, Any] = super().lower(object_data)
        out["depthWrite"] = False
        return out


class _UnderPoints(mg.Points):  # type: ignore[misc]
    """Points drawn before the robot and the markers (after the floor grid), which are drawn over them:
    the robot stays in sight inside a dense cloud."""

    def lower(self) -> dict[str, Any]:
        """meshcat's JSON of the object."""
        out: dict[str, Any] = super().lower()
        out["object"]["renderOrder"] = -1
        return out


def draw_points(
    vis: meshcat.Visualizer, position: NDArray[np.float32], color: NDArray[np.float32], size: float
) -> None:
    """Set a point cloud as the object at ``vis``, and the node's transform that places it.

    The points go as 16-bit coordinates on a grid over their box (steps of the box's size / 65535) and
    8-bit colours. They are drawn under the robot and the markers: those stay visible inside the cloud.

    Args:
        vis: The scene node to draw at (its transform is set here).
        position: Points (N, 3) [m].
        color: Their RGB colours (N, 3) in [0, 1].
        size: Point size [m].
    """
    x = np.asarray(position, dtype=np.float64).reshape(-1, 3)
    lo = x.min(axis=0) if len(x) else np.zeros(3)
    span = x.max(axis=0) - lo if len(x) else np.zeros(3)
    step = np.where(span > 0, span / 65535.0, 1.0)
    grid = np.clip(np.rint((x - lo) / step), 0, 65535).astype(np.uint16)
    rgb8 = np.rint(np.clip(np.asarray(color, dtype=np.float64), 0.0, 1.0) * 255).astype(np.uint8)
    vis.set_object(_UnderPoints(_CompactPoints(grid, rgb8.reshape(-1, 3)), _UnderMaterial(size=size)))
    transform = np.diag([*step, 1.0])
    transform[:3, 3] = lo
    vis.set_transform(transform)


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


def frame_camera(vis: meshcat.Visualizer, centre: FloatArray, radius: float) -> None:
    """Look at a sphere from the front, the side and above, from where all of it is in view.

    meshcat's camera orbits the world origin: the scene (meshcat's root, its grid and axes) is moved so
    that ``centre`` is there, and mouse orbits and zooms turn about it. The floor grid is drawn first, so
    that the point clouds, drawn next, cover it.

    Args:
        vis: The scene's root.
        centre: The sphere's centre (3,) [m] (world).
        radius: Its radius [m] (at least 0.15 m is shown).
    """
    shift = mtf.translation_matrix(-np.asarray(centre, dtype=np.float64))
    for path in ("/meshcat", "/Grid", "/Axes"):
        vis[path].set_transform(shift)
    vis["/Grid/<object>"].set_property("renderOrder", -2)
    vis["/Cameras/default"].set_transform(np.eye(4))
    distance = max(float(radius), 0.15) / math.sin(math.radians(CAMERA_FOV / 2)) * 1.1
    ox, oy, oz = distance * CAMERA_DIRECTION
    # the camera sits in meshcat's y-up frame (a +90 deg turn about x): world (x, y, z) is (x, z, -y) there
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(ox), float(oz), float(-oy)])


def reach_points(robot: Robot, n: int = 2000) -> FloatArray:
    """Where the end-effector reaches from the robot's base: its positions at random configurations with
    the prismatic joints (a planar base, a rail) at home.

    Args:
        robot: The robot.
        n: Configurations drawn (seed 0).

    Returns:
        World positions (n + 1, 3) [m], the last at home.
    """
    q = robot.sample(n, np.random.default_rng(0))
    fixed = [i for i, joint in enumerate(robot.joints) if joint.type == "prismatic"]
    q[:, fixed] = robot.home[fixed]
    # placement, not fk_batch: a fresh process would spend longer loading fk_batch's compiled code
    return np.array([robot.placement(qi).translation for qi in [*q, robot.home]], dtype=np.float64)


def robot_view(robot: Robot, body: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, float]:
    """The sphere the first view shows: the robot's body at home and its reach.

    Args:
        robot: The robot.
        body: The box (lower, upper corners (3,) [m]) around the robot's visuals at home.

    Returns:
        The centre (3,) [m] of the box around the body and the end-effector positions of
        :func:`reach_points` (an arm's base, a humanoid's chest), and the radius [m] that holds both.
    """
    lo, hi = np.asarray(body[0], dtype=np.float64), np.asarray(body[1], dtype=np.float64)
    points = np.vstack([reach_points(robot), np.array(list(itertools.product(*zip(lo, hi, strict=True))))])
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    return centre, float(np.max(np.linalg.norm(points - centre, axis=1)))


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
