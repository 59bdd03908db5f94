"""Meshcat views of an exploration: :class:`LiveView` streams a running exploration, :func:`replay`
animates a saved run (in the browser, or as one standalone HTML file).

Both draw the robot (its URDF visuals on the learned joints, or a stick figure when the URDF has none),
the discovered end-effector positions coloured by time (viridis: early dark, late yellow), the current
target x* with an arrow from the previous position to it, the home position and, for Goal Babbling, the
training targets. Positions [m] are drawn in the world frame; task spaces of fewer than three axes are
drawn in 3D with the missing coordinates of the end-effector at home.

Every server here listens on 127.0.0.1 only. The live view runs its server in a child process that exits
when this process closes the view, exits, or dies (it reads its commands from a pipe and stops at the
pipe's end), so that exploration pays only for handing over a few arrays at most ``max_rate`` times a
second.
"""

from __future__ import annotations

import asyncio
import atexit
import contextlib
import json
import logging
import math
import os
import pickle
import select
import subprocess
import sys
import threading
import time
import traceback
import warnings
import webbrowser
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import tornado.httpserver
import tornado.netutil
import tornado.web
import tornado.websocket
import zmq
from matplotlib import colormaps
from numpy.typing import ArrayLike, NDArray

from gbds._io import atomic_write_bytes
from gbds._typing import FloatArray
from gbds.exceptions import GbdsError, InvalidInput, RunError, ShapeError, ViewerError
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec
from gbds.runs.folder import RunFolder

with warnings.catch_warnings():
    # meshcat 0.3.2 imports zmq.eventloop.ioloop, which pyzmq >= 17 deprecates: not ours to fix
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    import meshcat.transformations as mtf
    from meshcat.animation import Animation
    from meshcat.servers.tree import walk
    from meshcat.servers.zmqserver import (
        VIEWER_HTML,
        VIEWER_ROOT,
        StaticFileHandlerNoCache,
        WebSocketHandler,
        ZMQWebSocketBridge,
    )
    from meshcat.visualizer import ViewerWindow
    from pinocchio.visualize import MeshcatVisualizer

__all__ = ["LiveView", "MeshcatServer", "RobotGeometry", "ViewerError", "replay"]

_log = logging.getLogger(__name__)

LOOPBACK = "127.0.0.1"
#: Web ports tried in turn when none is asked for (meshcat's usual ones), then any free port.
DEFAULT_PORTS = tuple(range(7000, 7010))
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
_TARGET_COLOR, _DIRECTION_COLOR, _HOME_COLOR, _TARGETS_COLOR = 0xD62728, 0xFF7F0E, 0x2CA02C, 0xE377C2
_GROUND_TRUTH_COLOR = 0x808080
#: Time [ms] the meshcat server has to answer a command before the view counts as broken.
_SERVER_TIMEOUT_MS = 60_000


# -- the server -------------------------------------------------------------------------------------------
def _log_failures(handler: tornado.web.RequestHandler) -> None:
    """Tornado's request log, server errors only: a browser asking for /favicon.ico is no news."""
    if handler.get_status() >= 500:
        _log.error("%d %s", handler.get_status(), handler._request_summary())


class _LoopbackApplication(tornado.web.Application):
    """meshcat's web application, listening on 127.0.0.1 whatever address it is asked to listen on."""

    def __init__(self, handlers: list[Any], ports: Sequence[int]) -> None:
        super().__init__(handlers, log_function=_log_failures)
        self.ports = tuple(ports)
        self.port = 0
        self.server: tornado.httpserver.HTTPServer | None = None

    def listen(self, port: int, address: str | None = None, **kwargs: Any) -> tornado.httpserver.HTTPServer:
        """Listen on the first free port of ``self.ports`` (``port`` and ``address`` are ignored)."""
        for i, candidate in enumerate(self.ports):
            try:
                sockets = tornado.netutil.bind_sockets(candidate, address=LOOPBACK)
            except OSError:
                if i == len(self.ports) - 1:
                    raise
                continue
            server = tornado.httpserver.HTTPServer(self, **kwargs)
            server.add_sockets(sockets)
            self.server, self.port = server, int(sockets[0].getsockname()[1])
            return server
        raise OSError("no port to listen on")


class _QuietWebSocketHandler(WebSocketHandler):  # type: ignore[misc]
    """meshcat's websocket handler without its line on stderr per browser tab opened or closed."""

    def open(self) -> None:
        self.bridge.websocket_pool.add(self)
        self.bridge.send_scene(self)

    def on_close(self) -> None:
        self.bridge.websocket_pool.discard(self)


def _write(ws: WebSocketHandler, data: bytes) -> None:
    """Send to a browser that may have gone: meshcat's bridge drops the write's future, whose failure
    asyncio then reports on stderr, once per message, for every tab closed while the view streams."""
    try:
        ws.write_message(data, binary=True).add_done_callback(_consume)
    except tornado.websocket.WebSocketClosedError:
        ws.bridge.websocket_pool.discard(ws)


def _consume(future: asyncio.Future[None]) -> None:
    if not future.cancelled():
        future.exception()


