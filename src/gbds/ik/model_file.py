"""The learned inverse as one file: a learned map, its robot and its explored region, to use elsewhere.

A model file is one uncompressed ``.npz`` archive, written atomically (:mod:`gbds._io`) and read with
``allow_pickle=False`` only (it never runs code). Its entries:

- ``format`` (``"gbds-learned-ik"``), ``format_version`` (1; 2 for a file with collision checks, so that
  a gbds that would drop them refuses the file), ``gbds_version``;
- ``learner_kind``: the learner's name in :data:`~gbds.learning.registry.LEARNERS` (a file without it,
  written before learners had names, holds a local linear map, ``"llm"``), and its state (``state()``,
  rebuilt by the class's ``from_state``) under ``learner.``;
- ``robot_urdf``: the robot's URDF text as loaded (xacro expanded, before a planar base is added);
  ``robot_resolved``: JSON of what :func:`~gbds.robot.loading.load_robot` needs to rebuild the robot from
  that text bit for bit (the values a run folder records for its URDF copy, :mod:`gbds.runs.copies`);
- ``joint_names``, ``lower``, ``upper`` [m, rad], ``task_axes``: the robot as a reader checks it; for a
  task space with orientation also ``orientation_scale`` (s [m/rad]) and ``task_reference`` (R_ref
  (3, 3), the end-effector's rotation at q_home that the task vectors' orientations are relative to), the
  space's :meth:`~gbds.robot.task_space.TaskSpace.model_entries`;
- ``region.keys`` (the explored voxels), ``region.cell`` [m];
- for a learned inverse with a trust (:mod:`gbds.ik.trust`): ``trust.residuals`` (each prototype's error
  [m], (P,)) and ``trust.knots`` (its calibration (2, B)); optional, so that files without them (older, or
  of a learner without prototypes) load without a trust, and a gbds that ignores them reads the file;
- for a learned inverse with collision checks (a run's, :mod:`gbds.runs.collisions`): ``collisions.record``
  (JSON: the ``mode`` and the ``backend``'s ``kind`` and ``parameters``), the collision matrix's arrays
  under ``collisions.matrix.``, and in mode ``"all"`` the obstacles file as text (``collisions.obstacles``,
  its mesh paths plain names) and each mesh's bytes under ``collisions.mesh.`` + that name. The reader
  rebuilds the checker from these alone: the meshes are written to a folder of its own, and an obstacle
  naming any other path is refused;
- ``sha256``: the SHA-256 of every other entry (its name, dtype, shape and bytes, in sorted order).

:func:`read_parts` refuses, with a :class:`~gbds.exceptions.ModelFileError` naming the file, anything
else: not an ``.npz`` or truncated, another format, a newer format version, a changed entry (the SHA-256
differs), or, given ``robot=``, a robot other than the file's (its task space included: another task
axes, orientation scale or reference rotation would read the map's task vectors in other coordinates).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import shutil
import tempfile
import weakref
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from gbds._io import atomic_write_bytes, npz_bytes
from gbds._state import nested, part
from gbds._version import __version__
from gbds.exceptions import GbdsError, InvalidInput, ModelFileError
from gbds.ik.region import ExploredRegion
from gbds.ik.trust import MapTrust
from gbds.learning.model import InverseModel
from gbds.learning.registry import DEFAULT_LEARNER, LEARNERS
from gbds.robot.collision import MODES, CollisionChecker
from gbds.robot.collision_matrix import CollisionMatrix
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from gbds.robot.task_space import TaskSpace
from gbds.runs.collisions import MATRIX_COPY, OBSTACLES_COPY, build_checker, collision_files
from gbds.runs.copies import check_rebuilt_home

__all__ = ["MODEL_FORMAT", "MODEL_FORMAT_VERSION", "ModelParts", "SavedIK", "read_parts", "write_model"]

#: The ``format`` entry of a model file.
MODEL_FORMAT = "gbds-learned-ik"
#: The ``format_version`` this gbds writes, and the newest it reads.
MODEL_FORMAT_VERSION = 2
_COLLISIONS = "collisions.record"
_MATRIX = "collisions.matrix."
_OBSTACLES = "collisions.obstacles"
_MESH = "collisions.mesh."
_LEARNER = "learner."
_LEARNER_KIND = "learner_kind"
_TRUST = ("trust.residuals", "trust.knots")
_REQUIRED = (
    "gbds_version",
    "robot_urdf",
    "robot_resolved",
    "joint_names",
    "lower",
    "upper",
    "task_axes",
    "region.keys",
    "region.cell",
)


class SavedIK(Protocol):
    """What :func:`write_model` saves: a :class:`~gbds.ik.solver.LearnedIK`'s parts."""

    @property
    def robot(self) -> Robot:
        """The robot."""

    @property
    def learner(self) -> InverseModel:
        """The learned map."""

    @property
    def region(self) -> ExploredRegion:
        """The explored region."""

    @property
    def checker(self) -> CollisionChecker | None:
        """The collision checks its answers pass (None: none)."""

    @property
    def trust(self) -> MapTrust | None:
        """The map's prototype errors and their calibration (None: none)."""


