"""The robot's geometry for meshcat: its URDF visuals on the learned joints, or a stick figure.

The visuals are built on the full model (``package://`` paths resolved against the description's package
folders) and reduced the way ``load_robot`` reduced the model, at ``robot.reference_configuration``, so
that the configurations of ``robot.to_pinocchio`` apply. A COLLADA mesh's textures are embedded in the
scene (pinocchio's bridge reads its ``<init_from>`` files): each must be an image inside the robot's
package roots (:func:`~gbds.robot.geometry.package_roots`), else the robot is drawn as a stick figure.
"""

from __future__ import annotations

import itertools
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds.exceptions import GbdsWarning, InvalidInput, RobotFileError, ViewerError
from gbds.robot.geometry import inside_roots, package_roots, reduced_geometry
from gbds.robot.model import Robot
from gbds.viewer._meshcat import MeshcatVisualizer, meshcat
from gbds.viewer.scene import ROBOT

__all__ = ["GEOMETRY_KINDS", "RobotGeometry"]

_COLLADA_IMAGES = "{http://www.collada.org/2005/11/COLLADASchema}library_images"
#: The first bytes of the image formats a texture may be (PNG, JPEG, GIF, BMP, WebP).
_IMAGE_MAGIC = (b"\x89PNG", b"\xff\xd8\xff", b"GIF8", b"BM", b"RIFF")


def _check_textures(robot: Robot, visuals: pin.GeometryModel) -> None:
    """Refuse a COLLADA mesh whose texture is not an image inside the robot's package roots, as
    pinocchio's meshcat bridge would find it (relative to the mesh's folder)."""
    roots = package_roots(robot)
    for obj in visuals.geometryObjects:
        mesh = Path(obj.meshPath)
        if mesh.suffix.lower() != ".dae":
            continue
        try:
            images = ET.parse(mesh).find(_COLLADA_IMAGES)
        except (ET.ParseError, OSError) as exc:
            raise RobotFileError(f"{mesh}: not a readable COLLADA file ({exc})") from None
        for element in images.iter() if images is not None else ():
            if "init_from" not in element.tag or not element.text:
                continue
            texture = Path(element.text)
            path = texture if texture.is_absolute() else mesh.parent / texture
            if not inside_roots(path, roots):
                raise RobotFileError(
                    f"{mesh}: texture {element.text} is outside the robot's folder and package folders; gbds "
                    "embeds no file a robot names elsewhere"
                )
            try:
                with path.open("rb") as f:
                    head = f.read(4)
            except OSError:
                raise RobotFileError(f"{mesh}: texture {element.text} cannot be read") from None
            if not head.startswith(_IMAGE_MAGIC):
                raise RobotFileError(
                    f"{mesh}: texture {element.text} is not an image (PNG, JPEG, GIF, BMP, WebP)"
                )


def _skeleton(model: pin.Model, frame_id: int) -> pin.GeometryModel:
    """A stick figure: a sphere per joint, a cylinder from each joint to the next and to the end-effector."""
    segments: list[tuple[int, FloatArray]] = [
        (int(model.parents[j]), np.array(model.jointPlacements[j].translation))
        for j in range(1, model.njoints)
    ]
    frame = model.frames[frame_id]
    segments.append((int(frame.parentJoint), np.array(frame.placement.translation)))
    lengths = [float(np.linalg.norm(v)) for _, v in segments if np.linalg.norm(v) > 1e-9]
    radius = float(np.clip(0.08 * np.median(lengths), 0.004, 0.03)) if lengths else 0.02
    geom = pin.GeometryModel()

    def add(name: str, joint: int, placement: pin.SE3, shape: Any, color: Sequence[float]) -> None:
        obj = pin.GeometryObject(name, joint, placement, shape)
        obj.meshColor = np.array(color, dtype=np.float64)
        geom.addGeometryObject(obj)

    for j in range(1, model.njoints):
        add(f"joint_{model.names[j]}", j, pin.SE3.Identity(), coal.Sphere(1.6 * radius), (0.2, 0.3, 0.8, 1.0))
    for i, (parent, v) in enumerate(segments):
        length = float(np.linalg.norm(v))
        if length <= 1e-9:
            continue
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), v / length).toRotationMatrix()
        add(
            f"link_{i}",
            parent,
            pin.SE3(rotation, v / 2),
            coal.Cylinder(radius, length),
            (0.7, 0.7, 0.75, 1.0),
        )
    add(
        "end_effector",
        int(frame.parentJoint),
        frame.placement,
        coal.Sphere(1.3 * radius),
        (0.9, 0.5, 0.1, 1.0),
    )
    return geom