class _LoopbackBridge(ZMQWebSocketBridge):  # type: ignore[misc]
    """meshcat's ZMQ-to-websocket bridge with both of its sockets on 127.0.0.1 (meshcat 0.3.2's web server
    otherwise listens on every interface)."""

    def __init__(self, ports: Sequence[int]) -> None:
        self._ports = ports
        try:
            super().__init__(zmq_url=f"tcp://{LOOPBACK}:*", host=LOOPBACK, port=0)
        except BaseException:
            # the ZMQ socket is bound before the web port is tried: do not leave it listening
            if getattr(self, "zmq_stream", None) is not None:
                self.zmq_stream.close()
            raise
        app: _LoopbackApplication = self.app
        self.fileserver_port = app.port
        self.web_url = f"http://{LOOPBACK}:{app.port}/static/"

    def make_app(self) -> _LoopbackApplication:
        return _LoopbackApplication(
            [
                (
                    r"/static/(.*)",
                    StaticFileHandlerNoCache,
                    {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML},
                ),
                (r"/", _QuietWebSocketHandler, {"bridge": self}),
            ],
            self._ports,
        )

    def setup_zmq(self, url: str) -> tuple[Any, Any, str]:
        socket, stream, _ = super().setup_zmq(url)
        socket.setsockopt(zmq.LINGER, 0)
        # bound to port "*": the port the system chose
        return socket, stream, socket.getsockopt_string(zmq.LAST_ENDPOINT)

    def forward_to_websockets(self, frames: Sequence[bytes]) -> None:
        for ws in list(self.websocket_pool):
            _write(ws, frames[2])

    def send_scene(self, websocket: WebSocketHandler) -> None:
        for node in walk(self.tree):
            for data in (node.object, *node.properties, node.transform, node.animation):
                if data is not None:
                    _write(websocket, data)

    def shutdown(self) -> None:
        """Stop listening and drop the browsers (on the bridge's own event loop)."""
        app: _LoopbackApplication = self.app
        if app.server is not None:
            app.server.stop()
        for ws in list(self.websocket_pool):
            ws.close()
        self.zmq_stream.close()


class _Window(ViewerWindow):  # type: ignore[misc]
    """meshcat's client side of the bridge, without the URL meshcat prints and with a timeout on replies."""

    def __init__(self, zmq_url: str, web_url: str) -> None:
        # ViewerWindow.__init__ would print the URL to stdout and maybe start a server of its own.
        self.server_proc = None
        self.zmq_url = zmq_url
        self.web_url = web_url
        self.connect_zmq()

    def connect_zmq(self) -> None:
        super().connect_zmq()
        for option, value in ((zmq.RCVTIMEO, _SERVER_TIMEOUT_MS), (zmq.SNDTIMEO, _SERVER_TIMEOUT_MS)):
            self.zmq_socket.setsockopt(option, value)
        self.zmq_socket.setsockopt(zmq.LINGER, 0)

    def send(self, command: Any) -> None:
        try:
            super().send(command)
        except zmq.ZMQError as exc:
            raise ViewerError(f"the meshcat server at {self.web_url} did not answer: {exc}") from None

    def get_scene(self) -> str:
        try:
            return str(super().get_scene())
        except zmq.ZMQError as exc:
            raise ViewerError(f"the meshcat server at {self.web_url} did not answer: {exc}") from None

    def close(self) -> None:
        self.zmq_socket.close(linger=0)


class MeshcatServer:
    """A meshcat server on 127.0.0.1 in a thread of this process: web page and websocket at :attr:`url`,
    commands from :meth:`visualizer` over ZMQ (also on 127.0.0.1).

    port: the web port (default: the first free of 7000-7009, else any free one). Use as a context manager,
    or call :meth:`close`; it is closed at interpreter exit too.
    """

    def __init__(self, port: int | None = None, timeout: float = 10.0) -> None:
        ports = (int(port),) if port is not None else (*DEFAULT_PORTS, 0)
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._bridge: _LoopbackBridge | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._serve, args=(ports,), name="gbds-meshcat", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout):
            raise ViewerError(f"the meshcat server did not start within {timeout} s")
        if self._error is not None or self._bridge is None:
            wanted = f"port {port}" if port is not None else "a port"
            raise ViewerError(f"cannot start the meshcat server on {LOOPBACK} ({wanted}): {self._error}")
        #: The page to open in a browser, ``http://127.0.0.1:PORT/static/``.
        self.url: str = self._bridge.web_url
        self.port: int = int(self._bridge.fileserver_port)
        self.zmq_url: str = self._bridge.zmq_url
        self._window: _Window = _Window(self.zmq_url, self.url)
        atexit.register(self.close)

    def _serve(self, ports: Sequence[int]) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)

        async def start() -> _LoopbackBridge:
            # inside the running loop, so that tornado and pyzmq attach to it
            return _LoopbackBridge(ports)

        try:
            self._bridge = loop.run_until_complete(start())
        except BaseException as exc:  # reported by __init__ in the caller's thread
            self._error = exc
            self._ready.set()
            loop.close()
            return
        self._loop = loop
        self._ready.set()
        try:
            loop.run_forever()
        finally:
            loop.close()

    def visualizer(self) -> meshcat.Visualizer:
        """A meshcat visualizer drawing into this server's scene (at its root ``/meshcat``)."""
        if self._closed:
            raise ViewerError("the meshcat server is closed")
        return meshcat.Visualizer(window=self._window)

    def static_html(self) -> str:
        """The current scene as one HTML page, meshcat's JavaScript inlined: it works offline."""
        return self._window.get_scene()

    def close(self) -> None:
        """Stop the server and free its ports; idempotent."""
        if self._closed:
            return
        self._closed = True
        atexit.unregister(self.close)
        self._window.close()
        loop, bridge = self._loop, self._bridge
        if loop is not None and bridge is not None and not loop.is_closed():
            loop.call_soon_threadsafe(bridge.shutdown)
            # a moment for the websockets' close frames before the loop stops
            loop.call_soon_threadsafe(loop.call_later, 0.05, loop.stop)
        self._thread.join(timeout=5.0)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# -- the robot's geometry ---------------------------------------------------------------------------------
