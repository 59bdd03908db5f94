"""A run's collision checks, and the run folder's copies they are rebuilt from.

With ``collisions`` "self" or "all" (:class:`~gbds.runs.config.RunConfig`) the checker is built once when
the run is made, by a backend of :data:`~gbds.robot.collision_backends.COLLISION_BACKENDS` ("geometric"
by default): its collision matrix sampled (seeded, the same for every run of the robot) and, in mode "all",
the obstacles file read. The run folder keeps both: ``collision_matrix.npz`` (the matrix's arrays) and
``obstacles/obstacles.json`` (the file, its mesh paths pointing at copies of the meshes beside it), each
recorded with its SHA-256 in ``config.json``'s ``resolved.collisions``, beside the backend's name and its
own parameters (``backend``: ``{"kind": ..., "parameters": {...}}``). A resumed run rebuilds the same
backend from them without sampling again, so that it checks the same pairs bit for bit; a run folder
that records no backend was made by coal with its defaults.
"""

from __future__ import annotations

import io
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from gbds.exceptions import CorruptRun, InvalidInput
from gbds.robot.collision import BACKEND_ARGUMENTS, MODES, CollisionChecker
from gbds.robot.collision_backends import COLLISION_BACKENDS, DEFAULT_BACKEND, UNNAMED_BACKEND
from gbds.robot.collision_matrix import CollisionMatrix
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacles, load_obstacles
from gbds.runs.folder import RunFolder
from gbds.runs.records import sha256

__all__ = [
    "COLLISIONS",
    "MATRIX_COPY",
    "OBSTACLES_COPY",
    "build_checker",
    "collision_backend",
    "collision_copies",
    "collision_files",
    "run_checker",
    "run_obstacles",
]

#: What a run's ``collisions`` takes: no checks (the paper's), the robot against itself, or also against
#: the obstacles file's obstacles and floor.
COLLISIONS = ("none", *MODES)
#: The collision matrix's file in a run folder.
MATRIX_COPY = "collision_matrix.npz"
#: The obstacles file's copy in a run folder (its meshes beside it).
OBSTACLES_COPY = "obstacles/obstacles.json"


def build_checker(
    collisions: str,
    robot: Robot,
    obstacles: str | Path | None,
    matrix: CollisionMatrix | None = None,
    backend: str = DEFAULT_BACKEND,
    parameters: Mapping[str, Any] | None = None,
) -> CollisionChecker | None:
    """The collision checks of a run, or None for collisions "none".

    Args:
        collisions: ``"none"``, ``"self"`` or ``"all"``.
        robot: the run's robot.
        obstacles: the obstacles file of mode ``"all"`` (None otherwise).
        matrix: the collision matrix, e.g. a run folder's copy; None: the backend's own (coal's and the
            geometric backend's are sampled with coal, seeded,
            :data:`~gbds.robot.collision_matrix.DEFAULT_SAMPLES` postures: the same every time).
        backend: the backend's name in :data:`~gbds.robot.collision_backends.COLLISION_BACKENDS`.
        parameters: the backend's own parameters (None: its defaults).

    Returns:
        The checker.

    Raises:
        InvalidInput: an unknown backend or parameter of it (naming the valid ones), or the robot's home
            posture is in collision by the backend (naming the pairs and the other backends: the geometric
            backend's shapes are fatter than coal's meshes): no run can start there.
        ObstacleFileError: the obstacles file is refused.
    """
    if collisions == "none":
        return None
    kind = COLLISION_BACKENDS[backend]
    own = [p for p in COLLISION_BACKENDS.parameters(backend) if p not in BACKEND_ARGUMENTS]
    unknown = sorted(set(parameters or {}) - set(own))
    if unknown:
        raise InvalidInput(
            f"collision backend {backend!r} has no parameter {unknown[0]!r}; its parameters: "
            f"{', '.join(own) or 'none'}"
        )
    scene = load_obstacles(obstacles) if collisions == "all" and obstacles is not None else None
    checker = kind(robot, "all" if collisions == "all" else "self", scene, matrix, **(parameters or {}))
    if checker.in_collision(robot.home):
        pairs = ", ".join(f"{a}-{b}" for a, b in checker.colliding_pairs(robot.home))
        others = ", ".join(n for n in COLLISION_BACKENDS.names() if n != backend)
        raise InvalidInput(
            f"{robot.name}'s home posture is in collision by the {backend} collision backend ({pairs}): "
            f"choose another home, or another backend ({others})"
        )
    return checker


def collision_files(checker: CollisionChecker | None) -> tuple[dict[str, bytes], dict[str, Any] | None]:
    """The copies a new run folder keeps of its collision checks, and their record.

    Args:
        checker: the run's checker (None: collisions "none", nothing to keep).

    Returns:
        The files by path relative to the folder, and ``resolved.collisions`` (None without a checker).

    Raises:
        InvalidInput: the checker's class is not a registered backend: a resume could not rebuild it.
    """
    if checker is None:
        return {}, None
    kind = COLLISION_BACKENDS.name_of(type(checker))
    if kind is None:
        raise InvalidInput(
            f"{type(checker).__name__} is not a registered collision backend (registered: "
            f"{', '.join(COLLISION_BACKENDS.names())}): register it so that its runs can resume"
        )
    files: dict[str, bytes] = {}
    record: dict[str, Any] = {"backend": {"kind": kind, "parameters": checker.parameters()}, "matrix": None}
    if checker.matrix is not None:
        buffer = io.BytesIO()
        arrays: dict[str, Any] = checker.matrix.arrays()
        np.savez(buffer, **arrays)
        files[MATRIX_COPY] = buffer.getvalue()
        record["matrix"] = {"copy": MATRIX_COPY, "sha256": sha256(files[MATRIX_COPY])}
    source = checker.obstacles.source
    if source is not None:
        scene = json.loads(Path(source).read_text(encoding="utf-8"))
        folder = Path(OBSTACLES_COPY).parent
        for i, item in enumerate(scene.get("obstacles", [])):
            if item.get("shape") == "mesh":  # checked by load_obstacles: a file beside the original
                mesh = (Path(source).parent / item["path"]).resolve()
                name = f"{i:02d}-{mesh.name}"
                files[str(folder / name)] = mesh.read_bytes()
                item["path"] = name
        files[OBSTACLES_COPY] = json.dumps(scene, indent=2).encode("utf-8")
        record["obstacles"] = {
            "copy": OBSTACLES_COPY,
            "sha256": sha256(files[OBSTACLES_COPY]),
            "source": str(Path(source).resolve()),
        }
    return files, record


