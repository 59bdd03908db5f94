"""The one exception family of gbds: every error a user can cause is a :class:`GbdsError`."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "CorruptRun",
    "DiskFull",
    "ForeignFile",
    "FrameNotFound",
    "GbdsError",
    "GbdsWarning",
    "InvalidInput",
    "JointNotFound",
    "ModelFileError",
    "NameNotFound",
    "NonFiniteError",
    "ObstacleFileError",
    "RobotFileError",
    "RobotNotFound",
    "RunError",
    "RunLocked",
    "ShapeError",
    "TargetSetNotFound",
    "UnsafeXacro",
    "UnsupportedRobot",
    "XacroError",
]


class GbdsError(Exception):
    """Base of every error gbds raises on bad input or bad files."""


class RobotFileError(GbdsError):
    """A robot description file is missing, unreadable or malformed."""


class XacroError(RobotFileError):
    """xacro failed to expand a ``.xacro`` file."""


class UnsafeXacro(XacroError):
    """A xacro file, read as data, uses a construct that would run code, read the environment or read a
    file outside its folder (the message names the file and the construct)."""


class ObstacleFileError(GbdsError):
    """An obstacles file is unreadable, not JSON, or has a wrong item (the message names the file and the
    item)."""


class UnsupportedRobot(GbdsError):
    """The robot has a feature gbds refuses (multi-DOF joint on the chain, mimic joint, ...)."""


class NameNotFound(GbdsError, LookupError):
    """A name (frame, joint, robot, target set) is not known; the message lists the closest valid ones."""

    kind = "name"

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        valid = sorted(set(valid))
        close = difflib.get_close_matches(name, valid, n=5, cutoff=0.5)
        if len(valid) <= 12:
            hint = f"valid: {', '.join(valid)}"
        elif close:
            hint = f"closest: {', '.join(close)} ({len(valid)} valid names)"
        else:
            hint = f"{len(valid)} valid names, e.g. {', '.join(valid[:8])}, ..."
        super().__init__(f"unknown {self.kind} {name!r}; {hint}")
        self.name = name
        self.valid = valid
        self.closest = close

    def __str__(self) -> str:  # LookupError would otherwise quote the message
        return str(self.args[0])

    def __reduce__(self) -> tuple[type[NameNotFound], tuple[str, list[str]]]:
        # pickled across processes (sweeps): rebuild from the name and the valid names, not the message
        return (type(self), (self.name, self.valid))


class FrameNotFound(NameNotFound):
    """No frame of that name in the robot model."""

    kind = "frame"


class JointNotFound(NameNotFound):
    """No joint of that name in the robot model."""

    kind = "joint"


class RobotNotFound(NameNotFound):
    """A robot spec that is neither a built-in robot, a file, nor an example-robot-data robot."""

    kind = "robot"


class TargetSetNotFound(NameNotFound):
    """Neither a named target set nor an existing file."""

    kind = "target set"


class InvalidInput(GbdsError, ValueError):
    """An argument has the wrong value."""


class ShapeError(InvalidInput):
    """An array has the wrong shape."""


class NonFiniteError(InvalidInput):
    """An array holds NaN or inf."""


class RunError(GbdsError):
    """A run folder cannot be created, resumed or read."""


class CorruptRun(RunError):
    """A run folder's files are missing, truncated or inconsistent."""


class ForeignFile(CorruptRun):
    """A file in a run folder belongs to another run (its run id differs) or is not the one recorded."""


class RunLocked(RunError):
    """Another process is writing the run folder (it holds the folder's lock)."""


class DiskFull(GbdsError, OSError):
    """A file could not be written for lack of space; nothing partial is left behind."""


class ModelFileError(GbdsError):
    """An exported model file is unreadable, truncated, tampered with, of an incompatible version, or for
    another robot."""


class GbdsWarning(UserWarning):
    """Something gbds can go on with but that is likely not what the user wants (a singular home posture,
    all noise weights zero, an input file changed since a run copied it); the CLI prints it as one line."""


class ViewerError(GbdsError):
    """The viewer cannot start, draw, or write its HTML file."""