def _package_dirs(robot: Robot) -> list[str]:
    return [str(d) for d in robot.description.package_dirs]


def _skeleton(model: pin.Model, frame_id: int) -> pin.GeometryModel:
    """A stick figure: a sphere per joint, a cylinder from each joint to the next and to the end-effector."""
    segments: list[tuple[int, FloatArray]] = [
        (int(model.parents[j]), np.array(model.jointPlacements[j].translation))
        for j in range(1, model.njoints)
    ]
    frame = model.frames[frame_id]
    segments.append((int(frame.parentJoint), np.array(frame.placement.translation)))
    lengths = [float(np.linalg.norm(v)) for _, v in segments if np.linalg.norm(v) > 1e-9]
    radius = float(np.clip(0.08 * np.median(lengths), 0.004, 0.03)) if lengths else 0.02
    geom = pin.GeometryModel()

    def add(name: str, joint: int, placement: pin.SE3, shape: Any, color: Sequence[float]) -> None:
        obj = pin.GeometryObject(name, joint, placement, shape)
        obj.meshColor = np.array(color, dtype=np.float64)
        geom.addGeometryObject(obj)

    for j in range(1, model.njoints):
        add(f"joint_{model.names[j]}", j, pin.SE3.Identity(), coal.Sphere(1.6 * radius), (0.2, 0.3, 0.8, 1.0))
    for i, (parent, v) in enumerate(segments):
        length = float(np.linalg.norm(v))
        if length <= 1e-9:
            continue
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), v / length).toRotationMatrix()
        add(
            f"link_{i}",
            parent,
            pin.SE3(rotation, v / 2),
            coal.Cylinder(radius, length),
            (0.7, 0.7, 0.75, 1.0),
        )
    add(
        "end_effector",
        int(frame.parentJoint),
        frame.placement,
        coal.Sphere(1.3 * radius),
        (0.9, 0.5, 0.1, 1.0),
    )
    return geom


class RobotGeometry:
    """The robot's visual geometry on the learned joints, for meshcat.

    Builds the URDF's visuals (primitives and meshes, ``package://`` paths resolved against the
    description's folders) on the full model and reduces it the way ``load_robot`` did, so that the
    configurations of ``robot.to_pinocchio`` apply. A URDF without visuals, or with meshes that cannot be
    found (a warning then), gets a stick figure.
    """

    def __init__(self, robot: Robot) -> None:
        try:
            full = pin.buildModelFromXML(robot.urdf)
            visuals = pin.buildGeomFromUrdfString(
                full, robot.urdf, pin.GeometryType.VISUAL, package_dirs=_package_dirs(robot)
            )
        except (RuntimeError, ValueError) as exc:
            warnings.warn(f"{robot.name}: no visual geometry ({exc}); drawing a stick figure", stacklevel=2)
            full, visuals = pin.buildModelFromXML(robot.urdf), pin.GeometryModel()
        lock = [j for j in range(1, full.njoints) if full.names[j] not in robot.joint_names]
        if lock:
            model, visuals = pin.buildReducedModel(full, visuals, lock, robot.reference_configuration)
        else:
            model = full
        if list(model.names) != list(robot.model.names) or model.nq != robot.model.nq:
            raise ViewerError(f"{robot.name}: the visual model's joints differ from the robot's")
        if visuals.ngeoms == 0:
            visuals = _skeleton(model, robot.frame_id)
        self.model = model
        self.visual_model = visuals
        self.data = model.createData()
        self.visual_data = pin.GeometryData(visuals)
        self._viz: MeshcatVisualizer | None = None

    def load(self, vis: meshcat.Visualizer) -> None:
        """Send the geometry to the scene, under ``vis["robot"]``."""
        viz = MeshcatVisualizer(
            self.model, None, self.visual_model, data=self.data, visual_data=self.visual_data
        )
        viz.initViewer(viewer=vis)
        with warnings.catch_warnings():
            # meshcat 0.3.2 has get_image; pinocchio still warns for viewers it did not create
            warnings.filterwarnings("ignore", message=".*get_image.*")
            viz.loadViewerModel(rootNodeName=ROBOT)
        self._viz = viz

    @property
    def node_names(self) -> list[str]:
        """Scene paths of the geometry objects, relative to the visualizer's root."""
        return [f"{ROBOT}/visuals/{g.name}" for g in self.visual_model.geometryObjects]

    def display(self, q_pin: ArrayLike) -> None:
        """Place the robot at Pinocchio's configuration q_pin (nq,)."""
        if self._viz is None:
            raise ViewerError("RobotGeometry.display before load")
        self._viz.display(np.asarray(q_pin, dtype=np.float64))

    def poses(self, q_pin: ArrayLike) -> list[tuple[list[float], list[float]]]:
        """Per geometry object: position [m] and quaternion (x, y, z, w) in the world at q_pin (nq,)."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q_pin, dtype=np.float64))
        pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)
        out = []
        for M in self.visual_data.oMg:
            out.append((M.translation.tolist(), pin.Quaternion(M.rotation).coeffs().tolist()))
        return out


# -- scene pieces shared by the live view and the replay --------------------------------------------------
class _Embedding:
    """Task positions (N, k) -> world positions (N, 3): missing axes take the end-effector's at home."""

    def __init__(self, robot: Robot) -> None:
        self.axes = ["xyz".index(a) for a in robot.task_axes]
        self.fill = np.asarray(robot.placement(robot.home).translation, dtype=np.float64)

    def __call__(self, x: ArrayLike) -> NDArray[np.float32]:
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] not in (len(self.axes), 3):
            raise ShapeError(f"positions must have shape (N, {len(self.axes)}) or (N, 3), got {x.shape}")
        if x.shape[1] == 3:
            return x.astype(np.float32)
        out = np.tile(self.fill, (len(x), 1))
        out[:, self.axes] = x
        return out.astype(np.float32)