def _copy(run: RunFolder, record: object, what: str) -> Path:
    """A collision copy's path, checked against its record."""
    if not isinstance(record, Mapping) or not isinstance(record.get("copy"), str):
        raise CorruptRun(f"{run.path / 'config.json'}: the record of the {what} copy is incomplete")
    path = run.path / record["copy"]
    try:
        data = path.read_bytes()
    except OSError:
        raise CorruptRun(f"{run.path}: the run's copy of its {what}, {record['copy']}, is missing") from None
    if sha256(data) != record.get("sha256"):
        raise CorruptRun(f"{path} has changed since the run wrote its {what} there (its SHA-256 differs)")
    return path


def _record(run: RunFolder, collisions: str) -> Mapping[str, Any]:
    """``config.json``'s ``resolved.collisions`` of a run with collision checks."""
    resolved = run.config.get("resolved")
    record = resolved.get("collisions") if isinstance(resolved, Mapping) else None
    if not isinstance(record, Mapping):
        raise CorruptRun(
            f"{run.path / 'config.json'}: collisions {collisions!r} but no 'resolved.collisions'"
        )
    return record


def collision_copies(run: RunFolder, collisions: str) -> tuple[CollisionMatrix | None, Path | None]:
    """The collision matrix and the obstacles file a run folder keeps, checked.

    Args:
        run: the run folder.
        collisions: its config's ``collisions``.

    Returns:
        The matrix (None also for a backend that keeps none) and the obstacles copy (None, None for
        collisions "none").

    Raises:
        CorruptRun: a copy is missing, changed or unreadable, or its record is.
    """
    if collisions == "none":
        return None, None
    record = _record(run, collisions)
    matrix = None
    if "matrix" not in record or record["matrix"] is not None:  # null: a backend that keeps no matrix
        path = _copy(run, record.get("matrix"), "collision matrix")
        try:
            with np.load(path, allow_pickle=False) as arrays:
                matrix = CollisionMatrix.from_arrays(dict(arrays))
        except (OSError, ValueError, InvalidInput) as exc:
            raise CorruptRun(f"{path}: not a collision matrix: {exc}") from None
    obstacles = _copy(run, record.get("obstacles"), "obstacles") if collisions == "all" else None
    return matrix, obstacles


def collision_backend(run: RunFolder, collisions: str) -> tuple[str, dict[str, Any]]:
    """The collision backend a run was made with, and its own parameters.

    Args:
        run: the run folder.
        collisions: its config's ``collisions``, not "none".

    Returns:
        The backend's name and parameters: :data:`~gbds.robot.collision_backends.UNNAMED_BACKEND` and its
        defaults for a run folder that records none (made before backends had names).

    Raises:
        CorruptRun: the record of the backend is not a name and an object of parameters.
    """
    record = _record(run, collisions)
    if "backend" not in record:
        return UNNAMED_BACKEND, {}
    backend = record["backend"]
    if not (
        isinstance(backend, Mapping)
        and isinstance(backend.get("kind"), str)
        and isinstance(backend.get("parameters"), Mapping)
    ):
        raise CorruptRun(
            f"{run.path / 'config.json'}: 'resolved.collisions.backend' must be "
            f"{{'kind': name, 'parameters': {{...}}}}, got {backend!r}"
        )
    return backend["kind"], dict(backend["parameters"])


def _mode(run: RunFolder) -> str:
    """A run's collision mode: its config's ``collisions`` section's (a mode alone in older folders)."""
    given = run.config.get("collisions", "none")
    mode = given.get("mode") if isinstance(given, Mapping) else given
    if mode not in COLLISIONS:
        raise CorruptRun(
            f"{run.path / 'config.json'}: collisions must name a mode of {COLLISIONS}, not {given!r}"
        )
    return str(mode)


def run_checker(run: RunFolder, robot: Robot) -> CollisionChecker | None:
    """A run's collision checks, rebuilt by its backend from its copies (resume, the report, the viewer,
    the learned IK).

    Args:
        run: the run folder.
        robot: its robot (:func:`~gbds.runs.copies.load_run_robot`).

    Returns:
        The checker, or None for a run without collision checks (or of a gbds before them).

    Raises:
        CorruptRun: a copy or a record is missing, changed or unreadable.
        InvalidInput: the run's backend is not registered in this gbds (naming the registered ones).
    """
    collisions = _mode(run)
    if collisions == "none":
        return None
    matrix, obstacles = collision_copies(run, collisions)
    backend, parameters = collision_backend(run, collisions)
    return build_checker(collisions, robot, obstacles, matrix, backend, parameters)


def run_obstacles(run: RunFolder) -> Obstacles | None:
    """The obstacles and floor of a run explored with collisions "all", from its copy.

    Args:
        run: the run folder.

    Returns:
        The obstacles, or None for a run of another collision mode.
    """
    if _mode(run) != "all":
        return None
    _, path = collision_copies(run, "all")
    return None if path is None else load_obstacles(path)
