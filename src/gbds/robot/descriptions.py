"""Where robot descriptions come from: gbds' built-in robots, URDF/xacro files, example-robot-data.

A description is resolved to URDF text plus what the file itself cannot say: the package folders that
``package://`` mesh paths refer to, and defaults (end-effector, joints, home posture) from an SRDF or
from gbds' own knowledge of the robot.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.metadata
import math
import re
import threading
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from gbds.exceptions import RobotFileError, RobotNotFound, UnsafeXacro, XacroError
from gbds.robot.urdf_check import urdf_robot_name
from gbds.robot.xacro_sandbox import data_only

__all__ = ["Description", "builtin_robots", "example_robots", "resolve", "robots_dir"]

#: The home posture of COMAN: the ``home`` group state of IIT's coman SRDF, base at 0 [m, rad].
COMAN_HOME = {
    "WaistLat": 0.0,
    "WaistSag": 0.0,
    "WaistYaw": 0.0,
    "RShSag": 0.7047622086892001,
    "RShLat": -0.5677635252336075,
    "RShYaw": 0.2890564140758947,
    "RElbj": -1.6532190021255193,
}
#: The paper's nine joints, in the order of its Table 3.
COMAN_JOINTS = (
    "base_x",
    "base_y",
    "WaistLat",
    "WaistSag",
    "WaistYaw",
    "RShSag",
    "RShLat",
    "RShYaw",
    "RElbj",
)


@dataclass(frozen=True)
class Description:
    """A robot description resolved to URDF text, with what the file itself cannot say.

    Attributes:
        name: the robot's name (the built-in or example-robot-data name; for a file, the URDF's
            ``<robot name="...">``, else the file's stem).
        urdf: the URDF text (xacro expanded).
        source: the file it came from (None for text given directly).
        package_dirs: the folders that ``package://`` paths resolve against.
        end_effector: the robot's own end-effector frame (gbds' knowledge or the SRDF), if any.
        joints: the robot's own set of learned joints (COMAN: the paper's nine), if any.
        home: the home posture by joint name [m, rad] (gbds' knowledge or the SRDF's group state).
        postures: every named posture of the SRDF (its group states), by name, each by joint name
            [m, rad]; ``home`` is one of them.
        srdf: the robot's SRDF file, if it has one (its disabled collision pairs:
            :mod:`gbds.robot.collision_matrix`).
    """

    name: str
    urdf: str
    source: Path | None = None
    package_dirs: tuple[Path, ...] = ()
    end_effector: str | None = None
    joints: tuple[str, ...] | None = None
    home: dict[str, float] = field(default_factory=dict)
    postures: dict[str, dict[str, float]] = field(default_factory=dict)
    srdf: Path | None = None


def robots_dir() -> Path:
    """The folder of gbds' built-in robot descriptions.

    Returns:
        ``robots/`` of the wheel, else of the source tree.
    """
    package = Path(__file__).resolve().parents[1]  # src/gbds, or gbds in a wheel
    for candidate in (package / "robots", package.parents[1] / "robots"):
        if (candidate / "coman" / "coman.urdf.xacro").is_file():
            return candidate
    raise RobotFileError(f"gbds' built-in robot folder is missing (looked in {package / 'robots'})")


def builtin_robots() -> dict[str, Path]:
    """gbds' built-in robots.

    Returns:
        Robot names -> their xacro files.
    """
    return {"coman": robots_dir() / "coman" / "coman.urdf.xacro"}


@functools.cache
def _erd_robots_root() -> Path | None:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    for entry in dist.files or ():
        parts = entry.parts
        if "example-robot-data" in parts and "robots" in parts:
            i = parts.index("robots")
            if i > 0 and parts[i - 1] == "example-robot-data":
                return Path(str(dist.locate_file(Path(*parts[: i + 1]))))
    return None


@functools.cache
def example_robots() -> dict[str, Path]:
    """The robots of example-robot-data, if it is installed.

    Returns:
        Names (each URDF's stem, also with ``_robot`` dropped) -> URDF paths, sorted by name; empty
        without example-robot-data.
    """
    root = _erd_robots_root()
    if root is None:
        return {}
    found: dict[str, Path] = {}
    for urdf in sorted(root.glob("*/urdf/*.urdf")):
        found.setdefault(urdf.stem, urdf)
    for urdf in list(found.values()):
        found.setdefault(_stems(urdf)[-1], urdf)
    return dict(sorted(found.items()))


def _stems(urdf: Path) -> tuple[str, ...]:
    """An example-robot-data URDF's names: its stem, and its stem without ``_robot`` if it ends so."""
    short = urdf.stem.removesuffix("_robot")
    return (urdf.stem, short) if short != urdf.stem else (urdf.stem,)


#: xacro keeps its state in module globals (the file stack, the include list): one expansion at a time.
_XACRO_LOCK = threading.Lock()
#: Expanded xacro files: (resolved path, xacro args, trusted) -> (the stamps of the file and of every file it
#: included, the URDF text). An entry is used while no stamp has changed.
_XACRO_CACHE: dict[
    tuple[str, tuple[tuple[str, str], ...], bool], tuple[tuple[tuple[str, object], ...], str]
] = {}


def _stamp(path: str) -> object:
    """What tells an edited file from the one read: (mtime [ns], size, inode), or None if it is gone."""
    try:
        st = Path(path).stat()
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size, st.st_ino)


