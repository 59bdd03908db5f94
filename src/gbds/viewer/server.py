"""The meshcat server of the viewer, on 127.0.0.1 only.

meshcat 0.3.2's server listens on every interface and prints to stdout and stderr: here its tornado
application, websocket handler, ZMQ bridge and client window are patched to bind 127.0.0.1 (both the web
page and the ZMQ command socket), to stay quiet, to survive browsers that go away and to time out instead of
hanging when the server does not answer. :class:`MeshcatServer` runs it in a thread of this process. It
answers only requests whose ``Host`` is a loopback name or address (``localhost``, ``127.x.x.x``, ``[::1]``):
a page of another site that rebinds its name to 127.0.0.1 (DNS rebinding, ``Host: evil.example:7000``)
gets 404, neither the viewer nor the scene's websocket; tornado refuses a foreign ``Origin`` against a
loopback ``Host``.

Its standalone page (:meth:`MeshcatServer.static_html`) is gbds' own: meshcat's page runs each command in a
``fetch`` of its own, in no fixed order, every byte in base64; here meshcat's JavaScript and the scene's
commands are gzipped, and the page unpacks them (the browser's ``DecompressionStream``) and runs the
commands in order, the animation last, once everything it moves exists.
"""

from __future__ import annotations

import asyncio
import atexit
import base64
import gzip
import logging
import struct
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import tornado.httpserver
import tornado.netutil
import tornado.routing
import tornado.web
import tornado.websocket
import zmq

from gbds.exceptions import ViewerError
from gbds.viewer._meshcat import (
    VIEWER_HTML,
    VIEWER_ROOT,
    StaticFileHandlerNoCache,
    ViewerWindow,
    WebSocketHandler,
    ZMQWebSocketBridge,
    meshcat,
    walk,
)

__all__ = ["DEFAULT_PORTS", "LOOPBACK", "LOOPBACK_HOSTS", "MeshcatServer", "standalone_page"]

_log = logging.getLogger(__name__)

LOOPBACK = "127.0.0.1"
#: The ``Host`` names the server answers (without the port): loopback names and addresses only.
LOOPBACK_HOSTS = r"(localhost|127\.\d{1,3}\.\d{1,3}\.\d{1,3}|\[::1\])$"
#: Web ports tried in turn when none is asked for (meshcat's usual ones), then any free port.
DEFAULT_PORTS = tuple(range(7000, 7010))
#: Time [ms] the meshcat server has to answer a command before the view counts as broken.
_SERVER_TIMEOUT_MS = 60_000


def _log_failures(handler: tornado.web.RequestHandler) -> None:
    """Tornado's request log, server errors only: a browser asking for /favicon.ico is no news."""
    if handler.get_status() >= 500:
        _log.error("%d %s", handler.get_status(), handler._request_summary())


class _LoopbackApplication(tornado.web.Application):
    """meshcat's web application, listening on 127.0.0.1 whatever address it is asked to listen on."""

    def __init__(self, handlers: list[Any], ports: Sequence[int]) -> None:
        # only for loopback Host names: any other Host (DNS rebinding) matches no rule, 404
        rules = [tornado.routing.Rule(tornado.routing.HostMatches(LOOPBACK_HOSTS), handlers)]
        super().__init__(rules, log_function=_log_failures)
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

    def scene_commands(self) -> list[bytes]:
        """The scene's commands, node by node (object, properties, transform), the animations last."""
        nodes = list(walk(self.tree))
        commands = [d for n in nodes for d in (n.object, *n.properties, n.transform) if d is not None]
        return commands + [n.animation for n in nodes if n.animation is not None]

    def send_scene(self, websocket: WebSocketHandler) -> None:
        for data in self.scene_commands():
            _write(websocket, data)

    def handle_zmq(self, frames: Sequence[bytes]) -> None:
        if frames[0] == b"get_scene":
            self.zmq_socket.send(standalone_page(self.scene_commands()).encode("utf-8"))
        else:
            super().handle_zmq(frames)

    def shutdown(self) -> None:
        """Stop listening and drop the browsers (on the bridge's own event loop)."""
        app: _LoopbackApplication = self.app
        if app.server is not None:
            app.server.stop()
        for ws in list(self.websocket_pool):
            ws.close()
        self.zmq_stream.close()


#: The standalone page: meshcat's JavaScript and the scene's commands (each behind its length, uint32 LE),
#: each gzipped in base64.
_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>MeshCat</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style></head>
<body>
<div id="meshcat-pane"></div>
<script id="gbds-meshcat" type="application/octet-stream">{meshcat}</script>
<script id="gbds-scene" type="application/octet-stream">{scene}</script>
<script>
(async () => {{
    if (typeof DecompressionStream === "undefined") {{
        document.body.prepend("This page needs a browser with DecompressionStream "
            + "(Chrome 80, Firefox 113, Safari 16.4 or later).");
        return;
    }}
    const unpack = async (id) => {{
        const text = document.getElementById(id).textContent.trim();
        const packed = await fetch("data:application/octet-stream;base64," + text);
        const stream = packed.body.pipeThrough(new DecompressionStream("gzip"));
        return new Uint8Array(await new Response(stream).arrayBuffer());
    }};
    (0, eval)(new TextDecoder().decode(await unpack("gbds-meshcat")));  // defines MeshCat
    window.viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
    const bytes = await unpack("gbds-scene");
    const sizes = new DataView(bytes.buffer);
    for (let i = 0; i < bytes.length;) {{
        const n = sizes.getUint32(i, true);
        viewer.handle_command_bytearray(bytes.slice(i + 4, i + 4 + n));
        i += 4 + n;
    }}
    window.gbdsSceneLoaded = true;
}})();
</script>
</body>
</html>
"""


def _gzip64(data: bytes) -> str:
    return base64.b64encode(gzip.compress(data, compresslevel=6, mtime=0)).decode("ascii")


def standalone_page(commands: Sequence[bytes]) -> str:
    """One HTML page that shows a scene without a server.

    Args:
        commands: meshcat's commands (msgpack), in the order the page runs them.

    Returns:
        The page: meshcat's JavaScript and the commands inlined, gzipped in base64 (the same bytes for
        the same commands); ``window.gbdsSceneLoaded`` is true once the page has run them.
    """
    packed = b"".join(struct.pack("<I", len(c)) + c for c in commands)
    script = (Path(VIEWER_ROOT) / "main.min.js").read_bytes()
    return _PAGE.format(meshcat=_gzip64(script), scene=_gzip64(packed))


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

    Use as a context manager, or call :meth:`close`; it is closed at interpreter exit too.

    Args:
        port: The web port (default: the first free of 7000-7009, else any free one; 0: any free one).
        timeout: Time the server has to start [s].

    Raises:
        ViewerError: The server did not start in time, or not on the port asked for.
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
        #: The web port on 127.0.0.1.
        self.port: int = int(self._bridge.fileserver_port)
        #: The ZMQ command socket, ``tcp://127.0.0.1:PORT``.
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
        """A meshcat visualizer drawing into this server's scene.

        Returns:
            A visualizer at the scene's root ``/meshcat``.

        Raises:
            ViewerError: The server is closed.
        """
        if self._closed:
            raise ViewerError("the meshcat server is closed")
        return meshcat.Visualizer(window=self._window)

    def static_html(self) -> str:
        """The current scene as one HTML page (see :func:`standalone_page`).

        Returns:
            The page, meshcat's JavaScript and the scene's commands inlined: it works offline (file://).
        """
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
