"""The URDF's geometry (visual or collision) on the learned joints, reduced the way ``load_robot`` reduced
the model.

The geometry is built on the full model of ``robot.urdf`` (with the planar base, if any; ``package://``
mesh paths resolved against the description's package folders) and reduced with the same locked joints at
``robot.reference_configuration``, so that ``robot.to_pinocchio(q)`` places it. A geometry object's
``parentFrame`` keeps the name of the URDF link it came from, and its ``parentJoint`` is the learned joint
that moves it (0: nothing moves it).
"""

from __future__ import annotations

import warnings

import pinocchio as pin

from gbds.exceptions import InvalidInput, RobotFileError
from gbds.robot.model import Robot

__all__ = ["collision_data", "no_cached_guess", "reduced_geometry"]


def reduced_geometry(robot: Robot, kind: pin.GeometryType) -> tuple[pin.Model, pin.GeometryModel]:
    """The robot's URDF geometry of one kind, on the reduced model.

    Args:
        robot: the robot.
        kind: ``pin.GeometryType.VISUAL`` or ``pin.GeometryType.COLLISION``.

    Returns:
        (model, geometry): the reduced model (its joints are ``robot.model``'s) and the geometry model on
        it; empty when the URDF has no elements of that kind.

    Raises:
        RobotFileError: the geometry cannot be built (a mesh that cannot be found or read).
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