def _time_colors(index: NDArray[Any], span: float) -> NDArray[np.float32]:
    """Viridis colours (N, 3) of sample indices: 0 dark violet, ``span`` and later yellow."""
    u = np.clip(np.asarray(index, dtype=np.float64) / max(span, 1.0), 0.0, 1.0)
    return np.asarray(colormaps["viridis"](u)[:, :3], dtype=np.float32)


def _points(
    vis: meshcat.Visualizer, position: NDArray[np.float32], color: NDArray[np.float32], size: float
) -> None:
    """A point cloud of ``position`` (N, 3) with per-point RGB ``color`` (N, 3) in [0, 1], size [m]."""
    # (3, N) Fortran-ordered is what meshcat packs point by point
    vis.set_object(
        mg.PointsGeometry(np.asarray(position, dtype=np.float32).T, np.asarray(color, dtype=np.float32).T),
        mg.PointsMaterial(size=size),
    )


def _rgb(color: int) -> NDArray[np.float32]:
    """0xRRGGBB as (3,) floats in [0, 1]."""
    return np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], np.float32) / np.float32(255)


def _sphere(vis: meshcat.Visualizer, radius: float, color: int, opacity: float = 1.0) -> None:
    vis.set_object(
        mg.Sphere(radius), mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1.0)
    )


def _arrow_pose(start: FloatArray, end: FloatArray) -> tuple[list[float], list[float], list[float]]:
    """Position, quaternion (x, y, z, w), scale of the unit cylinder (along y, centred) from start to end."""
    v = np.asarray(end, dtype=np.float64) - np.asarray(start, dtype=np.float64)
    length = float(np.linalg.norm(v))
    if length < 1e-9:
        return (np.asarray(start, dtype=np.float64).tolist(), [0.0, 0.0, 0.0, 1.0], [1.0, 1e-6, 1.0])
    q = pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), v / length).coeffs()
    middle = (np.asarray(start, dtype=np.float64) + v / 2).tolist()
    return middle, q.tolist(), [1.0, length, 1.0]


def _arrow_matrix(start: FloatArray, end: FloatArray) -> FloatArray:
    position, (x, y, z, w), scale = _arrow_pose(start, end)
    T = mtf.quaternion_matrix([w, x, y, z])
    T[:3, :3] = T[:3, :3] * np.asarray(scale)
    T[:3, 3] = position
    return np.asarray(T)


def _frame_camera(vis: meshcat.Visualizer, lo: FloatArray, hi: FloatArray) -> None:
    """Point the camera at the box [lo, hi] (3,) [m] from the front, the side and above."""
    centre = (np.asarray(lo) + np.asarray(hi)) / 2
    size = max(float(np.max(np.asarray(hi) - np.asarray(lo))), 0.3)
    ox, oy, oz = size * np.array([0.7, 0.55, 0.4])
    vis["/Cameras/default"].set_transform(mtf.translation_matrix(centre))
    # the camera sits in meshcat's y-up frame (a +90 deg turn about x): world (x, y, z) is (x, z, -y) there
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(ox), float(oz), float(-oy)])


def _static_markers(
    vis: meshcat.Visualizer, home: NDArray[np.float32], targets: NDArray[np.float32] | None, size: float
) -> None:
    _sphere(vis[HOME], 2.5 * size, _HOME_COLOR)
    vis[HOME].set_transform(mtf.translation_matrix(home))
    _sphere(vis[TARGET], 2.0 * size, _TARGET_COLOR)
    vis[DIRECTION].set_object(mg.Cylinder(1.0, 0.35 * size), mg.MeshLambertMaterial(color=_DIRECTION_COLOR))
    if targets is not None and len(targets):
        vis[TARGETS].set_object(
            mg.PointsGeometry(targets.T, np.tile(_rgb(_TARGETS_COLOR)[:, None], len(targets))),
            mg.PointsMaterial(size=3.0 * size),
        )


