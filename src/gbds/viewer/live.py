"""The live view of a running exploration: :class:`LiveView` streams it to a meshcat page.

It draws the robot (its URDF visuals on the learned joints, or a stick figure when the URDF has none), the
discovered end-effector positions coloured by time, the current target x* with an arrow from the previous
position to it, the home position and, for Goal Babbling, the training targets.

The view runs its server (127.0.0.1 only) in a child process (:mod:`gbds.viewer.live_child`) that exits
when this process closes the view, exits, or dies: the child reads pickled commands from its stdin and stops
at the pipe's end. Its status lines come back on its stdout. Exploration pays only for handing over a few
arrays at most ``max_rate`` times a second.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import math
import os
import pickle
import select
import subprocess
import sys
import time
import webbrowser
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds.exceptions import InvalidInput, ShapeError, ViewerError
from gbds.robot.model import Robot

__all__ = ["LiveView"]

#: The folder that holds the gbds package: the child's path to it, whatever this process' path.
_PACKAGE_ROOT = Path(__file__).resolve().parents[2]


#: The child's program: SIGINT ignored before anything else, so that Ctrl-C reaches only the exploring
#: process, which then closes the view (the child stops at the end of its command pipe).
_CHILD_PROGRAM = (
    "import signal\n"
    "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
    "from gbds.viewer.live_child import serve\n"
    "serve()\n"
)


def _check_arguments(max_rate: float, max_points: int, point_size: float, total: int | None) -> None:
    if not max_rate > 0 or max_points < 1 or not point_size > 0:
        raise InvalidInput(
            f"need max_rate > 0, max_points >= 1, point_size > 0; got {max_rate}, {max_points}"
        )
    if total is not None and total < 1:
        raise InvalidInput(f"total must be >= 1, got {total}")
    if os.name != "posix":
        raise ViewerError("the live view needs a POSIX system (non-blocking pipes); use replay")


def _start_child() -> subprocess.Popen[bytes]:
    """The view's process, its stdin the command pipe and its stdout the status pipe."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_PACKAGE_ROOT), env.get("PYTHONPATH")) if p)
    try:
        return subprocess.Popen(
            [sys.executable, "-c", _CHILD_PROGRAM], stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env
        )
    except OSError as exc:
        raise ViewerError(f"cannot start the live view's process: {exc}") from None


def _nonblocking_pipes(proc: subprocess.Popen[bytes]) -> tuple[int, int]:
    """The file descriptors of the child's command and status pipes, both made non-blocking."""
    commands = proc.stdin.fileno()  # type: ignore[union-attr]
    status = proc.stdout.fileno()  # type: ignore[union-attr]
    import fcntl  # POSIX only, like the rest of the pipes' handling

    with contextlib.suppress(AttributeError, OSError):
        # Linux: room for a whole update, so that a write is taken at once
        fcntl.fcntl(commands, fcntl.F_SETPIPE_SZ, 1 << 20)
    os.set_blocking(commands, False)
    os.set_blocking(status, False)
    return commands, status


class LiveView:
    """Streams a running exploration to a meshcat page at :attr:`url` (127.0.0.1 only).

    An observer of the exploration loop: :meth:`update` with the samples since the last call, :meth:`close`
    at the end. The scene is updated at most ``max_rate`` times a second; in between, :meth:`update` only
    keeps the new positions. The drawing happens in a child process owned by this object, fed through
    non-blocking pipes: the exploring process never waits for it and runs no thread for it (POSIX only).
    Use as a context manager, or call :meth:`close`; it is closed at interpreter exit too.

    Args:
        robot: The robot explored.
        targets: Goal Babbling's targets (M, k) [m], drawn as pink points.
        total: The run's sample budget, which the colours span (default 1e5).
        max_rate: Scene updates per second at most [Hz].
        max_points: At most this many positions are drawn (with ``total``, every
            ceil(total / max_points)-th sample).
        point_size: Point size [m].
        port: The web port (default: the first free of 7000-7009, else any free one).
        open_browser: Open the page in the system's browser.
        announce: Print the URL to stderr.
        timeout: Time the view's process has to start [s].

    Raises:
        InvalidInput: A rate, count or size out of range.
        ViewerError: Not a POSIX system, or the view's process did not start.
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
        _check_arguments(max_rate, max_points, point_size, total)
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
        self._proc = _start_child()
        self._commands, self._status = _nonblocking_pipes(self._proc)
        atexit.register(self.close)
        try:
            init = {
                "robot": robot,
                "port": port,
                "targets": target_array,
                "total": total,
                "point_size": float(point_size),
            }
            started = self._start(init, timeout)
        except BaseException:
            self.close()
            raise
        #: The page to open in a browser.
        self.url: str = started["url"]
        #: The web port on 127.0.0.1.
        self.port: int = int(started["port"])
        if announce:
            print(f"gbds: live view at {self.url}", file=sys.stderr, flush=True)
        if open_browser:
            webbrowser.open(self.url, new=2)

    def _start(self, init: dict[str, Any], timeout: float) -> dict[str, Any]:
        """Hand the child its scene; wait up to ``timeout`` [s] for its URL and port."""
        self._outgoing += pickle.dumps(init, protocol=pickle.HIGHEST_PROTOCOL)
        end = time.monotonic() + timeout
        while self._started is None and self._dead is None:
            if time.monotonic() > end:
                raise ViewerError(f"the live view did not start within {timeout} s")
            self._wait_for_pipes(0.1)
        if self._started is None:
            raise ViewerError(f"the live view did not start: {self._dead}")
        return self._started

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
        """Take the samples of a block; redraw if it is time (at most ``max_rate`` times a second).

        A view whose process stopped says so on stderr once and ignores later blocks: exploration goes on.

        Args:
            t: Samples done so far; the block's last row is sample t - 1.
            block: The block's samples, K rows each: ``q`` (K, n) joint positions, ``x`` (K, k) [m] and
                ``x_star`` (K, k) [m] (further columns, such as ``weight`` and ``event``, are ignored).

        Raises:
            ShapeError: ``block["x"]`` is not (K, k).
        """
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
