"""The in-process meshcat server: 127.0.0.1 only, a refused port, its sockets freed on close; its
standalone page."""

from __future__ import annotations

import os
import socket
import time

import psutil
import pytest

from gbds import ViewerError
from gbds.viewer._meshcat import Animation, mg, mtf
from gbds.viewer.server import MeshcatServer
from tests.browser import scene_commands


def listening(pid: int) -> list[tuple[str, int]]:
    """(address, port) of the TCP sockets process pid listens on, sorted (psutil's order is not fixed)."""
    return sorted(
        (c.laddr.ip, c.laddr.port)
        for c in psutil.Process(pid).net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    )


def external_addresses() -> list[str]:
    """The machine's IPv4 addresses other than loopback."""
    return [
        a.address
        for addrs in psutil.net_if_addrs().values()
        for a in addrs
        if a.family == socket.AF_INET and not a.address.startswith("127.")
    ]


def refused(address: str, port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(2.0)
        return s.connect_ex((address, port)) != 0


def test_in_process_server_loopback_and_close() -> None:
    with MeshcatServer() as server:
        mine = listening(os.getpid())
        assert ("127.0.0.1", server.port) in mine
        assert all(address == "127.0.0.1" for address, port in mine if port == server.port)
        for address in external_addresses():
            assert refused(address, server.port)
        with pytest.raises(ViewerError, match="in use|cannot start"):
            MeshcatServer(port=server.port)
        # The refused server leaves no socket behind. ZeroMQ closes its listener in its own I/O thread,
        # a moment after close() returns: wait for that (other tests' sockets may come and go too).
        deadline = time.monotonic() + 5.0
        while set(listening(os.getpid())) - set(mine) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert set(listening(os.getpid())) - set(mine) == set()
    assert refused("127.0.0.1", server.port)
    assert server.port not in [p for _, p in listening(os.getpid())]


def test_standalone_page_runs_every_command_in_order_the_animation_last() -> None:
    """meshcat's page runs each command in a fetch of its own, in no fixed order: an animation that
    arrives before the nodes it moves, or a property after it, leaves them wrong."""
    with MeshcatServer(port=0) as server:
        vis = server.visualizer()
        animation = Animation()
        for frame, visible in ((0, False), (5, True)):
            with animation.at_frame(vis, frame) as f:
                f["b"].set_property("visible", "boolean", visible)
        vis.set_animation(animation, play=False)
        vis["a"].set_object(mg.Sphere(0.1))
        vis["b"].set_object(mg.Box([0.1, 0.2, 0.3]))
        vis["b"].set_transform(mtf.translation_matrix([1.0, 2.0, 3.0]))
        page = server.static_html()
        assert server.static_html() == page  # the same scene, the same bytes
    assert "<script src" not in page and "<link" not in page  # everything inline: works offline
    commands = scene_commands(page)
    assert [(c["type"], c.get("path", "")) for c in commands] == [
        ("set_object", "/meshcat/a"),
        ("set_object", "/meshcat/b"),
        ("set_transform", "/meshcat/b"),
        ("set_animation", ""),
    ]


def _status(port: int, host: str, path: str = "/static/", origin: str | None = None) -> int:
    """The status of a real request to the server on 127.0.0.1 with that Host (a websocket handshake with
    an Origin)."""
    import base64
    import http.client

    headers = {"Host": host}
    if origin is not None:
        key = base64.b64encode(os.urandom(16)).decode()
        headers |= {"Upgrade": "websocket", "Connection": "Upgrade", "Origin": origin}
        headers |= {"Sec-WebSocket-Key": key, "Sec-WebSocket-Version": "13"}
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
    try:
        connection.request("GET", path, headers=headers)
        return connection.getresponse().status
    finally:
        connection.close()


def test_a_dns_rebinding_request_gets_neither_page_nor_scene() -> None:
    with MeshcatServer(port=0) as server:
        server.visualizer()["a"].set_object(mg.Sphere(0.1))
        port = server.port
        for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}"):
            assert _status(port, host) == 200
            assert _status(port, host, "/", origin=f"http://{host}") == 101  # the scene streams
        for host in ("evil.example:7000", f"evil.example:{port}", f"127.0.0.1.evil.example:{port}"):
            assert _status(port, host) == 404
            assert _status(port, host, "/", origin=f"http://{host}") == 404
        assert _status(port, f"127.0.0.1:{port}", "/", origin="http://evil.example:7000") == 403