def _workspace_box(robot: Robot, embed: _Embedding) -> tuple[FloatArray, FloatArray]:
    """Bounds (3,), (3,) [m] of end-effector positions at random configurations and of the home position."""
    # fk, not fk_batch: a fresh process would spend longer loading fk_batch's compiled code
    x = embed(np.array([robot.fk(q) for q in robot.sample(2000, np.random.default_rng(0))]))
    x = np.vstack([x, embed(robot.home_position[None, :])])
    return x.min(axis=0).astype(np.float64), x.max(axis=0).astype(np.float64)


class _Cloud:
    """A growing point cloud sent in increments, merged FANOUT at a time so that the scene holds
    O(log N) objects, each point re-sent a few times; merged objects stop growing at ``max_chunk`` points."""

    FANOUT = 8

    def __init__(self, vis: meshcat.Visualizer, size: float, max_chunk: int = 200_000) -> None:
        self.vis, self.size, self.max_chunk = vis, size, max_chunk
        self.levels: list[list[tuple[str, NDArray[np.float32], NDArray[np.float32]]]] = []
        self.count = 0

    def add(self, position: NDArray[np.float32], color: NDArray[np.float32]) -> None:
        """Append points (N, 3) [m] with colours (N, 3)."""
        if len(position):
            self._push(0, position, color)

    def _push(self, level: int, position: NDArray[np.float32], color: NDArray[np.float32]) -> None:
        name = f"{CLOUD}/{level}-{self.count}"
        self.count += 1
        _points(self.vis[name], position, color, self.size)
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


# -- the live view ----------------------------------------------------------------------------------------
class _LiveScene:
    """The live scene (in the view's child process): robot, cloud, target, direction, home, targets."""

    def __init__(self, vis: meshcat.Visualizer, init: Mapping[str, Any]) -> None:
        robot: Robot = init["robot"]
        self.vis = vis
        self.embed = _Embedding(robot)
        self.span = float(init["total"] or 100_000)
        self.geometry = RobotGeometry(robot)
        self.geometry.load(vis)
        self.geometry.display(robot.to_pinocchio(robot.home))
        size = float(init["point_size"])
        home = self.embed(robot.home_position[None, :])[0]
        targets = None if init["targets"] is None else self.embed(init["targets"])
        _static_markers(vis, home, targets, size)
        vis[TARGET].set_transform(mtf.translation_matrix(home))
        vis[DIRECTION].set_transform(_arrow_matrix(home, home))
        _frame_camera(vis, *_workspace_box(robot, self.embed))
        self.cloud = _Cloud(vis, size)

    def update(self, message: Mapping[str, Any]) -> None:
        """Draw one update: new points (task positions (P, k), their sample indices as runs (first, count)
        of the stride) and the latest pose."""
        if len(message["x"]):
            stride = message["stride"]
            index = np.concatenate([np.arange(a, a + c * stride, stride) for a, c in message["runs"]])
            self.cloud.add(self.embed(message["x"]), _time_colors(index, self.span))
        self.geometry.display(message["q_pin"])
        x_prev, x_star = self.embed(np.vstack([message["x_prev"], message["x_star"]]))
        self.vis[TARGET].set_transform(mtf.translation_matrix(x_star))
        self.vis[DIRECTION].set_transform(_arrow_matrix(x_prev, x_star))


def _live_child() -> None:
    """The live view's child process: serve, read pickled commands from stdin until it ends, draw them.

    Status lines (JSON, or ``ok`` per command drawn) go to the original stdout, unbuffered; everything
    else printed goes to stderr. When the owner is gone (end of the commands, a command cut short, nobody
    reading the status), the child closes its server and exits without a word.
    """
    status = os.fdopen(os.dup(1), "wb", buffering=0)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    commands = sys.stdin.buffer
    server: MeshcatServer | None = None

    def tell(message: dict[str, Any]) -> None:
        with contextlib.suppress(OSError):
            status.write((json.dumps(message) + "\n").encode())

    try:
        init = pickle.load(commands)
        server = MeshcatServer(port=init["port"])
        scene = _LiveScene(server.visualizer(), init)
        status.write((json.dumps({"url": server.url, "port": server.port}) + "\n").encode())
        # started: from now on yield to exploration, which would otherwise be preempted by each update
        os.nice(10)
        while True:
            scene.update(pickle.load(commands))
            status.write(b"ok\n")
    except (EOFError, pickle.UnpicklingError, BrokenPipeError):
        pass  # the view was closed, or its owner died (perhaps in the middle of a command)
    except GbdsError as exc:
        tell({"error": str(exc)})
    except Exception as exc:
        traceback.print_exc()
        tell({"error": f"{type(exc).__name__}: {exc}"})
    finally:
        if server is not None:
            server.close()


#: The child's program: SIGINT ignored before anything else, so that Ctrl-C reaches only the exploring
#: process, which then closes the view (the child stops at the end of its command pipe).
_CHILD_PROGRAM = (
    "import signal\n"
    "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
    "from gbds.viewer.meshcat_view import _live_child\n"
    "_live_child()\n"
)


