"""The checks of a run's configuration as users type it: each field's type and range, by its name.

:class:`~gbds.runs.config.RunConfig` calls :func:`check_fields` when it is made: integers must be integers
(``1.5``, ``True`` and ``"3"`` are refused; numpy integers are taken), counts positive and the seed
non-negative, real numbers real, ``robot`` a spec object with ``load_robot``'s keys (a plain string is the
robot's ``spec``; a misspelt key is named with the closest valid one), ``keep`` counts within the run,
``noise_weights`` non-negative numbers (all zero: a :class:`~gbds.exceptions.GbdsWarning`, since the
robot would never leave its home posture) and ``eval_targets`` a list of target set names or files.
A component's parameter is checked against its annotation (:func:`check_value`: an ``int`` an integer, a
``float`` a real number, a ``str`` a non-empty string); its range is the component's to check when it is
built. The collision section's ``mode`` is one of :data:`~gbds.runs.collisions.COLLISIONS`, with
``obstacles`` (a file) exactly when it is "all" (:func:`check_collisions`).
"""

from __future__ import annotations

import difflib
import inspect
import math
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from gbds._validation import as_int
from gbds.exceptions import GbdsWarning, InvalidInput
from gbds.robot.collision_backends import COLLISION_BACKENDS
from gbds.robot.loading import load_robot
from gbds.runs.collisions import COLLISIONS

__all__ = [
    "ROBOT_KEYS",
    "annotation_kinds",
    "check_collisions",
    "check_fields",
    "check_robot",
    "check_text",
    "check_value",
]

#: The keys of a robot spec: ``load_robot``'s parameters.
ROBOT_KEYS = tuple(inspect.signature(load_robot).parameters)
#: Integer fields that may be 0 (every other integer field is a count >= 1).
_MAY_BE_ZERO = {"seed"}


def check_fields(values: Mapping[str, Any], types: Mapping[str, str]) -> dict[str, Any]:
    """Every field of a run's configuration, checked and in its canonical type.

    Args:
        values: the fields' values by name.
        types: the fields' annotations by name (``"int"``, ``"float"``, ...), as the dataclass holds them.

    Returns:
        The values to set: ints as ``int``, real numbers as Python numbers, lists as lists, the robot as
        a spec dict.
    """
    out: dict[str, Any] = {}
    for name, kind in types.items():
        value = values[name]
        if kind == "int":
            out[name] = as_int(value, name, minimum=0 if name in _MAY_BE_ZERO else 1)
        elif kind == "float":
            out[name] = _real(value, name)
        else:
            out[name] = value
    out["robot"] = check_robot(values["robot"])
    out["keep"] = _counts(values["keep"], out["samples"])
    out["noise_weights"] = _weights(values["noise_weights"])
    out["eval_targets"] = _names(values["eval_targets"])
    return out


def check_collisions(section: Mapping[str, Any]) -> dict[str, Any]:
    """The collision section: its backend's name and own parameters, its mode and its obstacles file.

    Args:
        section: ``backend``, ``parameters`` (the backend's own keywords), ``mode`` and ``obstacles`` (a
            file with mode "all", else None).

    Returns:
        The section checked, the file as a string.
    """
    backend = check_text(section["backend"], "collision backend")
    mode, obstacles = check_text(section["mode"], "collisions"), section["obstacles"]
    obstacles = None if obstacles is None else check_text(obstacles, "obstacles")
    COLLISION_BACKENDS[backend]  # an unknown name raises, naming the registered ones
    parameters = section["parameters"]
    if not (isinstance(parameters, Mapping) and all(isinstance(k, str) for k in parameters)):
        raise InvalidInput(f"collisions' parameters must be an object of keywords, got {parameters!r}")
    if mode not in COLLISIONS:
        raise InvalidInput(f"collisions must be one of {', '.join(COLLISIONS)}, got {mode!r}")
    if (obstacles is not None) != (mode == "all"):
        raise InvalidInput(
            "obstacles must be given with collisions 'all' (an obstacles file), and only then; "
            f"got collisions {mode!r} and obstacles {obstacles!r}"
        )
    return {"backend": backend, "parameters": dict(parameters), "mode": mode, "obstacles": obstacles}


