"""Fixed obstacles in the world frame (a table, a wall) and the floor, read strictly from a JSON file.

The file is one object::

    {
      "floor": 0.0,
      "obstacles": [
        {"name": "table", "shape": "box", "size": [0.6, 1.0, 0.04], "position": [0.45, 0.0, 0.7]},
        {"name": "ball", "shape": "sphere", "radius": 0.1, "position": [0.3, -0.4, 1.0]},
        {"name": "post", "shape": "cylinder", "radius": 0.05, "length": 1.2,
         "position": [0.6, 0.5, 0.6], "rpy": [0.0, 0.0, 0.0]},
        {"name": "shelf", "shape": "mesh", "path": "shelf.stl", "scale": [0.001, 0.001, 0.001],
         "position": [0.8, 0.0, 0.0], "quaternion": [0.0, 0.0, 0.0, 1.0]}
      ]
    }

``floor`` (optional) is the height z [m] of a half-space below which nothing may go. Each obstacle has a
``name`` (unique), a ``shape``, that shape's dimensions [m] (box ``size`` (3,): full edge lengths; sphere
``radius``; cylinder ``radius`` and ``length``, along its z axis; mesh ``path``, relative to the JSON
file, and an optional ``scale`` (3,), default 1), a ``position`` (3,) [m] of its centre (a mesh: of its
origin) and an optional orientation: ``rpy`` (3,) [rad] (roll, pitch, yaw about fixed x, y, z, as in
URDF) or ``quaternion`` (x, y, z, w), unit within 1e-6. Any other key, a wrong size, NaN or inf, a
dimension <= 0, or a mesh that does not exist is refused, naming the file and the obstacle.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from gbds.exceptions import ObstacleFileError

__all__ = ["SHAPES", "Obstacle", "Obstacles", "load_obstacles"]

#: Each shape's dimension keys (required, then optional).
SHAPES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "box": (("size",), ()),
    "sphere": (("radius",), ()),
    "cylinder": (("radius", "length"), ()),
    "mesh": (("path",), ("scale",)),
}
_COMMON = ("name", "shape", "position")
_ORIENTATION = ("rpy", "quaternion")


@dataclass(frozen=True)
class Obstacle:
    """One fixed obstacle.

    Attributes:
        name: its name, for messages and the colliding pairs.
        shape: ``box``, ``sphere``, ``cylinder`` or ``mesh``.
        dimensions: box: edge lengths (3,) [m]; sphere: (radius,); cylinder: (radius, length) [m]; mesh:
            its scale (3,).
        position: its centre (a mesh: its origin) in the world (3,) [m].
        quaternion: its orientation (x, y, z, w), unit.
        mesh: the mesh file, for a mesh.
    """

    name: str
    shape: str
    dimensions: tuple[float, ...]
    position: tuple[float, ...]
    quaternion: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0)
    mesh: Path | None = None

    def geometry(self) -> coal.CollisionGeometry:
        """The obstacle's shape for coal.

        Returns:
            A box, sphere, cylinder or mesh (a BVH of its triangles), in its own frame.
        """
        if self.shape == "box":
            return coal.Box(*self.dimensions)
        if self.shape == "sphere":
            return coal.Sphere(self.dimensions[0])
        if self.shape == "cylinder":
            return coal.Cylinder(*self.dimensions)
        return coal.MeshLoader().load(str(self.mesh), np.array(self.dimensions))

    def placement(self) -> pin.SE3:
        """The obstacle's pose in the world.

        Returns:
            Its frame's placement [m].
        """
        x, y, z, w = self.quaternion
        return pin.SE3(pin.Quaternion(w, x, y, z).toRotationMatrix(), np.array(self.position))


@dataclass(frozen=True)
class Obstacles:
    """The obstacles of a scene and its floor.

    Attributes:
        items: the obstacles, in the file's order.
        floor: the floor's height z [m] (None: no floor).
        source: the file they were read from, if any.
    """

    items: tuple[Obstacle, ...] = ()
    floor: float | None = None
    source: Path | None = None


class _Reader:
    """Checks of one obstacles file: each error names the file and the item."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, where: str, what: str) -> ObstacleFileError:
        return ObstacleFileError(f"{self.path}: {where}: {what}")

    def numbers(self, where: str, key: str, value: object, size: int) -> tuple[float, ...]:
        """A list of ``size`` finite numbers (a bare number if size is 1)."""
        items = [value] if size == 1 and not isinstance(value, list) else value
        if (
            not isinstance(items, list)
            or len(items) != size
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in items)
        ):
            expected = "a number" if size == 1 else f"a list of {size} numbers"
            raise self.fail(where, f"{key!r} must be {expected}, got {json.dumps(value)}")
        out = tuple(float(v) for v in items)
        if not all(math.isfinite(v) for v in out):
            raise self.fail(where, f"{key!r} holds NaN or inf: {value}")
        return out

    def positive(self, where: str, key: str, value: object, size: int) -> tuple[float, ...]:
        out = self.numbers(where, key, value, size)
        if min(out) <= 0:
            raise self.fail(where, f"{key!r} must be > 0 [m], got {value}")
        return out

    def orientation(self, where: str, item: Mapping[str, Any]) -> tuple[float, ...]:
        """The unit quaternion (x, y, z, w) of ``rpy`` or ``quaternion`` (identity without either)."""
        if "rpy" in item and "quaternion" in item:
            raise self.fail(where, "give 'rpy' or 'quaternion', not both")
        if "rpy" in item:
            rpy = np.array(self.numbers(where, "rpy", item["rpy"], 3))
            x, y, z, w = pin.Quaternion(pin.rpy.rpyToMatrix(rpy)).coeffs()
            return (float(x), float(y), float(z), float(w))
        if "quaternion" in item:
            q = self.numbers(where, "quaternion", item["quaternion"], 4)
            if abs(math.sqrt(sum(v * v for v in q)) - 1.0) > 1e-6:
                raise self.fail(where, f"'quaternion' (x, y, z, w) must be unit, got {list(q)}")
            return q
        return (0.0, 0.0, 0.0, 1.0)

    def obstacle(self, index: int, item: object) -> Obstacle:
        where = f"obstacle {index}"
        if not isinstance(item, dict):
            raise self.fail(where, f"must be an object, got {json.dumps(item)}")
        if isinstance(item.get("name"), str) and item["name"]:
            where = f"obstacle {index} ({item['name']!r})"
        for key in _COMMON:
            if key not in item:
                raise self.fail(where, f"{key!r} is missing")
        if not isinstance(item["name"], str) or not item["name"]:
            raise self.fail(where, f"'name' must be a non-empty string, got {json.dumps(item['name'])}")
        shape = item["shape"]
        if shape not in SHAPES:
            raise self.fail(where, f"unknown shape {json.dumps(shape)}; valid: {', '.join(SHAPES)}")
        required, optional = SHAPES[shape]
        unknown = sorted(set(item) - {*_COMMON, *_ORIENTATION, *required, *optional})
        if unknown:
            allowed = ", ".join((*_COMMON, *required, *optional, *_ORIENTATION))
            raise self.fail(where, f"unknown key {unknown[0]!r} for a {shape}; valid: {allowed}")
        for key in required:
            if key not in item:
                raise self.fail(where, f"{key!r} is missing (a {shape} needs {', '.join(required)})")
        dims, mesh = self.dimensions(where, shape, item)
        position = self.numbers(where, "position", item["position"], 3)
        quaternion = self.orientation(where, item)
        return Obstacle(item["name"], shape, dims, position, quaternion, mesh)

    def dimensions(
        self, where: str, shape: str, item: Mapping[str, Any]
    ) -> tuple[tuple[float, ...], Path | None]:
        """A shape's dimensions [m] (a mesh: its scale) and, for a mesh, its file."""
        if shape == "box":
            return self.positive(where, "size", item["size"], 3), None
        if shape == "sphere":
            return self.positive(where, "radius", item["radius"], 1), None
        if shape == "cylinder":
            radius = self.positive(where, "radius", item["radius"], 1)
            return radius + self.positive(where, "length", item["length"], 1), None
        if not isinstance(item["path"], str) or not item["path"]:
            raise self.fail(where, f"'path' must be a file name, got {json.dumps(item['path'])}")
        mesh = (self.path.parent / item["path"]).resolve()
        if not mesh.is_file():
            raise self.fail(where, f"mesh file not found: {mesh}")
        scale = self.positive(where, "scale", item.get("scale", [1.0, 1.0, 1.0]), 3)
        try:  # read once here, so that a file that is no mesh is named with its item
            coal.MeshLoader().load(str(mesh), np.array(scale))
        except (ValueError, RuntimeError):  # coal's message is assimp's, several lines long
            raise self.fail(
                where, f"cannot read the mesh {mesh} (a format assimp reads: STL, OBJ, DAE)"
            ) from None
        return scale, mesh

    def scene(self, data: object) -> Obstacles:
        if not isinstance(data, dict):
            raise self.fail("the file", 'must be an object {"floor": z, "obstacles": [...]}')
        unknown = sorted(set(data) - {"floor", "obstacles"})
        if unknown:
            raise self.fail("the file", f"unknown key {unknown[0]!r}; valid: floor, obstacles")
        items = data.get("obstacles", [])
        if not isinstance(items, list):
            raise self.fail("'obstacles'", f"must be a list, got {json.dumps(items)}")
        floor = data.get("floor")
        if floor is not None:
            floor = self.numbers("'floor'", "floor", floor, 1)[0]
        obstacles = tuple(self.obstacle(i, item) for i, item in enumerate(items))
        names = [o.name for o in obstacles]
        # "floor" is the floor's name in the colliding pairs
        clash = sorted({n for n in names if names.count(n) > 1 or n == "floor"})
        if clash:
            raise self.fail("'obstacles'", f"names must be unique and not 'floor': {clash[0]!r}")
        return Obstacles(obstacles, floor, self.path)


def load_obstacles(path: str | Path) -> Obstacles:
    """Read an obstacles file (the module's format).

    Args:
        path: the JSON file; mesh paths in it are relative to its folder.

    Returns:
        The obstacles and the floor.

    Raises:
        ObstacleFileError: the file cannot be read, is not JSON, or an item is wrong (naming it).
    """
    path = Path(path).expanduser()
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ObstacleFileError(f"cannot read the obstacles file {path}: {exc}") from None
    try:
        data = json.loads(text, parse_constant=lambda c: math.nan)  # NaN and Infinity: refused below
    except json.JSONDecodeError as exc:
        raise ObstacleFileError(f"{path}: not JSON: {exc}") from None
    except RecursionError:  # Python's parser recurses once per level of nesting
        raise ObstacleFileError(f"{path}: nested too deeply to be an obstacles file") from None
    return _Reader(path).scene(data)
