"""A run folder's own copies of what it was made from, so that it works wherever it is moved.

When a run folder is created, the robot's URDF text as loaded (xacro expanded, before a planar base is
added) is written to ``RUN/robot.urdf`` and every target *file* the run uses (Goal Babbling's targets, each
file among the evaluation sets) to ``RUN/targets/``. ``config.json``'s ``resolved`` records what the robot
became (its name, end-effector, task axes, learned joints, locked values, home posture and position,
package folders) and, for each copy, its SHA-256, the original file and the SHA-256 of the original's
bytes; the run adds the explorer's parameters as built (``resolved.explorer``). :func:`load_run_robot`,
:func:`load_run_targets` and :func:`run_components` read the copies (the report, the plots, ``resume``),
check them against their recorded SHA-256 and warn (:class:`~gbds.exceptions.GbdsWarning`) when the
original file still exists and has changed since; the collision checks are rebuilt from theirs by
:mod:`gbds.runs.collisions`. Run folders of an older gbds have no
copies: their robot is loaded from the folder's ``robot.urdf`` if it has one, else only from a name
(a built-in or example-robot-data robot), never from a file the folder names (a xacro file can run code);
their targets from the original spec.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from gbds._typing import FloatArray
from gbds.exceptions import CorruptRun, GbdsWarning
from gbds.exploration.pose_targets import is_pose_set
from gbds.exploration.targets import is_named_set, load_targets
from gbds.robot.descriptions import builtin_robots, example_robots
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec
from gbds.robot.task_space import DEFAULT_ORIENTATION_SCALE
from gbds.robot.task_spaces import task_space
from gbds.runs.collisions import collision_files, run_checker
from gbds.runs.config import Components, RunConfig, build
from gbds.runs.folder import RunFolder
from gbds.runs.records import sha256
from gbds.runs.sections import own_targets, recorded_explorer

__all__ = [
    "ROBOT_COPY",
    "TARGETS_DIR",
    "check_rebuilt_home",
    "load_run_robot",
    "load_run_targets",
    "run_components",
    "run_files",
    "training_targets",
]

#: The URDF copy's name in a run folder.
ROBOT_COPY = "robot.urdf"
#: The folder of the target files' copies in a run folder.
TARGETS_DIR = "targets"


def _file_sha(path: Path | None) -> str | None:
    try:
        return sha256(path.read_bytes()) if path is not None else None
    except OSError:
        return None


def _lock_values(robot: Robot, spec: Mapping[str, Any]) -> dict[str, float]:
    """The values to lock the joints not learned at, as the original load locked them: the caller's
    ``locked``, else the description's home, else the robot's effective value (the same floats, so that
    the rebuilt model is reduced at the same configuration bit for bit)."""
    joints = ET.fromstring(robot.description.urdf).iter("joint")
    movable = {j.get("name") for j in joints if j.get("type") != "fixed"}
    learned = set(robot.joint_names)
    given = spec.get("locked") if isinstance(spec.get("locked"), Mapping) else {}
    values = dict(robot.locked)
    for name, value in {**robot.description.home, **(given or {})}.items():
        if name in movable and name not in learned:
            values[name] = float(value)
    return values


def run_files(config: RunConfig, components: Components) -> tuple[dict[str, bytes], dict[str, Any]]:
    """The copies a new run folder holds, and the ``resolved`` record of ``config.json``.

    Args:
        config: the run's config.
        components: what was built from it (the robot, the evaluation sets by name).

    Returns:
        The files by path relative to the folder, and the record.
    """
    robot, desc = components.robot, components.robot.description
    urdf = desc.urdf.encode("utf-8")
    source = Path(desc.source).resolve() if desc.source is not None else None
    files = {ROBOT_COPY: urdf}
    resolved: dict[str, Any] = {
        "joints": list(robot.joint_names),
        "home": robot.home.tolist(),
        "name": robot.name,
        "end_effector": robot.end_effector,
        "task_axes": robot.task_axes,
        # only what the task space records (an orientation scale): position runs' config.json as they were
        **robot.task_space.record(),
        "planar_base": config.robot.get("planar_base"),
        "locked": _lock_values(robot, config.robot),
        "package_dirs": [str(p) for p in desc.package_dirs],
        "home_position": robot.home_position.tolist(),
        "urdf": {
            "copy": ROBOT_COPY,
            "sha256": sha256(urdf),
            "source": str(source) if source else None,
            "source_sha256": _file_sha(source),
        },
        "eval_targets": list(components.eval_sets),
        "targets": {},
    }
    own = own_targets(config.explorer)
    specs = ([own] if own is not None else []) + list(components.eval_sets)
    for spec in dict.fromkeys(specs):
        path = Path(spec)
        if is_named_set(spec) or not path.is_file():
            continue
        data = path.read_bytes()
        rel = f"{TARGETS_DIR}/{len(resolved['targets']):02d}-{path.name}"
        files[rel] = data
        resolved["targets"][spec] = {"copy": rel, "sha256": sha256(data), "source": str(path.resolve())}
    checks, record = collision_files(components.checker)
    if record is not None:
        files.update(checks)
        resolved["collisions"] = record
    return files, resolved


def _resolved(run: RunFolder) -> dict[str, Any] | None:
    resolved = run.config.get("resolved")
    if resolved is None or (isinstance(resolved, dict) and "urdf" not in resolved):
        return None  # an older run folder: no copies
    if not isinstance(resolved, dict) or not isinstance(resolved["urdf"], dict):
        raise CorruptRun(f"{run.path / 'config.json'}: 'resolved' must be an object with a 'urdf' record")
    return resolved


def _checked_copy(run: RunFolder, record: Mapping[str, Any], what: str) -> Path:
    """The path of a copy, checked against its record; warns when its original changed since."""
    try:
        copy = run.path / str(record["copy"])
        digest, source = record["sha256"], record.get("source")
    except (KeyError, TypeError):
        raise CorruptRun(f"{run.path / 'config.json'}: the record of the {what} copy is incomplete") from None
    try:
        data = copy.read_bytes()
    except OSError:
        raise CorruptRun(f"{run.path}: the run's copy of its {what}, {copy.name}, is missing") from None
    if sha256(data) != digest:
        raise CorruptRun(f"{copy} has changed since the run copied its {what} there (its SHA-256 differs)")
    original = Path(source) if isinstance(source, str) else None
    if original is not None and original.is_file():
        now = _file_sha(original)
        if now is not None and now != record.get("source_sha256", digest):
            warnings.warn(
                f"{original} has changed since the run {run.path} copied it; the run uses its copy {copy}",
                GbdsWarning,
                stacklevel=3,
            )
    return copy


def load_run_robot(run: RunFolder) -> Robot:
    """The run's robot, from the URDF copy in the run folder and the values recorded in ``config.json``.

    Bit-identical to the robot the run was made with, wherever the folder is and whether or not the
    original description still exists; warns when the original file exists and has changed since.

    Args:
        run: the run folder.

    Returns:
        The robot (an older run folder, without a copy: loaded from its original spec).
    """
    spec = run.config.get("robot")
    if not isinstance(spec, dict):
        raise CorruptRun(f"{run.path / 'config.json'} has no 'robot' object (the arguments of load_robot)")
    resolved = _resolved(run)
    if resolved is None:
        return _older_run_robot(run, spec)
    copy = _checked_copy(run, resolved["urdf"], "robot description")
    base = resolved.get("planar_base")
    try:
        end_effector, task_axes, name = (str(resolved[k]) for k in ("end_effector", "task_axes", "name"))
        joints = [str(j) for j in resolved["joints"]]
        locked = {str(k): float(v) for k, v in dict(resolved["locked"]).items()}
        ranges = [(float(a), float(b)) for a, b in base] if base is not None else None
        home = np.asarray(resolved["home"], dtype=np.float64)
        home_position = np.asarray(resolved["home_position"], dtype=np.float64)
        package_dirs = [str(p) for p in resolved["package_dirs"]]
        scale = float(resolved.get("orientation_scale", DEFAULT_ORIENTATION_SCALE))
    except (KeyError, TypeError, ValueError):
        raise CorruptRun(
            f"{run.path / 'config.json'}: 'resolved' lacks or mistypes the robot's values"
        ) from None
    robot = load_robot(
        copy,
        end_effector=end_effector,
        joints=joints,
        locked=locked,
        planar_base=(ranges[0], ranges[1]) if ranges is not None and len(ranges) == 2 else None,
        task_axes=task_axes,
        home=home,
        package_dirs=package_dirs,
        name=name,
        orientation_scale=scale,
    )
    check_rebuilt_home(robot, home_position, f"{copy}", "the run", stacklevel=2)
    return robot


def _older_run_robot(run: RunFolder, spec: Mapping[str, Any]) -> Robot:
    """The robot of a run folder without a copy record: its own ``robot.urdf``, else a robot by name."""
    options = {k: v for k, v in spec.items() if k not in ("spec", "xacro_args", "package_dirs")}
    own = run.path / ROBOT_COPY
    if own.is_file():
        return load_robot_spec({**options, "spec": str(own)})
    name = spec.get("spec")
    if isinstance(name, str) and (name in builtin_robots() or name in example_robots()):
        return load_robot_spec({**options, "spec": name})
    raise CorruptRun(
        f"{run.path / 'config.json'}: an older run folder without a copy of its robot names {name!r}; gbds "
        "reads no robot file a run folder names outside itself (load that robot yourself)"
    )


def check_rebuilt_home(
    robot: Robot, recorded: FloatArray, source: str, owner: str, stacklevel: int = 2
) -> None:
    """Warn when a robot rebuilt from a URDF copy does not put its hand where the original did.

    Args:
        robot: the rebuilt robot.
        recorded: the original's home position x_home (k,) [m], as recorded with the copy.
        source: the copy it was rebuilt from, for the message.
        owner: what recorded it ("the run", "the file"), for the message.
        stacklevel: the warning's stack level, counted from the caller.
    """
    if not np.array_equal(robot.home_position, recorded):
        warnings.warn(
            f"the robot rebuilt from {source} is not {owner}'s: its home position is {robot.home_position}, "
            f"{owner} recorded {recorded}",
            GbdsWarning,
            stacklevel=stacklevel + 1,
        )


def _target_files(run: RunFolder) -> dict[str, Path]:
    """The run's copies of its target files, checked, by the spec they copy."""
    resolved = _resolved(run)
    if resolved is None:
        return {}
    records = resolved.get("targets", {})
    if not isinstance(records, dict):
        raise CorruptRun(f"{run.path / 'config.json'}: 'resolved.targets' must be an object")
    return {spec: _checked_copy(run, r, f"targets {spec}") for spec, r in records.items()}