class LiveView:
    """Streams a running exploration to a meshcat page at :attr:`url` (127.0.0.1 only).

    An observer of the exploration loop: ``update(t, block)`` with the samples since the last call
    (``block`` holds q (K, n), x (K, k), x_star (K, k), ...; ``t`` counts the samples done), ``close()``
    at the end. The scene is updated at most ``max_rate`` times a second [Hz]; in between, ``update``
    only keeps the new positions. The drawing happens in a child process owned by this object, fed
    through non-blocking pipes: the exploring process never waits for it and runs no thread for it
    (POSIX only).

    targets: Goal Babbling's targets (M, k) [m], drawn as pink points. total: the run's sample budget,
    which the colours span (default 1e5). max_points: at most this many points are drawn (with
    ``total``, every ceil(total / max_points)-th sample). point_size [m]. port: the web port (default
    7000-7009, else any free one). announce: print the URL to stderr.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        targets: ArrayLike | None = None,
        total: int | None = None,
        max_rate: float = 20.0,
        max_points: int = 1_000_000,
        point_size: float = 0.012,
        port: int | None = None,
        open_browser: bool = False,
        announce: bool = True,
        timeout: float = 120.0,
    ) -> None:
        if not max_rate > 0 or max_points < 1 or not point_size > 0:
            raise InvalidInput(
                f"need max_rate > 0, max_points >= 1, point_size > 0; got {max_rate}, {max_points}"
            )
        if total is not None and total < 1:
            raise InvalidInput(f"total must be >= 1, got {total}")
        if os.name != "posix":
            raise ViewerError("the live view needs a POSIX system (non-blocking pipes); use replay")
        self.robot = robot
        self.period = 1.0 / max_rate
        self.max_points = int(max_points)
        self.stride = max(1, math.ceil(total / max_points)) if total else 1
        self._pending_runs: list[tuple[int, int]] = []
        self._pending_x: list[NDArray[np.float32]] = []
        self._n_drawn = 0
        # the latest sample's q, x, the x before it and x*: copies, as the loop may reuse its buffers
        self._q, self._x = np.zeros(robot.n_joints), np.zeros(robot.n_task)
        self._x_prev, self._x_star = np.zeros(robot.n_task), np.zeros(robot.n_task)
        self._has_latest = False
        self._next_send = 0.0
        self._outgoing = bytearray()  # commands not yet taken by the pipe
        self._incoming = bytearray()  # status not yet read to the end of a line
        self._awaiting_ack = False
        self._started: dict[str, Any] | None = None
        self._dead: str | None = None
        self._closed = False
        target_array = (
            None if targets is None else np.asarray(targets, dtype=np.float64).reshape(-1, robot.n_task)
        )

        import gbds  # where the child finds gbds, whatever this process' path

        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (str(Path(gbds.__file__).resolve().parents[1]), env.get("PYTHONPATH")) if p
        )
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-c", _CHILD_PROGRAM], stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env
            )
        except OSError as exc:
            raise ViewerError(f"cannot start the live view's process: {exc}") from None
        self._commands = self._proc.stdin.fileno()  # type: ignore[union-attr]
        self._status = self._proc.stdout.fileno()  # type: ignore[union-attr]
        import fcntl  # POSIX only, like the rest of the pipes' handling

        with contextlib.suppress(AttributeError, OSError):
            # Linux: room for a whole update, so that a write is taken at once
            fcntl.fcntl(self._commands, fcntl.F_SETPIPE_SZ, 1 << 20)
        os.set_blocking(self._commands, False)
        os.set_blocking(self._status, False)
        atexit.register(self.close)
        try:
            init = {
                "robot": robot,
                "port": port,
                "targets": target_array,
                "total": total,
                "point_size": float(point_size),
            }
            self._outgoing += pickle.dumps(init, protocol=pickle.HIGHEST_PROTOCOL)
            end = time.monotonic() + timeout
            while self._started is None and self._dead is None:
                if time.monotonic() > end:
                    raise ViewerError(f"the live view did not start within {timeout} s")
                self._wait_for_pipes(0.1)
            if self._started is None:
                raise ViewerError(f"the live view did not start: {self._dead}")
        except BaseException:
            self.close()
            raise
        #: The page to open in a browser.
        self.url: str = self._started["url"]
        #: The web port on 127.0.0.1.
        self.port: int = int(self._started["port"])
        if announce:
            print(f"gbds: live view at {self.url}", file=sys.stderr, flush=True)
        if open_browser:
            webbrowser.open(self.url, new=2)

    @property
    def n_points(self) -> int:
        """Positions taken for drawing so far (after thinning)."""
        return self._n_drawn

    @property
    def pid(self) -> int:
        """The process id of the child that serves the view."""
        return int(self._proc.pid)

    # -- the pipes: non-blocking, served from the exploring thread -------------------------------------------
    def _pump(self) -> None:
        """Write what the command pipe takes, read what the status pipe holds."""
        try:
            while self._outgoing:
                written = os.write(self._commands, self._outgoing)
                del self._outgoing[:written]
        except BlockingIOError:
            pass
        except OSError:  # BrokenPipeError: the child is gone
            self._dead = self._dead or "its process exited"
            self._outgoing.clear()
        try:
            while chunk := os.read(self._status, 65536):
                self._incoming += chunk
            self._dead = self._dead or "its process exited"  # end of file
        except BlockingIOError:
            pass
        while (end := self._incoming.find(b"\n")) >= 0:
            line = bytes(self._incoming[:end])
            del self._incoming[: end + 1]
            if line == b"ok":
                self._awaiting_ack = False
                continue
            with contextlib.suppress(ValueError):
                message = json.loads(line)
                if "error" in message:
                    self._dead = str(message["error"])
                elif "url" in message:
                    self._started = message

    def _wait_for_pipes(self, timeout: float) -> None:
        """Block until a pipe is ready (at most ``timeout`` [s]), then pump."""
        select.select([self._status], [self._commands] if self._outgoing else [], [], timeout)
        self._pump()

    def update(self, t: int, block: Mapping[str, NDArray[Any]]) -> None:
        """Take the samples ``block`` (K rows, the last one being sample t - 1); redraw if it is time."""
        if self._closed:
            return
        x = block["x"]
        n = len(x)
        if n == 0:
            return
        if x.ndim != 2 or x.shape[1] != self.robot.n_task:
            raise ShapeError(f"block['x'] must have shape (K, {self.robot.n_task}), got {x.shape}")
        start = t - n
        first = (-start) % self.stride  # rows whose sample index is a multiple of the stride
        room = self.max_points - self._n_drawn
        if room > 0 and first < n:
            count = min(len(range(first, n, self.stride)), room)
            self._pending_runs.append((start + first, count))
            self._pending_x.append(np.array(x[first : first + count * self.stride : self.stride], np.float32))
            self._n_drawn += count
        self._x_prev[:] = x[-2] if n > 1 else (self._x if self._has_latest else x[-1])
        self._x[:], self._q[:], self._x_star[:] = x[-1], block["q"][-1], block["x_star"][-1]
        self._has_latest = True
        if self._outgoing:
            self._pump()
        now = time.monotonic()
        if now < self._next_send:
            return
        self._next_send = now + self.period
        self._pump()
        if self._dead is not None:
            print(f"gbds: the live view stopped ({self._dead}); exploring on without it", file=sys.stderr)
            self._closed = True
            self._shutdown()
        elif not self._awaiting_ack and not self._outgoing:
            self._send()

    def _send(self) -> None:
        x = (
            np.concatenate(self._pending_x)
            if self._pending_x
            else np.zeros((0, self.robot.n_task), np.float32)
        )
        message = {
            "runs": self._pending_runs,
            "stride": self.stride,
            "x": x,
            "q_pin": self.robot.to_pinocchio(self._q),
            "x_prev": self._x_prev,
            "x_star": self._x_star,
        }
        self._pending_runs, self._pending_x = [], []
        self._outgoing += pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
        self._awaiting_ack = True
        self._pump()

    def close(self) -> None:
        """Draw what is pending (waiting up to a few seconds), then stop the view's process; idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._has_latest and self._dead is None:
                end = time.monotonic() + 3.0
                sent = False
                while self._dead is None and time.monotonic() < end:
                    if not self._awaiting_ack and not self._outgoing:
                        if sent:
                            break
                        self._send()
                        sent = True
                    self._wait_for_pipes(0.05)
        finally:
            self._shutdown()

    def _shutdown(self) -> None:
        atexit.unregister(self.close)
        for pipe in (self._proc.stdin, self._proc.stdout):
            with contextlib.suppress(OSError):
                pipe.close()  # type: ignore[union-attr]  # the child stops at the end of its commands
        try:
            self._proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        finally:
            if self._proc.poll() is None:
                self._proc.kill()
                self._proc.wait()

    def __enter__(self) -> LiveView:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# -- replay -----------------------------------------------------------------------------------------------
