"""The URDF's geometry (visual or collision) on the learned joints, reduced the way ``load_robot`` reduced
the model.

The geometry is built on the full model of ``robot.urdf`` (with the planar base, if any; ``package://``
mesh paths resolved against the description's package folders) and reduced with the same locked joints at
``robot.reference_configuration``, so that ``robot.to_pinocchio(q)`` places it. A geometry object's
``parentFrame`` keeps the name of the URDF link it came from, and its ``parentJoint`` is the learned joint
that moves it (0: nothing moves it). Meshes are read only from the robot's package roots
(:func:`package_roots`): a URDF naming a file elsewhere is refused, so that a robot file cannot make gbds
read, or the viewer embed, a local file.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import coal
import pinocchio as pin

from gbds.exceptions import InvalidInput, RobotFileError
from gbds.robot.model import Robot

__all__ = ["collision_data", "inside_roots", "no_cached_guess", "package_roots", "reduced_geometry"]

_PACKAGE = re.compile(r"package://([^/\s\"'<>]+)/")


def package_roots(robot: Robot) -> tuple[Path, ...]:
    """The folders a robot's meshes and their textures may be read from.

    Args:
        robot: the robot.

    Returns:
        The description's own folder and, for each package its URDF names (``package://NAME/...``), the
        folder NAME in each package folder that holds one; resolved.
    """
    desc = robot.description
    roots = [desc.source.parent] if desc.source is not None else []
    for name in dict.fromkeys(_PACKAGE.findall(robot.urdf)):
        if name not in (".", ".."):
            roots += [Path(d) / name for d in desc.package_dirs if (Path(d) / name).is_dir()]
    return tuple(dict.fromkeys(r.resolve() for r in roots))


def inside_roots(path: str | Path, roots: tuple[Path, ...]) -> bool:
    """Whether a file (symbolic links followed) lies in one of the folders.

    Args:
        path: the file.
        roots: resolved folders (:func:`package_roots`).

    Returns:
        True if it does.
    """
    resolved = Path(path).resolve()
    return any(resolved.is_relative_to(root) for root in roots)


def reduced_geometry(robot: Robot, kind: pin.GeometryType) -> tuple[pin.Model, pin.GeometryModel]:
    """The robot's URDF geometry of one kind, on the reduced model.

    Args:
        robot: the robot.
        kind: ``pin.GeometryType.VISUAL`` or ``pin.GeometryType.COLLISION``.

    Returns:
        (model, geometry): the reduced model (its joints are ``robot.model``'s) and the geometry model on
        it; empty when the URDF has no elements of that kind.

    Raises:
        RobotFileError: the geometry cannot be built (a mesh that cannot be found or read, or outside the
            robot's package roots).
        InvalidInput: ``robot.urdf`` does not reduce to ``robot.model`` (a robot not built by
            ``load_robot``).
    """
    dirs = [str(d) for d in robot.description.package_dirs]
    full = pin.buildModelFromXML(robot.urdf)
    try:
        geometry = pin.buildGeomFromUrdfString(full, robot.urdf, kind, package_dirs=dirs)
    except (RuntimeError, ValueError) as exc:
        raise RobotFileError(f"{robot.name}: no {kind.name.lower()} geometry ({exc})") from None
    lock = [j for j in range(1, full.njoints) if full.names[j] not in robot.joint_names]
    roots = package_roots(robot)
    for obj in geometry.geometryObjects:
        is_mesh = isinstance(obj.geometry, coal.BVHModelBase | coal.ConvexBase)  # else a primitive
        if is_mesh and obj.meshPath and not inside_roots(obj.meshPath, roots):
            raise RobotFileError(
                f"{robot.name}: mesh {obj.meshPath} of {obj.name} is outside the robot's folder and package "
                f"folders ({', '.join(map(str, roots)) or 'none'}): gbds reads no mesh from elsewhere"
            )
    if lock:
        model, geometry = pin.buildReducedModel(full, geometry, lock, robot.reference_configuration)
    else:
        model = full
    if list(model.names) != list(robot.model.names) or model.nq != robot.model.nq:
        raise InvalidInput(f"{robot.name}: the {kind.name.lower()} model's joints differ from the robot's")
    return model, geometry


def collision_data(geometry: pin.GeometryModel) -> pin.GeometryData:
    """The data of a geometry model for collision checks whose answers do not depend on what was checked
    before.

    coal starts each pair's GJK from the previous call's answer by default; from that cached guess it
    misjudged 1 in 3000 random COMAN postures, depending on the posture checked before (one called free
    had two cylinders 5 cm into each other). Each pair starts from coal's default guess instead.

    Args:
        geometry: the geometry model, with its collision pairs.

    Returns:
        Its ``GeometryData``.
    """
    data = pin.GeometryData(geometry)
    no_cached_guess(data)
    return data


def no_cached_guess(data: pin.GeometryData) -> None:
    """Make each pair of ``data`` start GJK from coal's default guess (:func:`collision_data` says why).

    Args:
        data: a geometry data, changed in place (e.g. one of a pool's).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # coal 3 deprecates the flag, still honoured
        for request in data.collisionRequests:
            request.enable_cached_gjk_guess = False