def load_run_targets(run: RunFolder, spec: str, robot: Robot | None = None) -> FloatArray:
    """A target set of the run: its copy in the run folder for a file the run was made with, else the
    named set or file as usual.

    Args:
        run: the run folder.
        spec: the target set's name or file, as the run's config gives it.
        robot: the run's robot, if already loaded (named sets are placed around its home position).

    Returns:
        The targets (N, k) [m].
    """
    files = _target_files(run)
    resolved = _resolved(run)
    # A position run's named sets and files need only its home position; pose sets and orientations the
    # robot (its FK, its task space).
    space = task_space(resolved["task_axes"]) if resolved is not None else None
    if robot is None and (space is None or is_pose_set(spec) or space.uses_rotation):
        robot = load_run_robot(run)
    if robot is not None:
        return load_targets(files.get(spec, spec), robot)
    assert resolved is not None and space is not None
    home = np.asarray(resolved["home_position"], dtype=np.float64)
    return load_targets(files.get(spec, spec), home, space.k)


def training_targets(run: RunFolder, robot: Robot | None = None) -> FloatArray | None:
    """The explorer's own targets of the run (Goal Babbling's).

    Args:
        run: the run folder.
        robot: the run's robot, if already loaded.

    Returns:
        The targets (M, k) [m] as the explorer recorded them (else from the run's copy), or None for
        explorers without targets.
    """
    spec = own_targets(_config(run).explorer)
    if spec is None:
        return None
    explorer = recorded_explorer(run.config)
    if isinstance(explorer, dict) and isinstance(explorer.get("targets"), list):
        targets = np.asarray(explorer["targets"], dtype=np.float64)
        return targets if targets.ndim == 2 else targets.reshape(len(targets), -1)
    return load_run_targets(run, spec, robot)


def _config(run: RunFolder) -> RunConfig:
    return RunConfig.from_json(run.config, run.path / "config.json")


def run_components(run: RunFolder, config: RunConfig | None = None) -> Components:
    """What a run is made of, built from its config and its copies (to resume it, or to view it).

    Args:
        run: the run folder.
        config: its config, if already read (an extended run's larger budget).

    Returns:
        The components, fresh: the robot from the URDF copy, the targets from their copies, the collision
        checks by the run's backend from the stored matrix and obstacles (:mod:`gbds.runs.collisions`).
    """
    config = config if config is not None else _config(run)
    robot = load_run_robot(run)
    return build(config, robot=robot, target_files=_target_files(run), checker=run_checker(run, robot))
