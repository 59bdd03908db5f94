"""What the replay of a run and the view of IK solutions share: meshcat's animation in a compact form,
a robot posture as one frame's keys, and the two ways to show a scene (a standalone page, or served
until Ctrl-C)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from gbds._io import atomic_write_bytes
from gbds._typing import FloatArray
from gbds.exceptions import ViewerError
from gbds.robot.model import Robot
from gbds.viewer._meshcat import Animation, umsgpack
from gbds.viewer.geometry import RobotGeometry
from gbds.viewer.server import MeshcatServer

__all__ = ["CompactAnimation", "key_posture", "serve_until_interrupted", "write_page"]


class CompactAnimation(Animation):  # type: ignore[misc]
    """meshcat's animation, its keys sent as float32 arrays of times and values (three.js' own track
    format) rather than one {time, value} object per key: about a third of the bytes."""

    def lower(self) -> list[dict[str, Any]]:
        """meshcat's JSON of the animation.

        Returns:
            One entry per animated path, its clip's keys packed as float32 arrays.
        """
        return [{"path": path.lower(), "clip": _lower_clip(clip)} for path, clip in self.clips.items()]


def _float32(values: Any) -> umsgpack.Ext:
    return umsgpack.Ext(0x17, np.asarray(values, dtype=np.float32).tobytes())


def _lower_clip(clip: Any) -> dict[str, Any]:
    tracks = []
    for track in clip.tracks.values():
        # three.js keeps boolean values in a plain array, and hides a node only for a strict false
        values = [bool(v) for v in track.values] if track.jstype == "boolean" else _float32(track.values)
        tracks.append(
            {
                "name": "." + track.name,
                "type": track.jstype,
                "times": _float32(track.frames),
                "values": values,
            }
        )
    return {"fps": clip.fps, "name": clip.name, "tracks": tracks}


def key_posture(frame: Any, robot: Robot, geometry: RobotGeometry, q: FloatArray) -> None:
    """Key every body of the robot at posture q in one animation frame.

    Args:
        frame: the frame (``Animation.at_frame``'s visualizer).
        robot: the robot.
        geometry: its drawn bodies.
        q: the posture (n,) [m, rad].

    Returns:
        Nothing: the frame holds the keys.
    """
    for name, (position, quaternion) in zip(
        geometry.node_names, geometry.poses(robot.to_pinocchio(q)), strict=True
    ):
        frame[name].set_property("position", "vector3", position)
        frame[name].set_property("quaternion", "quaternion", quaternion)


def write_page(server: MeshcatServer, html: str | Path, title: str) -> Path:
    """The server's scene as one standalone page, atomically.

    Args:
        server: the server holding the scene.
        html: the file to write.
        title: the page's title.

    Returns:
        The file's path.

    Raises:
        ViewerError: the file cannot be written.
    """
    page = server.static_html().replace("<title>MeshCat</title>", f"<title>{title}</title>", 1)
    out = Path(html)
    try:
        atomic_write_bytes(out, page.encode("utf-8"))
    except OSError as exc:
        raise ViewerError(f"cannot write {out}: {exc}") from None
    return out


def serve_until_interrupted(server: MeshcatServer, what: str) -> None:
    """Announce the server's URL on stderr and keep serving until Ctrl-C.

    Args:
        server: the server.
        what: what it shows, for the announcement.

    Returns:
        Nothing, once Ctrl-C ended it.
    """
    try:
        # announced inside the try: a Ctrl-C right after the announcement must still end cleanly
        print(f"gbds: {what} at {server.url} (Ctrl-C stops)", file=sys.stderr, flush=True)
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        return
