"""The viewer's obstacles and collision geometry: what the scene's commands place where the collision
checks see it (read from a standalone page's commands, without a browser), and the replay drawing the
robot by its collision geometry."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from gbds.cli.main import main
from gbds.exceptions import InvalidInput, ViewerError
from gbds.robot.geometry import reduced_geometry
from gbds.robot.obstacles import Obstacle, Obstacles, load_obstacles
from gbds.viewer.geometry import GEOMETRY_KINDS, RobotGeometry
from gbds.viewer.obstacles import OBSTACLES, draw_obstacles
from gbds.viewer.replay import replay
from gbds.viewer.server import MeshcatServer
from tests.browser import scene_commands, transforms
from tests.test_replay import make_run


def scene_file(tmp_path: Path) -> Path:
    """A scene of every shape, a mesh 2x scaled, and a floor at z = 0.1."""
    trimesh.creation.box(extents=[0.2, 0.2, 0.2]).export(tmp_path / "crate.stl")
    scene = {
        "obstacles": [
            {"name": "table", "shape": "box", "size": [0.6, 1.0, 0.04], "position": [0.45, 0.0, 0.7]},
            {"name": "ball", "shape": "sphere", "radius": 0.1, "position": [0.3, -0.4, 1.0]},
            {"name": "post", "shape": "cylinder", "radius": 0.05, "length": 1.2, "position": [0.6, 0.5, 0.6]},
            {
                "name": "crate",
                "shape": "mesh",
                "path": "crate.stl",
                "scale": [2.0, 2.0, 2.0],
                "position": [1, 0, 0],
            },
        ],
        "floor": 0.1,
    }
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene))
    return path


def page_commands(tmp_path: Path, obstacles: Obstacles) -> list[dict]:
    with MeshcatServer(port=0) as server:
        draw_obstacles(server.visualizer(), obstacles)
        return scene_commands(server.static_html())


def test_every_shape_where_the_checks_see_it(tmp_path: Path) -> None:
    obstacles = load_obstacles(scene_file(tmp_path))
    commands = page_commands(tmp_path, obstacles)
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    placed = transforms(commands)
    kinds = {
        name: objects[f"/meshcat/{OBSTACLES}/{name}"]["geometries"][0]["type"]
        for name in ("table", "ball", "post", "floor")
    }
    assert kinds == {
        "table": "BoxGeometry",
        "ball": "SphereGeometry",
        "post": "CylinderGeometry",
        "floor": "BoxGeometry",
    }
    for o in obstacles.items:
        T = placed[f"/meshcat/{OBSTACLES}/{o.name}"]
        np.testing.assert_allclose(T[:3, 3], o.position)
    # meshcat's cylinders run along y: the drawn y axis is the obstacle's z axis (the world's, here)
    np.testing.assert_allclose(placed[f"/meshcat/{OBSTACLES}/post"][:3, 1], [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(np.diag(placed[f"/meshcat/{OBSTACLES}/crate"])[:3], [2.0, 2.0, 2.0])
    floor = placed[f"/meshcat/{OBSTACLES}/floor"]
    assert floor[2, 3] < 0.1 and floor[2, 3] > 0.09  # its top face at the floor's height


def test_a_mesh_meshcat_cannot_draw_is_refused(tmp_path: Path) -> None:
    trimesh.creation.box().export(tmp_path / "crate.ply")
    odd = Obstacles(
        (Obstacle("crate", "mesh", (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), mesh=tmp_path / "crate.ply"),)
    )
    with pytest.raises(ViewerError, match="crate"):
        page_commands(tmp_path, odd)


def test_replay_draws_the_collision_geometry_and_the_obstacles(tmp_path: Path) -> None:
    robot = make_run(tmp_path / "run", {"spec": "panda"}, 300)
    html = replay(
        tmp_path / "run",
        html=tmp_path / "r.html",
        geometry="collision",
        obstacles=load_obstacles(scene_file(tmp_path)),
    )
    assert html is not None
    commands = scene_commands(html.read_text(encoding="utf-8"))
    paths = {c["path"] for c in commands if c["type"] == "set_object"}
    _, collision = reduced_geometry(robot, GEOMETRY_KINDS["collision"])
    _, visual = reduced_geometry(robot, GEOMETRY_KINDS["visual"])
    drawn = RobotGeometry(robot, "collision")
    assert [g.name for g in drawn.visual_model.geometryObjects] == [g.name for g in collision.geometryObjects]
    assert {f"/meshcat/{name}" for name in drawn.node_names} <= paths
    formats = {
        c["object"]["geometries"][0].get("format")
        for c in commands
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")
    }
    # panda's collision meshes are STL files, its visuals COLLADA: the page holds the former only
    assert "stl" in {a.meshPath.rsplit(".", 1)[-1].lower() for a in collision.geometryObjects}
    assert {a.meshPath.rsplit(".", 1)[-1].lower() for a in visual.geometryObjects} == {"dae"}
    assert "stl" in formats and "dae" not in formats
    assert f"/meshcat/{OBSTACLES}/table" in paths


def test_unknown_geometry_kind(tmp_path: Path) -> None:
    robot = make_run(tmp_path / "run", {"spec": "coman"}, 50)
    with pytest.raises(InvalidInput, match="geometry kind"):
        RobotGeometry(robot, "skeleton")


def test_gbds_replay_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    make_run(tmp_path / "run", {"spec": "coman"}, 200)
    scene = scene_file(tmp_path)
    out = tmp_path / "r.html"
    args = [
        "replay",
        str(tmp_path / "run"),
        "--html",
        str(out),
        "--collision-geometry",
        "--obstacles",
        str(scene),
    ]
    assert main(args) == 0
    commands = scene_commands(out.read_text(encoding="utf-8"))
    assert any(c["type"] == "set_object" and c["path"] == f"/meshcat/{OBSTACLES}/floor" for c in commands)
    bad = tmp_path / "bad.json"
    bad.write_text('{"obstacles": [{"name": "x", "shape": "cone", "position": [0, 0, 0]}]}')
    capsys.readouterr()
    assert main(["replay", str(tmp_path / "run"), "--html", str(out), "--obstacles", str(bad)]) != 0
    err = capsys.readouterr().err
    assert "bad.json" in err and "cone" in err
