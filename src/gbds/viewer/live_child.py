"""The live view's child process: it serves the scene and draws the commands its owner, a
:class:`gbds.viewer.live.LiveView`, writes to its stdin.

The pipe protocol: the first command (pickled) is the scene's set-up, a dict of the robot, the web port,
Goal Babbling's targets (M, k) [m] or None, the run's sample budget (or None) and the point size [m]; each
later one an update (see :meth:`LiveScene.update`). The child answers on its stdout with status lines: a
JSON line ``{"url", "port"}`` once it serves, ``ok`` per update drawn, ``{"error"}`` when it fails.
"""

from __future__ import annotations

import contextlib
import json
import os
import pickle
import sys
import traceback
from collections.abc import Mapping
from typing import Any

import numpy as np

from gbds.exceptions import GbdsError
from gbds.robot.model import Robot
from gbds.viewer._meshcat import meshcat, mtf
from gbds.viewer.geometry import RobotGeometry
from gbds.viewer.scene import (
    DIRECTION,
    TARGET,
    Cloud,
    Embedding,
    arrow_matrix,
    draw_static_markers,
    frame_camera,
    robot_view,
    time_colors,
)
from gbds.viewer.server import MeshcatServer

__all__ = ["LiveScene", "serve"]


class LiveScene:
    """The live scene: robot, cloud, target x*, the arrow to it, home position, Goal Babbling's targets.

    Args:
        vis: The scene's root.
        init: The set-up command: ``robot``, ``targets`` (M, k) [m] or None, ``total`` (the sample budget
            the colours span, or None for 1e5) and ``point_size`` [m].
    """

    def __init__(self, vis: meshcat.Visualizer, init: Mapping[str, Any]) -> None:
        robot: Robot = init["robot"]
        self.vis = vis
        self.embed = Embedding(robot)
        self.span = float(init["total"] or 100_000)
        self.geometry = RobotGeometry(robot)
        self.geometry.load(vis)
        home_pin = robot.to_pinocchio(robot.home)
        self.geometry.display(home_pin)
        size = float(init["point_size"])
        home = self.embed(robot.home_position[None, :])[0]
        targets = None if init["targets"] is None else self.embed(init["targets"])
        draw_static_markers(vis, home, targets, size)
        vis[TARGET].set_transform(mtf.translation_matrix(home))
        vis[DIRECTION].set_transform(arrow_matrix(home, home))
        # the first view: the robot and its reach, not the cloud to come
        frame_camera(vis, *robot_view(robot, self.geometry.bounds(home_pin)))
        self.cloud = Cloud(vis, size)

    def update(self, message: Mapping[str, Any]) -> None:
        """Draw one update: the new points and the latest pose.

        Args:
            message: ``x``, new task positions (P, k) [m]; ``runs``, their sample indices as runs
                (first, count) of ``stride``; ``q_pin``, Pinocchio's configuration (nq,) of the latest
                sample; ``x_prev`` and ``x_star`` (k,) [m], the position before it and its target x*.
        """
        if len(message["x"]):
            stride = message["stride"]
            index = np.concatenate([np.arange(a, a + c * stride, stride) for a, c in message["runs"]])
            self.cloud.add(self.embed(message["x"]), time_colors(index, self.span))
        self.geometry.display(message["q_pin"])
        x_prev, x_star = self.embed(np.vstack([message["x_prev"], message["x_star"]]))
        self.vis[TARGET].set_transform(mtf.translation_matrix(x_star))
        self.vis[DIRECTION].set_transform(arrow_matrix(x_prev, x_star))


def serve() -> None:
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
        scene = LiveScene(server.visualizer(), init)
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
