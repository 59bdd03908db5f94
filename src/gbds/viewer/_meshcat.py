"""meshcat, its wire format (umsgpack) and the parts of it and of pinocchio's meshcat bridge the viewer uses,
imported in one place.

Every import of meshcat 0.3.2 goes through its package ``__init__``, which imports
``zmq.eventloop.ioloop``, deprecated since pyzmq 17: not ours to fix, and the warning would otherwise reach
the user from whichever viewer module happens to be imported first.
"""

from __future__ import annotations

import warnings

import umsgpack

with warnings.catch_warnings():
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

__all__ = [
    "VIEWER_HTML",
    "VIEWER_ROOT",
    "Animation",
    "MeshcatVisualizer",
    "StaticFileHandlerNoCache",
    "ViewerWindow",
    "WebSocketHandler",
    "ZMQWebSocketBridge",
    "meshcat",
    "mg",
    "mtf",
    "umsgpack",
    "walk",
]