def _run_xacro(path: str, args: dict[str, str], trusted: bool = False) -> tuple[str, list[str]]:
    """Expand a xacro file (the caller holds :data:`_XACRO_LOCK`): the URDF text and the files included.

    Untrusted, the file is data (:mod:`gbds.robot.xacro_sandbox`); trusted, xacro runs it as it would.
    """
    import xacro

    xacro.all_includes.clear()
    guard = contextlib.nullcontext() if trusted else data_only(xacro, Path(path))
    try:
        with guard:
            doc = xacro.process_file(path, mappings=dict(args))
    except UnsafeXacro:
        raise
    except Exception as exc:  # xacro raises bare Exceptions and XacroExceptions alike
        message = " ".join(str(exc).split())  # xacro's context comes on further lines
        raise XacroError(f"xacro failed on {path}: {message}") from None
    included = [str(Path(f).resolve()) for f in xacro.all_includes]
    return str(doc.toprettyxml(indent="  ")), included


def _expand_xacro(path: Path, args: dict[str, str] | None, trusted: bool = False) -> str:
    """The URDF text of a xacro file, expanded once per process while the file and its includes are
    unchanged; thread-safe."""
    resolved = str(path.resolve())
    key = (resolved, tuple(sorted((str(k), str(v)) for k, v in (args or {}).items())), trusted)
    with _XACRO_LOCK:
        cached = _XACRO_CACHE.get(key)
        if cached is not None and all(_stamp(f) == stamp for f, stamp in cached[0]):
            return cached[1]
        before = _stamp(resolved)
        text, included = _run_xacro(resolved, dict(key[1]), trusted)
        stamps = ((resolved, before), *((f, _stamp(f)) for f in dict.fromkeys(included)))
        _XACRO_CACHE[key] = (stamps, text)
    return text