#: What :class:`RobotGeometry` draws: the URDF's ``<visual>`` or its ``<collision>`` elements.
GEOMETRY_KINDS = {"visual": pin.GeometryType.VISUAL, "collision": pin.GeometryType.COLLISION}


class RobotGeometry:
    """The robot's visual (or collision) geometry on the learned joints, for meshcat.

    Builds the URDF's visuals (primitives and meshes, ``package://`` paths resolved against the
    description's folders) on the full model and reduces it the way ``load_robot`` did, so that the
    configurations of ``robot.to_pinocchio`` apply. A URDF without visuals, or with meshes that cannot be
    found (a warning then), gets a stick figure. With ``kind="collision"`` it draws what the collision
    checks see (:mod:`gbds.robot.collision`) in place of the visuals.

    Args:
        robot: The robot.
        kind: ``"visual"`` or ``"collision"``.

    Raises:
        ViewerError: The reduced visual model's joints differ from the robot's.
        InvalidInput: An unknown kind.
    """

    def __init__(self, robot: Robot, kind: str = "visual") -> None:
        if kind not in GEOMETRY_KINDS:
            raise InvalidInput(f"geometry kind must be one of {', '.join(GEOMETRY_KINDS)}, got {kind!r}")
        try:
            model, visuals = reduced_geometry(robot, GEOMETRY_KINDS[kind])
            _check_textures(robot, visuals)
        except RobotFileError as exc:
            warnings.warn(f"{exc}; drawing a stick figure", GbdsWarning, stacklevel=2)
            model, visuals = robot.model, pin.GeometryModel()
        except InvalidInput as exc:
            raise ViewerError(str(exc)) from None
        if visuals.ngeoms == 0:
            visuals = _skeleton(model, robot.frame_id)
        self.model = model
        self.visual_model = visuals
        self.data = model.createData()
        self.visual_data = pin.GeometryData(visuals)
        self._viz: MeshcatVisualizer | None = None

    def load(self, vis: meshcat.Visualizer) -> None:
        """Send the geometry to the scene, under ``vis["robot"]``.

        Args:
            vis: The scene's root.
        """
        viz = MeshcatVisualizer(
            self.model, None, self.visual_model, data=self.data, visual_data=self.visual_data
        )
        viz.initViewer(viewer=vis)
        with warnings.catch_warnings():
            # meshcat 0.3.2 has get_image; pinocchio still warns for viewers it did not create
            warnings.filterwarnings("ignore", message=".*get_image.*")
            viz.loadViewerModel(rootNodeName=ROBOT)
        self._viz = viz

    @property
    def node_names(self) -> list[str]:
        """Scene paths of the geometry objects, relative to the visualizer's root."""
        return [f"{ROBOT}/visuals/{g.name}" for g in self.visual_model.geometryObjects]

    def display(self, q_pin: ArrayLike) -> None:
        """Place the robot in the scene it was loaded into.

        Args:
            q_pin: Pinocchio's configuration (nq,) (``robot.to_pinocchio(q)``).

        Raises:
            ViewerError: Called before :meth:`load`.
        """
        if self._viz is None:
            raise ViewerError("RobotGeometry.display before load")
        self._viz.display(np.asarray(q_pin, dtype=np.float64))

    def poses(self, q_pin: ArrayLike) -> list[tuple[list[float], list[float]]]:
        """The geometry objects' poses in the world.

        Args:
            q_pin: Pinocchio's configuration (nq,) (``robot.to_pinocchio(q)``).

        Returns:
            Per geometry object (in the order of :attr:`node_names`): its position (3,) [m] and quaternion
            (x, y, z, w).
        """
        pin.forwardKinematics(self.model, self.data, np.asarray(q_pin, dtype=np.float64))
        pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)
        out = []
        for M in self.visual_data.oMg:
            out.append((M.translation.tolist(), pin.Quaternion(M.rotation).coeffs().tolist()))
        return out

    def bounds(self, q_pin: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The box around the robot's visuals in the world, at one configuration.

        Args:
            q_pin: Pinocchio's configuration (nq,) (``robot.to_pinocchio(q)``).

        Returns:
            Lower and upper corners (3,), (3,) [m] of the geometry objects' boxes placed in the world
            (the joints' positions for a model without geometry).
        """
        q = np.asarray(q_pin, dtype=np.float64)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)
        points = [np.array([M.translation for M in self.data.oMi])]
        for obj, M in zip(self.visual_model.geometryObjects, self.visual_data.oMg, strict=True):
            shape = obj.geometry
            shape.computeLocalAABB()
            lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
            corners = np.array(list(itertools.product(*zip(lo, hi, strict=True))))
            points.append(corners @ M.rotation.T + M.translation)
        box = np.vstack(points)
        return box.min(axis=0), box.max(axis=0)