@dataclass(frozen=True)
class ModelParts:
    """What a model file holds, read and checked: build a ``LearnedIK(robot, learner, region, source)``.

    Attributes:
        robot: the robot, rebuilt from the file's URDF text (or the caller's, checked to be the file's).
        learner: the learned map.
        region: the explored region.
        source: the file.
        checker: the collision checks its answers must pass, rebuilt from the file (None: a file without).
        trust: the map's trust (None: a file without).
    """

    robot: Robot
    learner: InverseModel
    region: ExploredRegion
    source: Path
    checker: CollisionChecker | None = None
    trust: MapTrust | None = None


def _digest(arrays: Mapping[str, NDArray[Any]]) -> str:
    """The SHA-256 of the entries (name, dtype, shape, bytes; each length-prefixed), in sorted order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        for field in (name.encode(), a.dtype.str.encode(), json.dumps(a.shape).encode(), a.tobytes()):
            h.update(len(field).to_bytes(8, "little"))
            h.update(field)
    return h.hexdigest()


def _planar_base(robot: Robot) -> list[list[float]] | None:
    """The planar base's ranges [m] ((x_lower, x_upper), (y_lower, y_upper)) that ``load_robot`` added to
    the robot's URDF, else None."""
    if robot.urdf == robot.description.urdf:
        return None
    root = ET.fromstring(robot.urdf)
    ranges = []
    for name in ("base_x", "base_y"):
        limit = next((j.find("limit") for j in root.iter("joint") if j.get("name") == name), None)
        if limit is None:
            return None
        ranges.append([float(limit.get("lower", "nan")), float(limit.get("upper", "nan"))])
    return ranges


def _locked_values(robot: Robot) -> dict[str, float]:
    """The values to lock the joints not learned at: the robot's, or the description's home value that
    gave it (the same float, so that the rebuilt model is reduced at the same configuration bit for bit;
    a continuous joint's locked value is atan2 of the home's cos and sin)."""
    values = dict(robot.locked)
    for name, home in robot.description.home.items():
        if name in values:
            h = float(home)
            if h == values[name] or math.atan2(math.sin(h), math.cos(h)) == values[name]:
                values[name] = h
    return values


def _resolved(robot: Robot) -> dict[str, Any]:
    """What ``load_robot`` needs to rebuild the robot from its URDF text (the orientation scale only for a
    task space with orientation, so that position models' files are as they were)."""
    desc = robot.description
    return {
        "spec": str(desc.source) if desc.source is not None else desc.name,
        "name": robot.name,
        "end_effector": robot.end_effector,
        "joints": list(robot.joint_names),
        "locked": _locked_values(robot),
        "home": robot.home.tolist(),
        "planar_base": _planar_base(robot),
        "task_axes": robot.task_axes,
        "package_dirs": [str(p) for p in desc.package_dirs],
        "home_position": robot.home_position.tolist(),
        **robot.task_space.record(),
    }