def _read_urdf_file(path: Path, xacro_args: dict[str, str] | None, trust_xacro: bool = False) -> str:
    if path.is_dir():
        raise RobotFileError(f"{path} is a folder, not a robot description file (.urdf or .urdf.xacro)")
    if not path.is_file():
        raise RobotFileError(f"robot description file not found: {path}")
    if path.suffix == ".xacro":
        return _expand_xacro(path, xacro_args, trust_xacro)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RobotFileError(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise RobotFileError(
            f"{path} is not a URDF: byte {exc.start + 1} is not UTF-8 text (a URDF is XML text)"
        ) from None


#: Words in an SRDF end-effector's name, group or link that mark a foot: a humanoid's SRDF may name only
#: its feet (example-robot-data's romeo), and a foot is no end-effector to learn reaching with.
_FOOT = re.compile(r"sole|foot|feet|leg|ankle|toe|heel", re.IGNORECASE)


def _srdf_end_effector(root: ET.Element) -> str | None:
    """The link of the SRDF's first end-effector that is no foot, else of its first gripper."""
    for ee in root.iter("end_effector"):
        words = " ".join(ee.get(key) or "" for key in ("name", "group", "parent_link"))
        if ee.get("parent_link") and not _FOOT.search(words):
            return ee.get("parent_link")
    for gripper in root.iter("gripper"):
        link = gripper.find("link")
        if link is not None and link.get("name"):
            return link.get("name")
    return None


def _srdf_defaults(srdf: Path) -> tuple[str | None, dict[str, float], dict[str, dict[str, float]]]:
    """End-effector link, a reference posture (``home``, else ``default``, else the first) and every
    named posture of an SRDF."""
    try:
        root = ET.parse(srdf).getroot()
    except (ET.ParseError, OSError, ValueError):
        return None, {}, {}
    end_effector = _srdf_end_effector(root)
    postures: dict[str, dict[str, float]] = {}
    for state in root.iter("group_state"):
        posture: dict[str, float] = {}
        for j in state.iter("joint"):
            name, value = j.get("name"), j.get("value")
            if name and value is not None:
                try:
                    number = float(value.split()[0])
                except (ValueError, IndexError):
                    continue
                if math.isfinite(number):
                    posture[name] = number
        postures[str(state.get("name"))] = posture  # a later group state of one name wins
    chosen = postures.get("home") or postures.get("default") or next(iter(postures.values()), {})
    return end_effector, dict(chosen), postures


def _package_dirs_for(path: Path) -> tuple[Path, ...]:
    # package://NAME/... resolves against a folder holding NAME: the file's ancestors are the usual places.
    return tuple(path.resolve().parents)[:4]


def resolve(
    spec: str | Path, xacro_args: dict[str, str] | None = None, trust_xacro: bool = False
) -> Description:
    """Find a robot description and read it.

    Args:
        spec: a built-in name (``"coman"``), a ``.urdf``/``.xacro`` path, or an example-robot-data name.
        xacro_args: xacro arguments (``name -> value``) for xacro files.
        trust_xacro: let a xacro file's expressions run as Python, read the environment and any file
            (default: the file is data; :mod:`gbds.robot.xacro_sandbox`).

    Returns:
        The description, with its defaults from gbds' knowledge or the robot's SRDF.
    """
    text = str(spec)
    builtin = builtin_robots()
    if text in builtin:
        path = builtin[text]
        return Description(
            name=text,
            urdf=_expand_xacro(path, xacro_args),
            source=path,
            package_dirs=(path.parent,),
            end_effector="hand",
            joints=COMAN_JOINTS,
            home=dict(COMAN_HOME),
            postures={"home": dict(COMAN_HOME)},
        )
    path = Path(text).expanduser()
    if path.suffix in (".urdf", ".xacro") or path.exists() or "/" in text:
        urdf = _read_urdf_file(path, xacro_args, trust_xacro)
        stem = path.name.split(".")[0]
        srdf = path.with_name(stem + ".srdf")
        end_effector, home, postures = _srdf_defaults(srdf) if srdf.is_file() else (None, {}, {})
        name = urdf_robot_name(urdf) or stem
        return Description(
            name,
            urdf,
            path,
            _package_dirs_for(path),
            end_effector,
            None,
            home,
            postures,
            srdf if srdf.is_file() else None,
        )
    erd = example_robots()
    if text in erd:
        urdf_path = erd[text]
        # the SRDF of NAME_robot.urdf may be NAME.srdf (ur5's), as the robot's short name is
        srdfs = [urdf_path.parent.parent / "srdf" / (stem + ".srdf") for stem in _stems(urdf_path)]
        srdf = next((f for f in srdfs if f.is_file()), srdfs[0])
        end_effector, home, postures = _srdf_defaults(srdf) if srdf.is_file() else (None, {}, {})
        # package://NAME/... is DIR/NAME/...: some of its URDFs name a package (panda_description, in
        # robots/), others example-robot-data itself (in share/, two levels up)
        root = urdf_path.parents[2]
        return Description(
            text,
            _read_urdf_file(urdf_path, None),
            urdf_path,
            (root, root.parents[1]),
            end_effector,
            None,
            home,
            postures,
            srdf if srdf.is_file() else None,
        )
    raise RobotNotFound(text, [*builtin, *erd])