def _robot_of_run(run: RunFolder) -> Robot:
    """The robot of a run folder: ``config["robot"]`` holds the keyword arguments of ``load_robot``."""
    kwargs = run.config.get("robot")
    if not isinstance(kwargs, dict):
        raise RunError(f"{run.path / 'config.json'} has no 'robot' object (the arguments of load_robot)")
    return load_robot_spec(kwargs)


def _training_targets(run: RunFolder, robot: Robot) -> FloatArray | None:
    """Goal Babbling's targets (M, k) [m] of a run, else None: ``config["explorer"]["targets"]``, or the
    named set or file of ``config["targets"]`` for method "gb"."""
    explorer = run.config.get("explorer")
    if isinstance(explorer, dict) and explorer.get("targets") is not None:
        return np.asarray(explorer["targets"], dtype=np.float64).reshape(-1, robot.n_task)
    if run.config.get("method") == "gb" and run.config.get("targets"):
        from gbds.exploration.targets import load_targets

        try:
            return np.asarray(load_targets(run.config["targets"], robot.home_position, robot.n_task))
        except GbdsError as exc:
            warnings.warn(f"the run's targets are not drawn: {exc}", stacklevel=2)
    return None


def _ground_truth(vis: meshcat.Visualizer, ground_truth: Any, embed: _Embedding, size: float) -> FloatArray:
    """Draw a workspace mesh (translucent) or points (grey); returns its points (M, 3) for the camera."""
    import trimesh

    if isinstance(ground_truth, trimesh.Trimesh):
        vertices = np.asarray(ground_truth.vertices, dtype=np.float32)
        faces = np.asarray(ground_truth.faces, dtype=np.uint32)
        vis[GROUND_TRUTH].set_object(
            mg.TriangularMeshGeometry(vertices, faces),
            mg.MeshLambertMaterial(color=_GROUND_TRUTH_COLOR, opacity=0.18, transparent=True),
        )
        return vertices.astype(np.float64)
    points = embed(ground_truth)
    _points(vis[GROUND_TRUTH], points, np.full(points.shape, 0.6, np.float32), 0.6 * size)
    return points.astype(np.float64)