def _entries(ik: SavedIK) -> dict[str, NDArray[Any]]:
    robot, region = ik.robot, ik.region
    kind = LEARNERS.name_of(type(ik.learner))
    if kind is None:
        raise InvalidInput(
            f"only a registered learner ({', '.join(LEARNERS.names())}) can be saved to a model file, not "
            f"{type(ik.learner).__name__}"
        )
    arrays: dict[str, NDArray[Any]] = {
        "format": np.array(MODEL_FORMAT),
        "format_version": np.array(1 if ik.checker is None else MODEL_FORMAT_VERSION, dtype=np.int64),
        "gbds_version": np.array(__version__),
        "robot_urdf": np.array(robot.description.urdf),
        "robot_resolved": np.array(json.dumps(_resolved(robot))),
        "joint_names": np.array(list(robot.joint_names), dtype=np.str_),
        "lower": np.asarray(robot.lower, dtype=np.float64),
        "upper": np.asarray(robot.upper, dtype=np.float64),
        "task_axes": np.array(robot.task_axes),
        "region.keys": np.asarray(region.keys, dtype=np.int64),
        "region.cell": np.array(float(region.cell)),
    }
    arrays.update(robot.task_space.model_entries())
    arrays.update(_collision_entries(ik.checker))
    if ik.trust is not None:
        arrays.update(zip(_TRUST, (ik.trust.residuals, ik.trust.knots), strict=True))
    arrays[_LEARNER_KIND] = np.array(kind)
    arrays.update(nested(_LEARNER, ik.learner.state()))
    arrays["sha256"] = np.array(_digest(arrays))
    return arrays


def _collision_entries(checker: CollisionChecker | None) -> dict[str, NDArray[Any]]:
    """The entries of a learned inverse's collision checks: what a run folder keeps of them, as data."""
    if checker is None:
        return {}
    scene = checker.obstacles
    if scene.source is None and (scene.items or scene.floor is not None):
        raise InvalidInput(
            "only obstacles read from an obstacles file (load_obstacles) can be saved to a model file"
        )
    files, record = collision_files(checker)
    assert record is not None  # a checker's record
    arrays: dict[str, NDArray[Any]] = {
        _COLLISIONS: np.array(json.dumps({"mode": checker.mode, "backend": record["backend"]}))
    }
    if checker.matrix is not None:
        arrays.update(nested(_MATRIX, checker.matrix.arrays()))
    for name, data in files.items():
        if name == OBSTACLES_COPY:
            arrays[_OBSTACLES] = np.array(data.decode("utf-8"))
        elif name != MATRIX_COPY:  # a mesh beside the obstacles file's copy
            arrays[_MESH + Path(name).name] = np.frombuffer(data, dtype=np.uint8)
    return arrays


def write_model(path: str | Path, ik: SavedIK) -> Path:
    """Save a learned inverse to one model file, atomically.

    Args:
        path: the file to (over)write (``.npz`` is the usual ending).
        ik: the learned inverse (a ``LearnedIK``: its ``robot``, ``learner`` and ``region``).

    Returns:
        The file written.
    """
    path = Path(path)
    atomic_write_bytes(path, npz_bytes(_entries(ik)))
    return path


#: How many times its compressed size a compressed entry may inflate to (gbds writes entries uncompressed;
#: deflated floats and voxel keys shrink a few times, a deflate bomb a thousand times).
_MAX_INFLATION = 50
#: What any archive's compressed entries may inflate to regardless of their size [bytes].
_INFLATION_ALLOWANCE = 1 << 20


