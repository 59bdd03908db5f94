"""Loading a robot: a URDF description reduced to the joints being learned, as a :class:`Robot`.

:func:`load_robot` reads a description (built-in, file or example-robot-data), optionally adds the paper's
planar base (two prismatic joints, world-aligned), chooses the learned joints, locks every other joint at
the reference configuration, and sets the home posture q_home. Mimic joints are not modelled: a mimic
joint that would follow a learned joint and move the end-effector is refused, and so is a floating or
planar joint on the default chain (name the learned joints to hold it at its origin). The URDF is
checked first (:mod:`gbds.robot.urdf_check`), so that a bad file is named with its joint or link. A
default home posture that is singular or at a joint limit gives a :class:`~gbds.exceptions.GbdsWarning`
with a suggested one (:mod:`gbds.robot.home`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_vector
from gbds.exceptions import (
    GbdsWarning,
    InvalidInput,
    JointNotFound,
    NonFiniteError,
    RobotFileError,
    UnsupportedRobot,
)
from gbds.robot.arguments import LoadArguments, PlanarBase, checked_arguments, planar_base_ranges
from gbds.robot.chain import CONTINUOUS, unaligned_axis
from gbds.robot.descriptions import Description, resolve
from gbds.robot.home import home_warning
from gbds.robot.joints import frame_index
from gbds.robot.model import Robot
from gbds.robot.task_space import DEFAULT_ORIENTATION_SCALE
from gbds.robot.urdf_check import check_urdf

__all__ = ["add_planar_base", "load_robot"]


def add_planar_base(
    urdf: str,
    x_range: tuple[float, float] = (-1.5, 1.5),
    y_range: tuple[float, float] = (-1.5, 1.5),
    height: float = 0.0,
) -> str:
    """Add two prismatic joints ``base_x``, ``base_y`` (world-aligned) carrying the root link.

    The same construction as ``robots/coman/planar_base.xacro``, for robots given as plain URDF.

    Args:
        urdf: the robot's URDF text, with one root link.
        x_range: limits (lower, upper) [m] of ``base_x``.
        y_range: limits (lower, upper) [m] of ``base_y``.
        height: the root link's height [m] above the base.

    Returns:
        The URDF text with the base.
    """
    root = check_urdf(urdf, "the URDF text given to add_planar_base", line_numbers=False)
    children = {_child_link(j) for j in root.findall("joint")}
    roots = [link.get("name") for link in root.findall("link") if link.get("name") not in children]
    names = {j.get("name") for j in root.findall("joint")}
    if names & {"base_x", "base_y"}:
        raise UnsupportedRobot("the robot already has a joint named base_x or base_y")
    x_range, y_range = planar_base_ranges((x_range, y_range)) or (x_range, y_range)
    try:
        z_base = float(height)
    except (TypeError, ValueError):
        z_base = math.nan
    if not math.isfinite(z_base):
        raise InvalidInput(f"the planar base's height must be a finite number [m], got {height!r}")
    world, carriage = "gbds_world", "gbds_base_x_link"
    ET.SubElement(root, "link", name=world)
    ET.SubElement(root, "link", name=carriage)
    for name, parent, child, axis, (lo, hi), z in (
        ("base_x", world, carriage, "1 0 0", x_range, 0.0),
        ("base_y", carriage, str(roots[0]), "0 1 0", y_range, z_base),
    ):
        joint = ET.SubElement(root, "joint", name=name, type="prismatic")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(joint, "origin", xyz=f"0 0 {z!r}", rpy="0 0 0")
        ET.SubElement(joint, "axis", xyz=axis)
        ET.SubElement(
            joint, "limit", lower=repr(float(lo)), upper=repr(float(hi)), effort="100", velocity="1"
        )
    return ET.tostring(root, encoding="unicode")


def load_robot(
    spec: str | Path = "coman",
    end_effector: str | None = None,
    joints: str | Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
    planar_base: tuple[tuple[float, float], tuple[float, float]] | None = None,
    task_axes: str = "xyz",
    home: ArrayLike | None = None,
    xacro_args: Mapping[str, str] | None = None,
    package_dirs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None = None,
    name: str | None = None,
    orientation_scale: float = DEFAULT_ORIENTATION_SCALE,
    trust_xacro: bool = False,
) -> Robot:
    """Load a robot as a kinematics oracle.

    Thread-safe: xacro files are expanded one at a time and once per process while unchanged.

    Args:
        spec: ``"coman"``, a ``.urdf``/``.urdf.xacro`` path, or an example-robot-data name
            (``gbds robots``).
        end_effector: the frame whose position is learned (default: the robot's own, else the tip of its
            only longest chain).
        joints: the learned joints, one name or several (default: every 1-DOF joint moving the
            end-effector; for COMAN the paper's nine).
        locked: values [m, rad] of joints not learned (default: the robot's home, else 0).
        planar_base: ((x_lower, x_upper), (y_lower, y_upper)) [m]: adds prismatic joints ``base_x``,
            ``base_y``.
        task_axes: what is learned of the end-effector's pose: its world position's coordinates, e.g.
            ``"xyz"`` or ``"xy"`` for a planar arm; ``"pose"``, the position and the orientation (a
            rotation vector relative to the rotation at q_home, scaled by ``orientation_scale``); or
            ``"xyz+x"``/``"xyz+y"``/``"xyz+z"``, the position and the direction of that axis of the
            end-effector frame (5 degrees of freedom). See :mod:`gbds.robot.task_space`.
        home: the home posture q_home (n,) [m, rad] (default: the robot's home, else 0, clipped to the
            limits; a default that is singular or at a joint limit warns, suggesting another).
        xacro_args: xacro arguments, for ``.xacro`` descriptions.
        package_dirs: the folders ``package://`` mesh paths resolve against, one or several (default:
            the description's).
        name: the robot's name (default: the built-in or example-robot-data name, else the URDF's
            ``<robot name="...">``).
        orientation_scale: s [m/rad], how many metres of task space one radian of orientation weighs
            (finite, > 0; used by the task spaces with orientation).
        trust_xacro: let a xacro file run as xacro would run it: Python in its expressions, the
            environment, any file (default: the file is data, docs/robustness.md; not a robot spec key, so
            that no file can grant it).

    Returns:
        The robot, reduced to the learned joints.
    """
    args = checked_arguments(
        spec,
        end_effector,
        joints,
        locked,
        planar_base,
        task_axes,
        xacro_args,
        package_dirs,
        name,
        orientation_scale,
    )
    if not isinstance(trust_xacro, bool):
        raise InvalidInput(f"trust_xacro must be True or False, got {trust_xacro!r}")
    desc = resolve(args.spec, args.xacro_args, trust_xacro)
    if args.package_dirs is not None:
        desc = dataclasses.replace(desc, package_dirs=args.package_dirs)
    if args.name is not None:
        desc = dataclasses.replace(desc, name=args.name)
    robot = _load(desc, args, home)
    if home is None:
        message = home_warning(robot)
        if message is not None:
            warnings.warn(message, GbdsWarning, stacklevel=2)
    return robot


def _load(desc: Description, args: LoadArguments, home: ArrayLike | None) -> Robot:
    """The robot a checked description and checked arguments describe."""
    urdf, mimic = _robot_urdf(desc, args.planar_base)
    full = _build_model(urdf, desc)
    ee = args.end_effector or desc.end_effector or _default_end_effector(full)
    fid = frame_index(full, ee)
    support = {j for j in full.supports[full.frames[fid].parentJoint] if j > 0}
    if args.joints is None:
        _refuse_multi_dof_chain(full, support, ee)
        chosen_ids = _default_joints(full, desc, support, mimic, args.planar_base is not None)
    else:
        chosen_ids = _named_joints(full, args.joints, support, mimic, ee)
    if not chosen_ids:
        raise UnsupportedRobot(f"no 1-DOF joint moves the end-effector frame {ee!r}")
    chosen_names = {full.names[j] for j in chosen_ids}
    _check_mimic_joints(full, mimic, support, chosen_names, ee)
    q_ref = _reference_configuration(full, desc, args.locked, chosen_names)
    lock_ids = [j for j in range(1, full.njoints) if j not in set(chosen_ids)]
    locked_values = {  # mimic joints follow their leader; floating and planar joints stay at their origin
        full.names[j]: _joint_value(full, j, q_ref)
        for j in lock_ids
        if full.names[j] not in mimic and _one_value(full, j)
    }
    model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
    for j in range(1, model.njoints):
        if model.joints[j].nv != 1:
            unaligned_axis(model, j)  # raises UnsupportedRobot for multi-DOF joints
    return _with_home(desc, model, ee, args, home, urdf, locked_values, q_ref)


def _robot_urdf(desc: Description, planar_base: PlanarBase | None) -> tuple[str, dict[str, str]]:
    """The URDF text to build (checked; with the planar base, if asked) and its mimic joints."""
    source = str(desc.source) if desc.source is not None else f"the URDF of {desc.name}"
    expanded = desc.source is not None and desc.source.suffix == ".xacro"
    root = check_urdf(desc.urdf, f"{source} (after xacro)" if expanded else source, not expanded)
    urdf = desc.urdf
    if planar_base is not None:
        urdf = add_planar_base(urdf, *planar_base)
        root = check_urdf(urdf, f"{source} with the planar base", line_numbers=False)
    return urdf, _mimic_joints(root)


def _child_link(joint: ET.Element) -> str | None:
    child = joint.find("child")
    return child.get("link") if child is not None else None


def _mimic_joints(root: ET.Element) -> dict[str, str]:
    """Mimic joint name -> the joint it follows."""
    found = {}
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            found[str(joint.get("name"))] = str(mimic.get("joint"))
    return found


def _build_model(urdf: str, desc: Description) -> pin.Model:
    try:
        return pin.buildModelFromXML(urdf)
    except (RuntimeError, ValueError) as exc:  # what the checks of urdf_check do not foresee
        source = desc.source if desc.source is not None else desc.name
        raise RobotFileError(f"{source}: Pinocchio cannot build a model from the URDF ({exc})") from None


#: Pinocchio's multi-DOF joint models a URDF can hold -> the URDF's name for them.
_MULTI_DOF = {"JointModelFreeFlyer": "floating", "JointModelPlanar": "planar"}


def _multi_dof_refusal(model: pin.Model, j: int, where: str) -> UnsupportedRobot:
    """The error for a floating or planar joint (index j) that cannot be learned."""
    short = model.joints[j].shortname()
    kind = _MULTI_DOF.get(short, short.removeprefix("JointModel"))
    return UnsupportedRobot(
        f"joint {model.names[j]!r}{where} is a {kind} joint ({model.joints[j].nv} degrees of freedom); gbds "
        "learns 1-DOF joints (revolute, prismatic, continuous)"
    )


def _refuse_multi_dof_chain(full: pin.Model, support: set[int], ee: str) -> None:
    """Refuse a floating or planar joint on the default chain: dropping it silently would learn another
    robot; naming the joints to learn holds it at its origin."""
    for j in sorted(support):
        if full.joints[j].nv != 1:
            error = _multi_dof_refusal(full, j, f" on the chain to {ee!r}")
            raise UnsupportedRobot(
                f"{error}: name the joints to learn (joints=[...], --joints) to hold it at its origin, or "
                "choose another end-effector"
            )


def _default_end_effector(model: pin.Model) -> str:
    """The frame at the end of the longest chain; refuse when several chains tie."""
    parents = {f.parentFrame for f in model.frames}
    leaves = [i for i, f in enumerate(model.frames) if i not in parents and f.type == pin.FrameType.BODY]
    if not leaves:
        raise UnsupportedRobot("the robot has no link to use as end-effector")

    def depth(i: int) -> int:
        return sum(1 for j in model.supports[model.frames[i].parentJoint] if j > 0)

    best = max(depth(i) for i in leaves)
    tied = [i for i in leaves if depth(i) == best]
    if len({model.frames[i].parentJoint for i in tied}) > 1:
        names = ", ".join(model.frames[i].name for i in tied)
        raise UnsupportedRobot(
            f"the robot has several chains of equal length; choose an end-effector: {names}"
        )
    return str(model.frames[tied[0]].name)


def _default_joints(
    full: pin.Model, desc: Description, support: set[int], mimic: Mapping[str, str], planar_base: bool
) -> list[int]:
    """The joints learned by default: the description's own set where all of it moves the end-effector
    (COMAN: the paper's nine), else every 1-DOF joint that does and mimics none; with the planar base."""
    chosen_ids = [j for j in sorted(support) if full.joints[j].nv == 1 and full.names[j] not in mimic]
    if desc.joints is not None and all(full.getJointId(n) in support for n in desc.joints):
        chosen_ids = [full.getJointId(n) for n in desc.joints]
    if planar_base:
        chosen_ids = sorted({*chosen_ids, full.getJointId("base_x"), full.getJointId("base_y")})
    return chosen_ids


def _named_joints(
    full: pin.Model, joints: Sequence[str], support: set[int], mimic: Mapping[str, str], ee: str
) -> list[int]:
    """The ids of the joints the caller named, each moving the end-effector ``ee``, none twice."""
    joint_names = [full.names[j] for j in range(1, full.njoints)]
    chosen_ids = []
    for name in joints:
        if not full.existJointName(name):
            raise JointNotFound(name, joint_names)
        j = full.getJointId(name)
        if j not in support:
            raise InvalidInput(f"joint {name!r} does not move the end-effector frame {ee!r}")
        if name in mimic:
            raise UnsupportedRobot(f"joint {name!r} mimics {mimic[name]!r}; learn {mimic[name]!r} instead")
        if full.joints[j].nv != 1:
            raise _multi_dof_refusal(full, j, "")
        chosen_ids.append(j)
    if len(set(chosen_ids)) != len(chosen_ids):
        raise InvalidInput(f"joints are listed twice: {list(joints)}")
    return chosen_ids


def _check_mimic_joints(
    full: pin.Model, mimic: Mapping[str, str], support: set[int], chosen_names: set[str], ee: str
) -> None:
    """Refuse a mimic joint that follows a learned joint and moves the end-effector ``ee``."""
    for name, leader in mimic.items():
        if full.existJointName(name) and full.getJointId(name) in support and leader in chosen_names:
            raise UnsupportedRobot(
                f"joint {name!r} mimics the learned joint {leader!r} and moves {ee!r}; gbds does not model "
                "mimic joints: choose another end-effector or lock both"
            )


def _reference_configuration(
    full: pin.Model, desc: Description, locked: Mapping[str, float], chosen_names: set[str]
) -> FloatArray:
    """The full model's configuration at which it is reduced: each joint not learned at its locked value,
    else the description's home, else Pinocchio's neutral."""
    joint_names = [full.names[j] for j in range(1, full.njoints)]
    for name in locked:
        if not full.existJointName(name):
            raise JointNotFound(name, joint_names)
        if name in chosen_names:
            raise InvalidInput(f"joint {name!r} is both learned and locked")
        j = full.getJointId(name)
        if not _one_value(full, j):
            raise InvalidInput(f"{_multi_dof_refusal(full, j, '')}: it cannot be locked at one value")
    q_ref = pin.neutral(full)
    for j in range(1, full.njoints):
        name, jm = full.names[j], full.joints[j]
        value = locked.get(name, desc.home.get(name))
        if value is None or name in chosen_names:
            continue
        if jm.nq == 1:
            q_ref[jm.idx_q] = value
        elif jm.shortname() in CONTINUOUS:
            q_ref[jm.idx_q : jm.idx_q + 2] = (math.cos(value), math.sin(value))
    return np.asarray(q_ref)


def _one_value(model: pin.Model, j: int) -> bool:
    """Whether joint j has one value (revolute, prismatic, continuous), not a floating or planar pose."""
    return bool(model.joints[j].nq == 1 or model.joints[j].shortname() in CONTINUOUS)


def _joint_value(model: pin.Model, j: int, q: FloatArray) -> float:
    """The angle or displacement of a 1-DOF joint in Pinocchio's configuration q (continuous: atan2)."""
    jm = model.joints[j]
    if jm.shortname() in CONTINUOUS:
        return math.atan2(q[jm.idx_q + 1], q[jm.idx_q])
    return float(q[jm.idx_q]) if jm.nq == 1 else 0.0


def _with_home(
    desc: Description,
    model: pin.Model,
    ee: str,
    args: LoadArguments,
    home: ArrayLike | None,
    urdf: str,
    locked_values: Mapping[str, float],
    q_ref: FloatArray,
) -> Robot:
    """The robot at its home posture q_home: the caller's (which must lie within the joint limits), else
    the description's home of each learned joint, else 0, clipped to the limits."""
    order = [model.names[j] for j in range(1, model.njoints)]
    if home is None:
        home_q = np.array([desc.home.get(name, 0.0) for name in order])
    else:
        try:
            home_q = as_vector(home, len(order), "home")
        except NonFiniteError:
            bad = [
                n
                for n, v in zip(order, np.asarray(home, dtype=np.float64), strict=True)
                if not math.isfinite(v)
            ]
            raise NonFiniteError(f"home holds NaN or inf for joints {', '.join(bad)}") from None
    robot = Robot(desc, model, ee, args.task_axes, home_q, urdf, locked_values, q_ref, args.orientation_scale)
    if home is not None and not np.array_equal(robot.home, home_q):
        outside = [n for n, v, h in zip(order, home_q, robot.home, strict=True) if v != h]
        raise InvalidInput(f"home posture outside the joint limits for {', '.join(outside)}")
    return robot
