"""What a user gives along with a resume, compared with the run's config: the fields that differ.

A resumed run goes on under its own config; options given with ``--resume`` that disagree with it are
named so that the command can stop instead of silently ignoring them. A larger sample count is not a
difference: it extends the run.
"""

from __future__ import annotations

import inspect
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from gbds.exceptions import InvalidInput
from gbds.robot.loading import load_robot
from gbds.runs.config import RunConfig, flat_names

__all__ = ["config_differences"]


def _plain(value: Any) -> Any:
    """``value`` as JSON holds it (tuples as lists, numpy numbers as Python ones, paths as strings)."""
    try:
        return json.loads(json.dumps(value, default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v)))
    except (TypeError, ValueError):
        return value


def _same_file(a: Any, b: Any) -> bool:
    """Whether two specs name the same existing file (``arm.urdf`` and ``/home/me/arm.urdf``)."""
    if not isinstance(a, str) or not isinstance(b, str):
        return False
    try:
        pa, pb = Path(a).expanduser(), Path(b).expanduser()
        return pa.is_file() and pb.is_file() and pa.resolve() == pb.resolve()
    except OSError:
        return False


def _robot_options(spec: Any) -> dict[str, Any]:
    """A robot spec with ``load_robot``'s defaults filled in and unset (None) options dropped."""
    if isinstance(spec, str | Path):
        spec = {"spec": str(spec)}
    if not isinstance(spec, Mapping):
        raise InvalidInput(f"robot must be a robot spec object, got {spec!r}")
    defaults = {
        name: p.default
        for name, p in inspect.signature(load_robot).parameters.items()
        if p.default is not inspect.Parameter.empty
    }
    merged = {**defaults, **{k: v for k, v in spec.items() if v is not None}}
    return {k: _plain(v) for k, v in merged.items() if v is not None}


def config_differences(config: RunConfig, given: Mapping[str, Any]) -> list[str]:
    """The options given with a resume that disagree with the run's config.

    Args:
        config: the run's config.
        given: options by the keyword of :class:`~gbds.runs.config.RunConfig` that sets them, in its flat
            spelling (``method``, ``step_width``, ``collisions``; values as the config would hold them),
            and ``"robot"``: a robot spec (``load_robot``'s arguments).

    Returns:
        One line per difference, ``"name: run has X, given Y"`` (``"robot.KEY: ..."`` for the robot's
        options), in the order given; empty when everything agrees. A ``samples`` larger than the run's
        is not a difference (it extends the run), nor a parameter of another component than the run's
        (which the run's config leaves out).
    """
    known, flat = flat_names(), config.flat()
    out = []
    for name, value in given.items():
        if name not in known or name == "explorer" or (isinstance(value, Mapping) and name != "robot"):
            raise InvalidInput(f"unknown run option {name!r}; valid: {', '.join(sorted(flat))}")
        if name not in flat:
            continue
        have = flat[name]
        if name == "robot":
            run_robot, given_robot = _robot_options(have), _robot_options(value)
            for key in sorted(run_robot.keys() | given_robot.keys()):
                a, b = run_robot.get(key), given_robot.get(key)
                if a != b and not (key == "spec" and _same_file(a, b)):
                    out.append(f"robot.{key}: run has {a!r}, given {b!r}")
        elif name == "samples":
            if value is not None and not (isinstance(value, int | float) and value >= have):
                out.append(f"samples: run has {have!r}, given {value!r} (a run cannot be shortened)")
        elif _plain(value) != _plain(have) and not _same_file(value, have):
            out.append(f"{name}: run has {have!r}, given {value!r}")
    return out