def _member_size(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> int | None:
    """The size an entry's ``.npy`` header says its bytes are (header included), or None for an entry that
    is no ``.npy`` or holds Python objects; reads the header only."""
    with archive.open(info) as f:
        if f.read(6) != b"\x93NUMPY":
            return None
        f.seek(0)
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(f)
        else:
            shape, _, dtype = np.lib.format.read_array_header_2_0(f)
        if dtype.hasobject:
            return None  # pickled: no size to check, and np.load refuses it unread
        return int(f.tell()) + math.prod(shape) * dtype.itemsize


def _check_sizes(path: Path) -> None:
    """Refuse an archive whose entries would inflate to more than they say or than their compressed bytes
    can honestly hold, before inflating any (memory bounded, whatever the file claims)."""
    with zipfile.ZipFile(path) as archive:
        inflated = compressed = 0
        for info in archive.infolist():
            declared = _member_size(archive, info)
            if declared is not None and declared != info.file_size:
                raise ModelFileError(
                    f"{path}: the entry {info.filename!r} declares {info.file_size} bytes, its header "
                    f"{declared}; it is not a gbds model file"
                )
            if info.compress_type != zipfile.ZIP_STORED:
                inflated, compressed = inflated + info.file_size, compressed + info.compress_size
            elif info.file_size != info.compress_size:
                raise ModelFileError(f"{path}: the stored entry {info.filename!r} misstates its size")
        if sum(info.compress_size for info in archive.infolist()) > path.stat().st_size:
            raise ModelFileError(f"{path}: its entries claim more bytes than the file holds; it is truncated")
        if inflated > _MAX_INFLATION * compressed + _INFLATION_ALLOWANCE:
            raise ModelFileError(
                f"{path}: its compressed entries would inflate {compressed} bytes to {inflated} "
                f"({inflated // max(compressed, 1)} times; gbds writes model files uncompressed); it is not "
                "a gbds model file"
            )


def _load_entries(path: Path) -> dict[str, NDArray[Any]]:
    """Every entry of the archive, loaded without pickle and within bounded memory; a file that is none
    refused in the user's terms."""
    try:
        if zipfile.is_zipfile(path):
            _check_sizes(path)
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise ModelFileError(f"{path} is not a gbds model file: it holds one array, not an archive")
        with loaded as archive:
            return {name: np.asarray(archive[name]) for name in archive.files}
    except FileNotFoundError:
        raise ModelFileError(f"model file not found: {path}") from None
    except IsADirectoryError:
        raise ModelFileError(f"{path} is a folder, not a model file") from None
    except ValueError as exc:
        if "Object arrays" in str(exc):
            raise ModelFileError(
                f"{path}: an entry holds Python objects, which gbds does not load (loading them could run "
                "code); it is not a gbds model file"
            ) from None
        raise ModelFileError(f"{path} is not a gbds model file (not an .npz archive)") from None
    except (OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile, KeyError, SyntaxError):
        raise ModelFileError(
            f"{path} is not a gbds model file, or is truncated (its archive is unreadable)"
        ) from None


def _text(entries: Mapping[str, NDArray[Any]], key: str, path: Path) -> str:
    value = entries[key]
    if value.shape != () or value.dtype.kind != "U":
        raise ModelFileError(f"{path}: the entry {key!r} must be one text")
    return str(value)


def _checked_entries(path: Path) -> dict[str, NDArray[Any]]:
    """The entries of a model file of this format, of a version this gbds reads, unchanged since written."""
    entries = _load_entries(path)
    fmt = entries.get("format")
    if fmt is None or fmt.shape != () or fmt.dtype.kind != "U" or str(fmt) != MODEL_FORMAT:
        found = f" (its format is {str(fmt)!r})" if fmt is not None and fmt.dtype.kind == "U" else ""
        raise ModelFileError(f"{path} is not a gbds model file{found}")
    version = entries.get("format_version")
    if version is None or version.shape != () or version.dtype.kind not in "iu":
        raise ModelFileError(f"{path}: the model file has no format version")
    if int(version) > MODEL_FORMAT_VERSION or int(version) < 1:
        raise ModelFileError(
            f"{path} has model file format version {int(version)}; this gbds ({__version__}) reads versions "
            f"up to {MODEL_FORMAT_VERSION}: update gbds to read it"
        )
    digest = entries.pop("sha256", None)
    if digest is None or digest.shape != () or str(digest) != _digest(entries):
        raise ModelFileError(f"{path} has been changed since it was written (its SHA-256 differs)")
    missing = [key for key in _REQUIRED if key not in entries]
    if missing:
        raise ModelFileError(f"{path}: the model file lacks {', '.join(missing)}")
    return entries


def _check_task_space(space: TaskSpace, entries: Mapping[str, NDArray[Any]], path: Path) -> None:
    """Refuse a robot whose task space's entries (an orientation scale, a reference rotation) are not the
    file's: missing, mistyped (another shape or kind of number than the space's own) or other values."""
    own = space.model_entries()
    missing = [key for key in own if key not in entries]
    if missing:
        raise ModelFileError(
            f"{path}: the model file of task axes {space.task_axes!r} lacks {', '.join(missing)}"
        )
    if any(entries[k].shape != v.shape or entries[k].dtype.kind != v.dtype.kind for k, v in own.items()):
        raise ModelFileError(f"{path}: its task space's entries are mistyped")
    difference = space.difference(entries)
    if difference is not None:
        raise ModelFileError(f"{path} is a model for another task space: {difference}")


def _check_robot(robot: Robot, entries: Mapping[str, NDArray[Any]], path: Path, what: str) -> None:
    """Refuse ``robot`` unless its joints, limits and task space (and, given, its URDF) are the file's."""
    checks = [
        ("joint names", tuple(str(n) for n in entries["joint_names"]), robot.joint_names),
        ("lower joint limits", entries["lower"].tolist(), robot.lower.tolist()),
        ("upper joint limits", entries["upper"].tolist(), robot.upper.tolist()),
        ("task axes", _text(entries, "task_axes", path), robot.task_axes),
    ]
    if what == "given":
        checks.append(("URDF", _text(entries, "robot_urdf", path), robot.description.urdf))
    for name, recorded, actual in checks:
        if recorded != actual:
            shown = "" if name == "URDF" else f" (the file's: {recorded}; the robot's: {actual})"
            raise ModelFileError(f"{path} is a model for another robot: its {name} differ{shown}")
    _check_task_space(robot.task_space, entries, path)


def _rebuilt_robot(entries: Mapping[str, NDArray[Any]], path: Path) -> Robot:
    """The file's robot, rebuilt from its URDF text with the recorded ``load_robot`` arguments."""
    urdf = _text(entries, "robot_urdf", path)
    try:
        resolved = json.loads(_text(entries, "robot_resolved", path))
        base = resolved["planar_base"]
        kwargs: dict[str, Any] = {
            "end_effector": str(resolved["end_effector"]),
            "joints": [str(j) for j in resolved["joints"]],
            "locked": {str(k): float(v) for k, v in dict(resolved["locked"]).items()},
            "planar_base": tuple(tuple(float(v) for v in r) for r in base) if base is not None else None,
            "task_axes": str(resolved["task_axes"]),
            **(
                {"orientation_scale": float(resolved["orientation_scale"])}
                if "orientation_scale" in resolved
                else {}
            ),
            "home": np.asarray(resolved["home"], dtype=np.float64),
            "package_dirs": [str(p) for p in resolved["package_dirs"]],
            "name": str(resolved["name"]),
        }
        home_position = np.asarray(resolved["home_position"], dtype=np.float64)
    except (KeyError, TypeError, ValueError, json.JSONDecodeError):
        raise ModelFileError(f"{path}: the robot's recorded values are incomplete or mistyped") from None
    with tempfile.TemporaryDirectory(prefix="gbds-model-") as folder:
        copy = Path(folder) / "robot.urdf"
        copy.write_text(urdf, encoding="utf-8")
        try:
            robot = load_robot(copy, **kwargs)
        except GbdsError as exc:
            raise ModelFileError(f"{path}: its robot cannot be rebuilt ({exc})") from None
    robot.description = dataclasses.replace(robot.description, source=None)  # the copy is gone
    _check_robot(robot, entries, path, "rebuilt")
    check_rebuilt_home(robot, home_position, f"{path}", "the file", stacklevel=3)
    return robot


def _obstacles_copy(entries: Mapping[str, NDArray[Any]], path: Path) -> Path | None:
    """The file's obstacles and meshes written to a folder of their own (removed with the checker that
    reads them, its meshes' digest read by ``key()``), or None for a file without obstacles."""
    if _OBSTACLES not in entries:
        return None
    text = _text(entries, _OBSTACLES, path)
    meshes = part(entries, _MESH)
    try:
        scene = json.loads(text)
    except (json.JSONDecodeError, RecursionError):
        raise ModelFileError(f"{path}: its obstacles are not JSON") from None
    items = scene.get("obstacles", []) if isinstance(scene, dict) else []
    named = (
        [i["path"] for i in items if isinstance(i, dict) and "path" in i] if isinstance(items, list) else []
    )
    for name, data in meshes.items():
        if Path(name).name != name or name in (".", "..") or data.dtype != np.uint8 or data.ndim != 1:
            raise ModelFileError(f"{path}: its obstacle mesh entry {name!r} is mistyped")
    outside = [p for p in named if not isinstance(p, str) or p not in meshes]
    if outside:
        raise ModelFileError(f"{path}: an obstacle names a mesh the file does not hold ({outside[0]!r})")
    folder = Path(tempfile.mkdtemp(prefix="gbds-obstacles-"))
    for name, data in meshes.items():
        (folder / name).write_bytes(data.tobytes())
    copy = folder / "obstacles.json"
    copy.write_text(text, encoding="utf-8")
    return copy


def _rebuilt_checker(
    entries: Mapping[str, NDArray[Any]], robot: Robot, path: Path
) -> CollisionChecker | None:
    """The file's collision checks rebuilt by their backend from its entries alone, or None."""
    if _COLLISIONS not in entries:
        return None
    try:
        record = json.loads(_text(entries, _COLLISIONS, path))
        mode, kind = str(record["mode"]), str(record["backend"]["kind"])
        parameters = dict(record["backend"]["parameters"])
    except (KeyError, TypeError, ValueError, json.JSONDecodeError):
        raise ModelFileError(f"{path}: its collision checks' record is incomplete or mistyped") from None
    if mode not in MODES:
        raise ModelFileError(f"{path}: its collision mode {mode!r} is none of {', '.join(MODES)}")
    obstacles = _obstacles_copy(entries, path) if mode == "all" else None
    try:
        matrix = CollisionMatrix.from_arrays(part(entries, _MATRIX)) if part(entries, _MATRIX) else None
        checker = build_checker(mode, robot, obstacles, matrix, kind, parameters)
    except GbdsError as exc:
        if obstacles is not None:
            shutil.rmtree(obstacles.parent, ignore_errors=True)
        raise ModelFileError(f"{path}: its collision checks cannot be rebuilt ({exc})") from None
    assert checker is not None  # mode is "self" or "all"
    if obstacles is not None:
        weakref.finalize(checker, shutil.rmtree, obstacles.parent, ignore_errors=True)
    return checker


def read_parts(path: str | Path, robot: Robot | None = None) -> ModelParts:
    """Read and check a model file.

    Args:
        path: the model file.
        robot: the robot to use instead of rebuilding it from the file (refused unless it is the file's:
            the same joint names, limits, task space and URDF text).

    Returns:
        The robot, the learner, the explored region, the file and its collision checks.

    Raises:
        ModelFileError: the file is not a gbds model file, is truncated, of another format or a newer
            format version, changed since written, for another robot than ``robot``, or its collision
            checks cannot be rebuilt.
    """
    path = Path(path)
    entries = _checked_entries(path)
    if robot is not None:
        _check_robot(robot, entries, path, "given")
    else:
        robot = _rebuilt_robot(entries, path)
    kind = _text(entries, _LEARNER_KIND, path) if _LEARNER_KIND in entries else DEFAULT_LEARNER
    try:
        learner = LEARNERS[kind].from_state(part(entries, _LEARNER))
    except GbdsError as exc:
        raise ModelFileError(f"{path}: its learned map cannot be restored ({exc})") from None
    cell = entries["region.cell"]
    if cell.shape != () or cell.dtype.kind != "f" or entries["region.keys"].dtype.kind not in "iu":
        raise ModelFileError(f"{path}: its explored region's entries are mistyped")
    if learner.n_task != robot.n_task or learner.n_joints != robot.n_joints:
        raise ModelFileError(f"{path}: its learned map's sizes differ from its robot's")
    try:
        region = ExploredRegion(entries["region.keys"], float(cell), len(robot.task_space.position_index))
    except GbdsError as exc:
        raise ModelFileError(f"{path}: its explored region cannot be restored ({exc})") from None
    return ModelParts(
        robot, learner, region, path, _rebuilt_checker(entries, robot, path), _trust(entries, path)
    )


def _trust(entries: Mapping[str, NDArray[Any]], path: Path) -> MapTrust | None:
    """The file's trust (None without its entries), its residuals one per prototype of the file's map."""
    if not all(key in entries for key in _TRUST):
        return None
    residuals, knots = (entries[key] for key in _TRUST)
    prototypes = entries.get(_LEARNER + "centres")
    if residuals.dtype.kind != "f" or knots.dtype.kind != "f" or prototypes is None:
        raise ModelFileError(f"{path}: its trust's entries are mistyped")
    if residuals.shape != prototypes.shape[:1]:
        raise ModelFileError(
            f"{path}: its trust holds {residuals.size} errors for {len(prototypes)} prototypes"
        )
    try:
        return MapTrust(residuals, knots)
    except GbdsError as exc:
        raise ModelFileError(f"{path}: its trust cannot be restored ({exc})") from None
