"""The robot's geometry for meshcat: URDF meshes resolved, a stick figure for a URDF without visuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import trimesh

from gbds import load_robot
from gbds.viewer.geometry import RobotGeometry
from tests.conftest import DATA


@pytest.mark.parametrize(("spec", "ext"), [("panda", ".dae"), ("so100", ".stl")])
def test_example_robot_data_meshes_resolve(spec: str, ext: str) -> None:
    robot = load_robot(spec)
    geometry = RobotGeometry(robot)
    objects = list(geometry.visual_model.geometryObjects)
    assert objects and all(Path(o.meshPath).is_file() and o.meshPath.endswith(ext) for o in objects)
    # the geometry follows the learned joints: the links move with q
    q0, q1 = robot.to_pinocchio(robot.home), robot.to_pinocchio(robot.sample(1, 0)[0])
    moved = [
        np.linalg.norm(np.subtract(a[0], b[0]))
        for a, b in zip(geometry.poses(q0), geometry.poses(q1), strict=True)
    ]
    assert max(moved) > 0.01


def test_stick_figure_for_a_urdf_without_visuals() -> None:
    robot = load_robot(DATA / "branchy.urdf", end_effector="tip_a", planar_base=((-1, 1), (-0.5, 0.5)))
    geometry = RobotGeometry(robot)
    names = [o.name for o in geometry.visual_model.geometryObjects]
    assert "end_effector" in names and sum(n.startswith("joint_") for n in names) == robot.n_joints
    q = robot.sample(1, 2)[0]
    tip = geometry.poses(robot.to_pinocchio(q))[names.index("end_effector")][0]
    np.testing.assert_allclose(tip, robot.fk(q), atol=1e-9)


def test_bounds_hold_every_mesh_vertex() -> None:
    """The box of the first view holds the robot's visuals, vertex by vertex, at any configuration."""
    robot = load_robot("so100", home=np.zeros(6))
    geometry = RobotGeometry(robot)
    q_pin = robot.to_pinocchio(robot.sample(1, 4)[0])
    lo, hi = geometry.bounds(q_pin)
    world = []
    poses = geometry.poses(q_pin)
    for obj, (position, (x, y, z, w)) in zip(geometry.visual_model.geometryObjects, poses, strict=True):
        mesh = trimesh.load(obj.meshPath, force="mesh")
        assert isinstance(mesh, trimesh.Trimesh)
        vertices = mesh.vertices * obj.meshScale
        world.append(vertices @ pin.Quaternion(w, x, y, z).toRotationMatrix().T + position)
    every = np.vstack(world)
    # the box holds every vertex, and not much more (each object's box turned with it)
    assert (every >= lo - 1e-9).all() and (every <= hi + 1e-9).all()
    assert (hi - lo <= 1.2 * np.ptp(every, axis=0) + 0.01).all()


def test_bounds_of_a_stick_figure_hold_its_end_effector() -> None:
    robot = load_robot(DATA / "branchy.urdf", end_effector="tip_a", planar_base=((-1, 1), (-0.5, 0.5)))
    q = robot.sample(1, 5)[0]
    lo, hi = RobotGeometry(robot).bounds(robot.to_pinocchio(q))
    tip = robot.fk(q)
    assert (tip > lo).all() and (tip < hi).all()  # inside, with the end-effector's sphere around it


_DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_images><image id="tex"><init_from>TEXTURE</init_from></image></library_images>
  <library_geometries><geometry id="tri"><mesh>
    <source id="pos"><float_array id="pos-a" count="9">0 0 0 0.1 0 0 0 0.1 0</float_array>
      <technique_common><accessor source="#pos-a" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#pos"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#tri"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


def _textured_arm(folder: Path, texture: str, mesh: str = "meshes/tri.dae") -> Path:
    """A two-joint arm whose one visual is a COLLADA triangle naming ``texture``."""
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    (folder / "meshes" / "tri.dae").write_text(_DAE.replace("TEXTURE", texture))
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    visual = f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual>'
    (folder / "arm.urdf").write_text(
        f'<robot name="arm"><link name="base"/><link name="l1">{visual}</link><link name="hand"/>'
        f'<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>{limit}'
        f'</joint><joint name="j2" type="revolute"><parent link="l1"/><child link="hand"/>'
        f'<origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>{limit}</joint></robot>'
    )
    return folder / "arm.urdf"


def _page(geometry: RobotGeometry) -> str:
    from gbds.viewer.server import MeshcatServer

    with MeshcatServer(port=0) as server:
        geometry.load(server.visualizer())
        return server.static_html()


def test_a_texture_outside_the_robots_folder_is_not_embedded(tmp_path: Path) -> None:
    import base64
    import gzip
    import re

    secret = tmp_path / "secret.txt"
    secret.write_bytes(b"root:x:0:0:not-an-image\n" * 4)
    png = b"\x89PNG\r\n\x1a\n" + bytes(64)  # an image by its first bytes, as browsers and the check tell
    (tmp_path / "robot" / "meshes").mkdir(parents=True)
    (tmp_path / "robot" / "meshes" / "skin.png").write_bytes(png)

    def scene_bytes(page: str) -> bytes:
        (scene,) = re.findall(r'id="gbds-scene" type="application/octet-stream">([^<]*)<', page)
        return gzip.decompress(base64.b64decode(scene))

    for texture in (str(secret), "../../secret.txt", "skin.txt"):
        if texture == "skin.txt":  # inside the folder, but no image
            (tmp_path / "robot" / "meshes" / "skin.txt").write_bytes(secret.read_bytes())
        robot = load_robot(_textured_arm(tmp_path / "robot", texture))
        with pytest.warns(UserWarning, match=rf"texture {re.escape(texture)} is (outside|not an image)"):
            geometry = RobotGeometry(robot)
        assert all(
            o.name.startswith(("joint_", "link_", "end_")) for o in geometry.visual_model.geometryObjects
        )
        assert base64.b64encode(secret.read_bytes()) not in scene_bytes(_page(geometry))
    robot = load_robot(_textured_arm(tmp_path / "robot", "skin.png"))  # its own texture: embedded
    geometry = RobotGeometry(robot)
    assert base64.b64encode(png) in scene_bytes(_page(geometry))


def test_a_mesh_outside_the_robots_folder_is_not_read(tmp_path: Path) -> None:
    from gbds.exceptions import RobotFileError
    from gbds.robot.geometry import reduced_geometry

    elsewhere = tmp_path / "elsewhere"
    _textured_arm(elsewhere, "none.png")
    urdf = _textured_arm(tmp_path / "robot", "none.png", mesh=str(elsewhere / "meshes" / "tri.dae"))
    robot = load_robot(urdf)
    with pytest.raises(
        RobotFileError, match=r"mesh .*elsewhere/meshes/tri\.dae of .* is outside the robot's folder"
    ):
        reduced_geometry(robot, pin.GeometryType.VISUAL)
    with pytest.warns(UserWarning, match="is outside the robot's folder"):
        assert RobotGeometry(robot).visual_model.ngeoms == 4  # a stick figure