def _frames(n: int, every: int) -> NDArray[np.int64]:
    """Sample indices of the animation's frames: 0, every, 2 every, ..., and the last sample."""
    idx = np.arange(0, n, every, dtype=np.int64)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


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
    embed = _Embedding(robot)
    x = embed(samples["x"])
    x_star = embed(samples["x_star"])
    q = np.asarray(samples["q"], dtype=np.float64)
    frames = _frames(n, every)
    n_frames = len(frames)

    geometry = RobotGeometry(robot)
    geometry.load(vis)
    geometry.display(robot.to_pinocchio(q[0]))
    targets = _training_targets(run, robot) if show_targets else None
    targets3 = None if targets is None else embed(targets)
    home = embed(robot.home_position[None, :])[0]
    _static_markers(vis, home, targets3, point_size)
    extent = [x, home[None, :]]
    if targets3 is not None:
        extent.append(targets3)
    if ground_truth is not None:
        extent.append(_ground_truth(vis, ground_truth, embed, point_size).astype(np.float32))
    box = np.vstack(extent)
    _frame_camera(vis, box.min(axis=0), box.max(axis=0))

    # the cloud: chunks revealed in turn, chunk j holding the samples up to frame reveal[j]
    n_chunks = min(n_frames, max_chunks)
    reveal = np.unique(np.round(np.linspace(0, n_frames - 1, n_chunks)).astype(np.int64))
    stride = max(1, math.ceil(n / max_points))
    colors = _time_colors(np.arange(n), n - 1)
    chunk_paths = []
    lo = 0
    for j, f in enumerate(reveal):
        hi = int(frames[f]) + 1
        keep = np.arange(lo + (-lo) % stride, hi, stride)
        if len(keep) == 0:  # a chunk thinner than the stride: its frame's own sample stands for it
            keep = np.array([hi - 1])
        path = f"{CLOUD}/{j:04d}"
        _points(vis[path], x[keep], colors[keep], point_size)
        if f > 0:
            vis[path].set_property("visible", False)
        chunk_paths.append(path)
        lo = hi

    anim = Animation(default_framerate=fps)
    names = geometry.node_names
    last = n_frames - 1
    for f, s in enumerate(frames):
        with anim.at_frame(vis, f) as frame:
            for name, (position, quaternion) in zip(
                names, geometry.poses(robot.to_pinocchio(q[s])), strict=True
            ):
                frame[name].set_property("position", "vector3", position)
                frame[name].set_property("quaternion", "quaternion", quaternion)
            frame[TARGET].set_property("position", "vector3", x_star[s].astype(np.float64).tolist())
            position, quaternion, scale = _arrow_pose(x[max(s - 1, 0)], x_star[s])
            frame[DIRECTION].set_property("position", "vector3", position)
            frame[DIRECTION].set_property("quaternion", "quaternion", quaternion)
            frame[DIRECTION].set_property("scale", "vector3", scale)
    for path, f in zip(chunk_paths, reveal, strict=True):
        if f == 0:
            continue
        # keys at the start and the end too: every clip lasts the whole animation
        for key, visible in ((0, False), (int(f), True), (last, True)):
            with anim.at_frame(vis, key) as frame:
                frame[path].set_property("visible", "boolean", visible)
    if n_frames > 1:  # a single frame is a still: three.js chokes on clips of no duration
        vis.set_animation(anim, play=True, repetitions=1)


def replay(
    run_dir: str | Path,
    html: str | Path | None = None,
    every: int | None = None,
    ground_truth: Any = None,
    show_targets: bool = True,
    *,
    fps: float = 30.0,
    max_points: int = 300_000,
    max_chunks: int = 48,
    point_size: float = 0.012,
    port: int | None = None,
) -> Path | None:
    """Animate a saved run with meshcat: the robot's postures, the growing point cloud, x* and the arrow to
    it, the home position, Goal Babbling's targets (``show_targets``), with meshcat's play/seek controls
    (Animations folder of the menu).

    every: samples per animation frame (default: about 300 frames), shown at ``fps`` frames a second.
    ground_truth: a workspace drawn behind, a ``trimesh.Trimesh`` (translucent) or points (M, 3) or
    (M, k) [m] (grey). max_points: points of the cloud at most (every ceil(N / max_points)-th sample);
    max_chunks: steps in which the cloud grows.

    With ``html``: writes one standalone HTML file (meshcat's JavaScript inlined; works offline from
    file://) and returns its path. Without: serves the animation on 127.0.0.1, prints the URL to stderr
    and blocks until Ctrl-C; returns None.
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
        )
        if html is not None:
            page = server.static_html().replace(
                "<title>MeshCat</title>", f"<title>gbds replay: {run.path.name}</title>", 1
            )
            out = Path(html)
            try:
                atomic_write_bytes(out, page.encode("utf-8"))
            except OSError as exc:
                raise ViewerError(f"cannot write {out}: {exc}") from None
            return out
        try:
            # announced inside the try: a Ctrl-C right after the announcement must still end cleanly
            print(f"gbds: replay of {run.path} at {server.url} (Ctrl-C stops)", file=sys.stderr, flush=True)
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            return None
