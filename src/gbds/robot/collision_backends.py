"""The collision backends by name: what a run's ``collisions`` section and its run folder name.

A new backend is one module with its class (the :class:`~gbds.robot.collision.CollisionChecker`
protocol) and one :meth:`~gbds._registry.Registry.register` line here; its own parameters and their
defaults are read from its constructor's signature.
"""

from __future__ import annotations

from gbds._registry import Registry
from gbds.robot.collision import CollisionChecker
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_geometric import GeometricBackend

__all__ = ["COLLISION_BACKENDS", "DEFAULT_BACKEND", "UNNAMED_BACKEND"]

#: The collision backends by name.
COLLISION_BACKENDS: Registry[CollisionChecker] = Registry("collision backend")
COLLISION_BACKENDS.register("coal", CoalBackend)
COLLISION_BACKENDS.register("geometric", GeometricBackend)

#: The backend of a run that names none: the fast one, conservative shapes checked inside the compiled loop
#: (a mesh by its sphere cover; docs/collisions.md says how much free space each robot's cover refuses).
DEFAULT_BACKEND = "geometric"
#: The backend of every run folder and model file written before backends had names: they were coal's.
UNNAMED_BACKEND = "coal"
