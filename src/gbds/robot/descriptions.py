"""Where robot descriptions come from: gbds' built-in robots, URDF/xacro files, example-robot-data.

A description is resolved to URDF text plus what the file itself cannot say: the package folders that
``package://`` mesh paths refer to, and defaults (end-effector, joints, home posture) from an SRDF or
from gbds' own knowledge of the robot.
"""

from __future__ import annotations

import functools
import importlib.metadata
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from gbds.exceptions import RobotFileError, RobotNotFound, XacroError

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
        name: the robot's name (the built-in name, the file's stem or the example-robot-data name).
        urdf: the URDF text (xacro expanded).
        source: the file it came from (None for text given directly).
        package_dirs: the folders that ``package://`` paths resolve against.
        end_effector: the robot's own end-effector frame (gbds' knowledge or the SRDF), if any.
        joints: the robot's own set of learned joints (COMAN: the paper's nine), if any.
        home: the home posture by joint name [m, rad] (gbds' knowledge or the SRDF's group state).
    """

    name: str
    urdf: str
    source: Path | None = None
    package_dirs: tuple[Path, ...] = ()
    end_effector: str | None = None
    joints: tuple[str, ...] | None = None
    home: dict[str, float] = field(default_factory=dict)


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
    for stem, urdf in list(found.items()):
        short = stem.removesuffix("_robot")
        found.setdefault(short, urdf)
    return dict(sorted(found.items()))


def _expand_xacro(path: Path, args: dict[str, str] | None) -> str:
    import xacro

    try:
        doc = xacro.process_file(str(path), mappings=dict(args or {}))
    except Exception as exc:  # xacro raises bare Exceptions and XacroExceptions alike
        raise XacroError(f"xacro failed on {path}: {exc}") from None
    return str(doc.toprettyxml(indent="  "))


def _read_urdf_file(path: Path, xacro_args: dict[str, str] | None) -> str:
    if not path.is_file():
        raise RobotFileError(f"robot description file not found: {path}")
    if path.suffix == ".xacro":
        return _expand_xacro(path, xacro_args)
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotFileError(f"cannot read {path}: {exc}") from None


def _srdf_defaults(srdf: Path) -> tuple[str | None, dict[str, float]]:
    """End-effector link and a reference posture (``home``, else ``default``, else the first) of an SRDF."""
    try:
        root = ET.parse(srdf).getroot()
    except (ET.ParseError, OSError):
        return None, {}
    ee = root.find("end_effector")
    end_effector = ee.get("parent_link") if ee is not None else None
    states = {s.get("name"): s for s in root.iter("group_state")}
    chosen = states.get("home") or states.get("default") or next(iter(states.values()), None)
    home: dict[str, float] = {}
    if chosen is not None:
        for j in chosen.iter("joint"):
            name, value = j.get("name"), j.get("value")
            if name and value is not None:
                try:
                    home[name] = float(value.split()[0])
                except ValueError:
                    continue
    return end_effector, home


def _package_dirs_for(path: Path) -> tuple[Path, ...]:
    # package://NAME/... resolves against a folder holding NAME: the file's ancestors are the usual places.
    return tuple(path.resolve().parents)[:4]


def resolve(spec: str | Path, xacro_args: dict[str, str] | None = None) -> Description:
    """Find a robot description and read it.

    Args:
        spec: a built-in name (``"coman"``), a ``.urdf``/``.xacro`` path, or an example-robot-data name.
        xacro_args: xacro arguments (``name -> value``) for xacro files.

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
        )
    path = Path(text).expanduser()
    if path.suffix in (".urdf", ".xacro") or path.exists() or "/" in text:
        urdf = _read_urdf_file(path, xacro_args)
        name = path.name.split(".")[0]
        srdf = path.with_name(name + ".srdf")
        end_effector, home = _srdf_defaults(srdf) if srdf.is_file() else (None, {})
        return Description(name, urdf, path, _package_dirs_for(path), end_effector, None, home)
    erd = example_robots()
    if text in erd:
        urdf_path = erd[text]
        srdf = urdf_path.parent.parent / "srdf" / (urdf_path.stem + ".srdf")
        end_effector, home = _srdf_defaults(srdf) if srdf.is_file() else (None, {})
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
        )
    raise RobotNotFound(text, [*builtin, *erd])
