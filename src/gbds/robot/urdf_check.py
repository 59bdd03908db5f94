"""Checks of URDF text that name the joint or link, before Pinocchio (and urdfdom) see it.

urdfdom reports a bad URDF on stderr and Pinocchio then says only "not a valid URDF model"; these checks
find what urdfdom refuses (malformed XML, a moving joint without ``<limit>``, a joint whose parent or
child link does not exist, names given twice, no ``<robot>`` root, numbers that are not numbers, a tree
with several roots or a cycle), and what it accepts but cannot mean (a moving joint's axis ``0 0 0``,
which it would normalise to NaN; a ``<mimic>`` of a joint that does not exist), and raise one
:class:`~gbds.exceptions.RobotFileError` line naming the file, the element and, for files, its line.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from typing import NoReturn, Protocol
from xml.parsers import expat

from gbds.exceptions import RobotFileError

__all__ = ["JOINT_TYPES", "check_urdf", "parse_urdf", "urdf_robot_name"]


class _Fail(Protocol):
    """check_urdf's ``fail(problem, tag, name)``: raise the problem, at the element's line."""

    def __call__(self, problem: str, tag: str = "", name: str = "") -> NoReturn: ...


#: The joint types of the URDF specification.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: Joint types that need a ``<limit>`` (urdfdom refuses them without one).
_LIMITED = ("revolute", "prismatic")
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
#: Attributes holding numbers, by child element of a joint (three numbers where marked).
_JOINT_NUMBERS = {
    "origin": (("xyz", 3), ("rpy", 3)),
    "axis": (("xyz", 3),),
    "limit": (("lower", 1), ("upper", 1), ("effort", 1), ("velocity", 1)),
    "dynamics": (("damping", 1), ("friction", 1)),
    "calibration": (("rising", 1), ("falling", 1)),
    "mimic": (("multiplier", 1), ("offset", 1)),
}


def parse_urdf(text: str, source: str) -> ET.Element:
    """Parse URDF text into its ``<robot>`` element, namespaces dropped from the tags.

    Args:
        text: the URDF text.
        source: what to call it in messages (the file's path, or "the URDF text").

    Returns:
        The root element.

    Raises:
        RobotFileError: for empty text, malformed XML (with its line and column) or another root element.
    """
    if not text.strip():
        raise RobotFileError(f"{source} is empty: a URDF is XML text with a <robot> element")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line, column = exc.position
        reason = expat.ErrorString(exc.code) if isinstance(exc.code, int) else "not XML"
        if reason == "no element found":  # expat's words for text that ends inside an element
            reason = "the text ends before every element is closed"
        raise RobotFileError(f"malformed URDF {source}: line {line}, column {column + 1}: {reason}") from None
    except ValueError as exc:  # e.g. an encoding the text cannot have
        raise RobotFileError(f"malformed URDF {source}: {exc}") from None
    for element in root.iter():
        if isinstance(element.tag, str) and element.tag.startswith("{"):
            element.tag = element.tag.split("}", 1)[1]
    if root.tag != "robot":
        raise RobotFileError(f"malformed URDF {source}: the root element is <{root.tag}>, not <robot>")
    return root


def urdf_robot_name(text: str) -> str | None:
    """The ``name`` of a URDF's ``<robot>`` element, if the text parses.

    Args:
        text: the URDF text.

    Returns:
        The name, or None (malformed text, no name: the checks of :func:`check_urdf` say why later).
    """
    try:
        root = parse_urdf(text, "")
    except RobotFileError:
        return None
    name = root.get("name")
    return name.strip() or None if name else None


def check_urdf(text: str, source: str, line_numbers: bool = True) -> ET.Element:
    """Check URDF text for what urdfdom would refuse, naming the joint or link.

    Args:
        text: the URDF text.
        source: what to call it in messages (the file's path; "... (after xacro)" for xacro output).
        line_numbers: whether to say on which line of ``text`` an element starts (not for xacro output,
            whose lines are not the user's).

    Returns:
        The parsed ``<robot>`` element (namespaces dropped from the tags).

    Raises:
        RobotFileError: one line naming the file and the problem.
    """
    root = parse_urdf(text, source)

    def fail(problem: str, tag: str = "", name: str = "") -> NoReturn:
        where = _line_of(text, tag, name) if line_numbers and tag else None
        raise RobotFileError(f"{source}{f' (line {where})' if where else ''}: {problem}")

    if not (root.get("name") or "").strip():
        fail('the <robot> element has no name: write <robot name="...">')
    links = _named(root.findall("link"), "link", fail)
    if not links:
        fail("the URDF has no <link>: a robot needs at least one")
    parent_link: dict[str, str] = {}
    parent_joint: dict[str, str] = {}
    joints = _named(root.findall("joint"), "joint", fail)
    for name, joint in joints.items():
        kind = _joint_type(joint, name, fail)
        parent, child = (_end_link(joint, end, name, links, fail) for end in ("parent", "child"))
        if parent == child:
            fail(f"joint {name!r} connects link {parent!r} to itself", "joint", name)
        if child in parent_joint:
            fail(
                f"link {child!r} is the child of two joints, {parent_joint[child]!r} and {name!r}: "
                "a URDF is a tree",
                "joint",
                name,
            )
        parent_link[child], parent_joint[child] = parent, name
        if kind in _LIMITED and joint.find("limit") is None:
            fail(
                f'{kind} joint {name!r} has no <limit>: give it <limit lower="..." upper="..." '
                'effort="..." velocity="..."/>' + (" (or make it continuous)" if kind == "revolute" else ""),
                "joint",
                name,
            )
        _check_numbers(joint, name, fail)
        _check_meaning(joint, name, kind, joints, fail)
    _check_tree(list(links), parent_link, fail)
    return root


def _joint_type(joint: ET.Element, name: str, fail: _Fail) -> str:
    kind = (joint.get("type") or "").strip()
    if not kind:
        fail(
            f'joint {name!r} has no type: write type="revolute" (or {", ".join(JOINT_TYPES[1:])})',
            "joint",
            name,
        )
    if kind not in JOINT_TYPES:
        fail(
            f"joint {name!r} has the unknown type {kind!r}; URDF joints are {', '.join(JOINT_TYPES)}",
            "joint",
            name,
        )
    return kind


def _attr(element: ET.Element | None, key: str) -> str:
    return (element.get(key) or "").strip() if element is not None else ""


def _named(elements: Iterable[ET.Element], tag: str, fail: _Fail) -> dict[str, ET.Element]:
    """The ``<link>`` or ``<joint>`` elements by name; a missing or repeated name fails."""
    found: dict[str, ET.Element] = {}
    for i, element in enumerate(elements, start=1):
        name = (element.get("name") or "").strip()
        if not name:
            fail(f"<{tag}> number {i} of the URDF has no name")
        if name in found:
            fail(f"two {tag}s are named {name!r}", tag, name)
        found[name] = element
    return found


def _end_link(joint: ET.Element, end: str, name: str, links: dict[str, ET.Element], fail: _Fail) -> str:
    """The parent or child link of a joint, which must exist."""
    link = _attr(joint.find(end), "link")
    if not link:
        fail(f'joint {name!r} has no <{end} link="..."/>', "joint", name)
    if link not in links:
        fail(f"joint {name!r} names the {end} link {link!r}, which the URDF does not have", "joint", name)
    return link


def _check_numbers(joint: ET.Element, name: str, fail: _Fail) -> None:
    """Numbers where the URDF wants numbers: origin, axis, limit, dynamics, calibration, mimic."""
    for tag, attributes in _JOINT_NUMBERS.items():
        element = joint.find(tag)
        if element is None:
            continue
        for key, count in attributes:
            value = element.get(key)
            if value is None:
                if tag == "limit" and key in ("effort", "velocity"):
                    fail(
                        f'the <limit> of joint {name!r} has no {key}="...": '
                        "a URDF limit needs effort and velocity",
                        "joint",
                        name,
                    )
                continue
            parts = value.split() if count == 3 else [value]
            if len(parts) != count or not all(_is_number(p) for p in parts):
                want = "three numbers" if count == 3 else "a number"
                fail(f'joint {name!r}: <{tag} {key}="{value}"> must be {want}', "joint", name)
    mimic = joint.find("mimic")
    if mimic is not None and not _attr(mimic, "joint"):
        fail(f'the <mimic> of joint {name!r} names no joint: write <mimic joint="..."/>', "joint", name)


def _check_meaning(
    joint: ET.Element, name: str, kind: str, joints: dict[str, ET.Element], fail: _Fail
) -> None:
    """What urdfdom accepts but cannot mean: a moving joint's axis of length 0 (Pinocchio would divide by
    it: a NaN axis) and a ``<mimic>`` of a joint the URDF does not have."""
    axis = joint.find("axis")
    if axis is not None and kind in ("revolute", "continuous", "prismatic"):
        values = [float(v) for v in (axis.get("xyz") or "1 0 0").split()]
        if math.hypot(*values) < 1e-12:
            fail(
                f'{kind} joint {name!r} has the axis xyz="{axis.get("xyz")}", of length 0: give the '
                'direction it moves along, e.g. xyz="0 0 1"',
                "joint",
                name,
            )
    mimic = joint.find("mimic")
    leader = _attr(mimic, "joint")
    if leader and leader not in joints:
        fail(f"joint {name!r} mimics the joint {leader!r}, which the URDF does not have", "joint", name)


def _is_number(text: str) -> bool:
    """Whether urdfdom reads ``text`` as a finite number (no spaces, no nan, inf or underscores)."""
    return _NUMBER.fullmatch(text) is not None and math.isfinite(float(text))


def _check_tree(links: list[str], parent_link: dict[str, str], fail: _Fail) -> None:
    """Exactly one root link, and every link reaches it (no cycle)."""
    roots = [link for link in links if link not in parent_link]
    if len(roots) > 1:
        shown = ", ".join(repr(r) for r in roots[:5]) + (", ..." if len(roots) > 5 else "")
        fail(f"the URDF has {len(roots)} root links ({shown}): joints must connect every link but one")
    if not roots:
        fail("the URDF has no root link: its joints form a cycle")
    rooted = set(roots)
    for link in links:
        path = []
        while link not in rooted:
            if link in path:
                fail(f"the joints form a cycle through link {link!r}")
            path.append(link)
            link = parent_link[link]
        rooted.update(path)


def _line_of(text: str, tag: str, name: str) -> int | None:
    """The line (1-based) of the last ``<tag ... name="name"`` in text, if found."""
    pattern = re.compile(rf"<{tag}\b[^>]*\bname\s*=\s*[\"']{re.escape(name)}[\"']")
    found = [m.start() for m in pattern.finditer(text)]
    return text.count("\n", 0, found[-1]) + 1 if found else None
