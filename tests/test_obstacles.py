"""Obstacles files (gbds.robot.obstacles): what a good file gives, and each bad file refused with the file
and the item named."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

from gbds.exceptions import GbdsError, ObstacleFileError
from gbds.robot.obstacles import load_obstacles


def write(tmp_path: Path, data: Any, name: str = "scene.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def box(**extra: Any) -> dict[str, Any]:
    return {"name": "table", "shape": "box", "size": [0.6, 1.0, 0.04], "position": [0.5, 0.0, 0.7], **extra}


def test_a_good_file_gives_each_shape_its_dimensions_and_pose(tmp_path: Path) -> None:
    trimesh.creation.box(extents=(1.0, 2.0, 3.0)).export(tmp_path / "block.stl")
    path = write(
        tmp_path,
        {
            "floor": 0.25,
            "obstacles": [
                box(rpy=[0.0, 0.0, math.pi / 2]),
                {"name": "ball", "shape": "sphere", "radius": 0.1, "position": [0, 0, 1]},
                {"name": "post", "shape": "cylinder", "radius": 0.05, "length": 1.2, "position": [1, 1, 0]},
                {
                    "name": "block",
                    "shape": "mesh",
                    "path": "block.stl",
                    "scale": [0.1, 0.1, 0.1],
                    "position": [2, 0, 0],
                    "quaternion": [0, 0, 1, 0],
                },
            ],
        },
    )
    scene = load_obstacles(path)
    assert scene.floor == 0.25 and scene.source == path
    table, ball, post, block = scene.items
    assert table.dimensions == (0.6, 1.0, 0.04) and ball.dimensions == (0.1,)
    assert post.dimensions == (0.05, 1.2) and block.mesh == (tmp_path / "block.stl").resolve()
    # rpy yaw of 90 degrees turns the table's x axis onto the world's y axis
    np.testing.assert_allclose(table.placement().rotation @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(block.placement().rotation @ [1, 0, 0], [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(block.placement().translation, [2, 0, 0])
    # the mesh is read at its scale: a 1 x 2 x 3 box scaled by 0.1
    mesh = block.geometry()
    mesh.computeLocalAABB()
    np.testing.assert_allclose(np.asarray(mesh.aabb_local.max_) * 2, [0.1, 0.2, 0.3], atol=1e-9)
    assert load_obstacles(write(tmp_path, {}, "empty.json")).items == ()


T0 = "obstacle 0 ('table'): "


@pytest.mark.parametrize(
    ("data", "says"),
    [
        ({"obstacles": [box(shape="cone")]}, T0 + 'unknown shape "cone"'),
        ({"obstacles": [{"name": "table", "shape": "box", "position": [0, 0, 0]}]}, T0 + "'size' is missing"),
        ({"obstacles": [box(size=[0.6, 1.0])]}, T0 + "'size' must be a list of 3 numbers"),
        ({"obstacles": [box(size=[0.6, -1.0, 0.04])]}, T0 + "'size' must be > 0"),
        ({"obstacles": [box(colour="red")]}, T0 + "unknown key 'colour'"),
        ({"obstacles": [box(rpy=[0, 0, 0], quaternion=[0, 0, 0, 1])]}, T0 + "give 'rpy' or 'quaternion'"),
        ({"obstacles": [box(quaternion=[0, 0, 0, 2])]}, T0 + "'quaternion' (x, y, z, w) must be unit"),
        ({"obstacles": [box(position=[0, 0])]}, T0 + "'position' must be a list of 3 numbers"),
        ({"obstacles": [box(name="")]}, "obstacle 0: 'name' must be a non-empty string"),
        (
            {"obstacles": [box(), {"name": "ball", "shape": "sphere", "radius": 0, "position": [0, 0, 0]}]},
            "obstacle 1 ('ball'): 'radius' must be > 0",
        ),
        ({"obstacles": [box(), box()]}, "names must be unique and not 'floor': 'table'"),
        ({"obstacles": [box()], "table": 1}, "the file: unknown key 'table'"),
        ({"floor": "low"}, "'floor' must be a number"),
        ([box()], "the file: must be an object"),
    ],
)
def test_bad_items_are_refused_naming_the_file_and_the_item(tmp_path: Path, data: Any, says: str) -> None:
    path = write(tmp_path, data)
    with pytest.raises(ObstacleFileError) as info:
        load_obstacles(path)
    assert str(info.value).startswith(f"{path}: ")
    assert says in str(info.value)
    assert isinstance(info.value, GbdsError)


def test_nan_and_infinity_are_refused(tmp_path: Path) -> None:
    text = json.dumps({"obstacles": [box()]}).replace("0.04", "NaN")
    with pytest.raises(ObstacleFileError, match=r"obstacle 0 \('table'\): 'size' holds NaN"):
        load_obstacles(write(tmp_path, text))
    with pytest.raises(ObstacleFileError, match="'floor' holds NaN or inf"):
        load_obstacles(write(tmp_path, '{"floor": -Infinity}'))


def test_a_missing_or_unreadable_mesh_is_refused(tmp_path: Path) -> None:
    item = {"name": "shelf", "shape": "mesh", "path": "shelf.stl", "position": [0, 0, 0]}
    path = write(tmp_path, {"obstacles": [item]})
    with pytest.raises(ObstacleFileError, match=r"obstacle 0 \('shelf'\): mesh file not found: .*shelf.stl"):
        load_obstacles(path)
    (tmp_path / "shelf.stl").write_text("not a mesh")
    with pytest.raises(ObstacleFileError, match="cannot read the mesh"):
        load_obstacles(path)


def test_a_file_that_is_missing_or_not_json_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ObstacleFileError, match="cannot read the obstacles file"):
        load_obstacles(tmp_path / "nothing.json")
    with pytest.raises(ObstacleFileError, match="not JSON"):
        load_obstacles(write(tmp_path, "{obstacles: []"))