def annotation_kinds(annotation: object) -> set[str]:
    """The types an annotation names, as written: ``"float | None"`` -> {"float", "None"}.

    Args:
        annotation: a string (under ``from __future__ import annotations``) or a type (taken by its name).

    Returns:
        The names of the union's members.
    """
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
    return {kind.strip() for kind in text.replace("NoneType", "None").split("|")}


def check_value(value: object, annotation: object, name: str) -> Any:
    """A component's parameter as its annotation declares it, JSON-ready.

    Args:
        value: what the caller gave.
        annotation: the constructor's annotation (``"float | None"``; a type is taken by its name); one
            of other types than int, float, bool, str and None takes any value.
        name: the parameter, for the message.

    Returns:
        ``value``: numpy numbers as Python ones, paths as strings.
    """
    kinds = annotation_kinds(annotation)
    if not kinds <= {"int", "float", "bool", "str", "None"}:
        return value.item() if isinstance(value, np.generic) else value
    if value is None and "None" in kinds:
        return None
    if "bool" in kinds and isinstance(value, bool | np.bool_):
        return bool(value)
    if "float" in kinds:
        return _real(value, name)
    if "int" in kinds:
        return as_int(value, name)
    if "str" in kinds:
        return check_text(value, name)
    raise InvalidInput(f"{name} must be {' or '.join(sorted(kinds - {'None'}))}, got {value!r}")


def check_robot(spec: object) -> dict[str, Any]:
    """A robot spec: ``load_robot``'s keyword arguments as an object; a string or path is its ``spec``.

    Args:
        spec: what the caller gave.

    Returns:
        A new spec dict (``spec`` as a string).
    """
    if isinstance(spec, str | Path):
        return {"spec": str(spec)}
    if not isinstance(spec, Mapping):
        raise InvalidInput(
            f"robot must be a robot name or file, or an object of load_robot's arguments, got {spec!r}"
        )
    out = dict(spec)
    for key in out:
        if not isinstance(key, str) or key not in ROBOT_KEYS:
            close = difflib.get_close_matches(str(key), ROBOT_KEYS, n=1, cutoff=0.5)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise InvalidInput(f"robot has no option {key!r}; {hint}valid: {', '.join(ROBOT_KEYS)}")
    if "spec" in out:
        if not isinstance(out["spec"], str | Path) or not str(out["spec"]):
            raise InvalidInput(f"robot spec must be a robot name or file, got {out['spec']!r}")
        out["spec"] = str(out["spec"])
    return out


def _real(value: object, name: str) -> float | int:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInput(f"{name} must be a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise InvalidInput(f"{name} must be a finite number, got {value!r}")
    return value.item() if isinstance(value, np.generic) else value


def check_text(value: object, name: str) -> str:
    """A non-empty string (a path as its string).

    Args:
        value: what the caller gave.
        name: what it is, for the message.

    Returns:
        The string.
    """
    if isinstance(value, Path):
        return str(value)
    if not isinstance(value, str) or not value:
        raise InvalidInput(f"{name} must be a non-empty string, got {value!r}")
    return value


def _counts(value: object, samples: int) -> list[int]:
    if isinstance(value, str) or not isinstance(value, list | tuple | np.ndarray):
        raise InvalidInput(f"keep must be a list of sample counts, got {value!r}")
    return [as_int(v, f"keep count {v!r}", minimum=1, maximum=samples) for v in value]


def _weights(value: object) -> list[float] | None:
    if value is None:
        return None
    if isinstance(value, str) or not isinstance(value, list | tuple | np.ndarray):
        raise InvalidInput(f"noise_weights must be a list of numbers >= 0 (one per joint), got {value!r}")
    weights = [float(_real(v, f"noise_weights[{i}]")) for i, v in enumerate(value)]
    for i, w in enumerate(weights):
        if w < 0:
            raise InvalidInput(f"noise_weights[{i}] must be >= 0, got {w!r}")
    if weights and not any(weights):
        warnings.warn(
            "noise_weights are all zero: the robot will never leave its home posture",
            GbdsWarning,
            stacklevel=5,
        )
    return weights


def _names(value: object) -> list[str] | None:
    if value is None:
        return None
    if isinstance(value, str | Path):
        value = [value]
    if not isinstance(value, list | tuple):
        raise InvalidInput(f"eval_targets must be a list of target set names or files, got {value!r}")
    return [check_text(v, "each of eval_targets") for v in value]
