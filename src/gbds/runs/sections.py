"""A run's config sections, one per role: the component's name and every parameter it is configured with,
completed with the defaults when the config is made; and the flat keywords of the release before sections
(``RunConfig(method="gb", steps=4, radius=0.04)``, and its ``config.json``) mapped onto them, in this one
place.

A section is a JSON object: ``explorer = {"method": "ds", "step_width": 0.05, "home_period": 100}``,
``learner = {"kind": "llm", "radius": 0.03, ...}``,
``collisions = {"backend": "geometric", "parameters": {}, "mode": "none", "obstacles": None}``. An explorer's
or learner's keys are its constructor's parameters that the run does not supply
(:mod:`gbds.runs.context`), with the constructor's defaults; a default the signature leaves to the task
(None) is the class's ``resolve_defaults`` for the robot's task dimension, so that ``config.json`` holds
every number. A flat keyword goes to the section of the chosen component that takes it; one that only
another component of the role takes (``steps`` or ``targets`` with ``method="ds"``) is ignored, as it
always was, with a :class:`~gbds.exceptions.GbdsWarning` saying so.
"""

from __future__ import annotations

import difflib
import inspect
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gbds._registry import Parameter, Registry
from gbds.exceptions import CorruptRun, GbdsWarning, InvalidInput
from gbds.exploration.registry import DEFAULT_EXPLORER, EXPLORERS
from gbds.learning.registry import DEFAULT_LEARNER, LEARNERS
from gbds.robot.collision_backends import DEFAULT_BACKEND, UNNAMED_BACKEND
from gbds.robot.task_spaces import task_space
from gbds.runs.collisions import COLLISIONS
from gbds.runs.context import RESOLVED, ROBOT_FACTS
from gbds.runs.fields import check_collisions, check_text, check_value

__all__ = [
    "DEFAULT_COLLISIONS",
    "EXPLORER",
    "FLAT_KEYS",
    "LEARNER",
    "ROLES",
    "Role",
    "complete",
    "configured",
    "flat_values",
    "is_flat",
    "named_backend",
    "own_targets",
    "parameter_names",
    "recorded_explorer",
    "resolved_defaults",
    "sections",
]


@dataclass(frozen=True)
class Role:
    """A role of a run's components, and its config section.

    Attributes:
        section: the section's name in the config (``"explorer"``).
        key: the section's entry that names the component (``"method"``).
        registry: the role's components by name.
        default: the component of a config that names none.
    """

    section: str
    key: str
    registry: Registry[Any]
    default: str


EXPLORER = Role("explorer", "method", EXPLORERS, DEFAULT_EXPLORER)
LEARNER = Role("learner", "kind", LEARNERS, DEFAULT_LEARNER)
#: The roles whose components are registered, in the order of the config's sections.
ROLES = (EXPLORER, LEARNER)
#: The collision section of a config that gives none: the paper's protocol, which ignores collisions.
DEFAULT_COLLISIONS: dict[str, Any] = {
    "backend": DEFAULT_BACKEND,
    "parameters": {},
    "mode": COLLISIONS[0],
    "obstacles": None,
}


#: The flat keywords that are no component's parameter: the explorer's method, and the collision section's
#: obstacles file and backend.
FLAT_KEYS = ("method", "obstacles", "collision_backend")


def configured(role: Role, name: str) -> dict[str, Parameter]:
    """The parameters a component's section holds: its constructor's, but for those the run supplies.

    Args:
        role: the component's role.
        name: its registered name.

    Returns:
        The parameters by name, in the constructor's order.
    """
    return {n: p for n, p in role.registry.parameters(name).items() if n not in ROBOT_FACTS}


def parameter_names() -> set[str]:
    """The section parameters of every registered component (one that cannot be loaded passed over).

    Returns:
        Their names.
    """
    names: set[str] = set()
    for role in ROLES:
        for component in role.registry.names():
            try:
                names.update(configured(role, component))
            except InvalidInput:
                continue
    return names


def resolved_defaults(component: type[Any], task_axes: str) -> dict[str, Any]:
    """The defaults a component's signature leaves to the task (None), by its ``resolve_defaults``.

    Args:
        component: the component's class.
        task_axes: the robot's task axes.

    Returns:
        The numbers by parameter (empty for a class without ``resolve_defaults``); the hook is given the
        facts it names of ``n_task`` and ``task_space``.
    """
    hook = getattr(component, "resolve_defaults", None)
    if hook is None:
        return {}
    space = task_space(task_axes)
    facts = {"n_task": space.k, "task_space": space}
    return dict(hook(**{n: facts[n] for n in inspect.signature(hook).parameters if n in facts}))


def complete(role: Role, given: Mapping[str, Any], task_axes: str) -> dict[str, Any]:
    """A section with every parameter of its component, checked (:func:`~gbds.runs.fields.check_value`).

    Args:
        role: the section's role.
        given: what the config gives (the component's name under ``role.key``, else the role's default).
        task_axes: the robot's task axes, for the defaults left to the task dimension.

    Returns:
        The component's name and its parameters, JSON-ready.
    """
    name = check_text(given.get(role.key, role.default), role.key)
    parameters = configured(role, name)
    unknown = [k for k in given if k != role.key and k not in parameters]
    if unknown:
        raise InvalidInput(
            f"{role.registry.role} {name!r} has no parameter {unknown[0]!r}; "
            f"valid: {', '.join(parameters) or 'none'}"
        )
    defaults = resolved_defaults(role.registry[name], task_axes)
    out: dict[str, Any] = {role.key: name}
    for p in parameters.values():
        value = given.get(p.name)
        if value is None and p.name in defaults:
            value = defaults[p.name]
        elif p.name not in given:
            if p.name not in RESOLVED and p.required:
                raise InvalidInput(f"{role.registry.role} {name!r} needs its parameter {p.name!r}")
            value = RESOLVED[p.name].default if p.name in RESOLVED else p.default
        out[p.name] = (
            check_text(value, p.name) if p.name in RESOLVED else check_value(value, p.annotation, p.name)
        )
    return out


def _given(role: Role, value: object) -> dict[str, Any]:
    """A section as given: an object of its entries, the component's name alone, or nothing."""
    if value is None:
        return {}
    if isinstance(value, str):
        return {role.key: value}
    if not isinstance(value, Mapping):
        raise InvalidInput(
            f"{role.section} must be a {role.key} name or an object of its parameters, got {value!r}"
        )
    return dict(value)


def _put(section: dict[str, Any], name: str, value: Any) -> None:
    """Set an entry given as a flat keyword, refusing another value given in the section."""
    if name in section and section[name] != value:
        raise InvalidInput(f"{name} is given twice, {section[name]!r} in its section and {value!r}")
    section[name] = value


def _unknown(name: str, known: set[str]) -> InvalidInput:
    close = difflib.get_close_matches(name, sorted(known | set(FLAT_KEYS)), n=1, cutoff=0.7)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return InvalidInput(f"unknown run option {name!r}{hint}")


def _warn_ignored(name: str, value: Any, chosen: Mapping[str, str]) -> None:
    """Say that a parameter no chosen component takes is ignored, naming those that take it."""
    takers, count = [], 0
    for role in ROLES:
        names = []
        for component in role.registry.names():
            try:
                if name in configured(role, component):
                    names.append(component)
            except InvalidInput:  # a component that cannot be loaded takes nothing
                continue
        count += len(names)
        if names:
            takers.append(f"the {role.registry.role}{'s' if len(names) > 1 else ''} {', '.join(names)}")
    what = " and ".join(f"the {r.registry.role} {chosen[r.section]}" for r in ROLES)
    verb = "takes" if count == 1 else "take"
    message = f"{name}={value!r} is ignored: only {' and '.join(takers)} {verb} it, and the run has {what}"
    if name == "targets":
        message += (
            "; the learning curve is not measured on them either: give them as eval_targets (--eval-targets)"
        )
    warnings.warn(
        message,
        GbdsWarning,
        stacklevel=4,  # RunConfig's caller
    )


def _collisions(given: object, obstacles: Any, backend: Any) -> dict[str, Any]:
    """The collision section: given as a mode ("self"), an object of its entries, or nothing; the flat
    ``obstacles`` and ``collision_backend`` (None: not given) put into it."""
    section: dict[str, Any]
    if given is None:
        section = {}
    elif isinstance(given, str):
        section = {"mode": given}
    elif isinstance(given, Mapping):
        section = dict(given)
    else:
        raise InvalidInput(f"collisions must be a mode ({', '.join(COLLISIONS)}) or an object, got {given!r}")
    unknown = sorted(set(section) - set(DEFAULT_COLLISIONS))
    if unknown:
        raise InvalidInput(f"collisions has no entry {unknown[0]!r}; valid: {', '.join(DEFAULT_COLLISIONS)}")
    if obstacles is not None:
        _put(section, "obstacles", str(obstacles) if isinstance(obstacles, Path) else obstacles)
    if backend is not None:
        _put(section, "backend", backend)
    return check_collisions({**DEFAULT_COLLISIONS, **section})


def sections(
    explorer: object, learner: object, collisions: object, flat: Mapping[str, Any], task_axes: str
) -> dict[str, dict[str, Any]]:
    """A config's sections, complete, from the sections given and the flat keywords.

    Args:
        explorer: the explorer section (an object, or the method's name alone; None: the defaults).
        learner: the learner section (an object, or the kind's name alone; None: the defaults).
        collisions: the collision section (an object, or the mode alone; None: the defaults).
        flat: the flat keywords: :data:`FLAT_KEYS` and any component's parameters.
        task_axes: the robot's task axes.

    Returns:
        The sections by name (``explorer``, ``learner``, ``collisions``).
    """
    given = {EXPLORER.section: _given(EXPLORER, explorer), LEARNER.section: _given(LEARNER, learner)}
    rest = {k: v for k, v in flat.items() if k not in FLAT_KEYS}
    if "method" in flat:
        _put(given[EXPLORER.section], EXPLORER.key, flat["method"])
    chosen = {r.section: check_text(given[r.section].get(r.key, r.default), r.key) for r in ROLES}
    for name, value in rest.items():
        takers = [r for r in ROLES if name in configured(r, chosen[r.section])]
        if not takers and name not in (known := parameter_names()):
            raise _unknown(name, known)
        if not takers:
            _warn_ignored(name, value, chosen)
        for role in takers:
            _put(given[role.section], name, value)
    out = {r.section: complete(r, given[r.section], task_axes) for r in ROLES}
    out["collisions"] = _collisions(collisions, flat.get("obstacles"), flat.get("collision_backend"))
    return out


def flat_values(config_sections: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The sections in the flat spelling: each entry under the keyword that sets it.

    Args:
        config_sections: the complete sections by name.

    Returns:
        ``method``, ``learner`` (the learner's kind), ``collisions`` (the mode), ``obstacles``,
        ``collision_backend`` and each component's parameters (an explorer's first, where both take one).
    """
    explorer, learner = config_sections[EXPLORER.section], config_sections[LEARNER.section]
    collisions = config_sections["collisions"]
    out = {k: v for k, v in learner.items() if k != LEARNER.key}
    out.update({k: v for k, v in explorer.items() if k != EXPLORER.key})
    return {
        **out,
        "method": explorer[EXPLORER.key],
        "learner": learner[LEARNER.key],
        "collisions": collisions["mode"],
        "obstacles": collisions["obstacles"],
        "collision_backend": collisions["backend"],
    }


def is_flat(data: Mapping[str, Any]) -> bool:
    """Whether a ``config.json`` is of a release before sections: its method is a key of its own.

    Args:
        data: the ``config.json`` object.

    Returns:
        True for the flat layout, whose ``explorer`` key is the explorer's record.
    """
    return "method" in data


def named_backend(data: Mapping[str, Any]) -> dict[str, Any]:
    """A ``config.json``'s keys, its collision checks' backend named: one that names none was written
    before backends had names, by coal (:data:`~gbds.robot.collision_backends.UNNAMED_BACKEND`), not by
    today's default.

    Args:
        data: the ``config.json`` object's config keys.

    Returns:
        The keys, ``collisions`` given the backend where it checks collisions and names none.
    """
    section = data.get("collisions")
    if "collision_backend" in data or section is None:
        return dict(data)
    if isinstance(section, str):
        section = {"mode": section}
    if (
        not isinstance(section, Mapping)
        or "backend" in section
        or section.get("mode", COLLISIONS[0]) == COLLISIONS[0]
    ):
        return dict(data)  # nothing to name (a wrong type is the config's own error)
    return {**data, "collisions": {**section, "backend": UNNAMED_BACKEND}}


def recorded_explorer(data: Mapping[str, Any]) -> dict[str, Any] | None:
    """The explorer's parameters as the run recorded them when it was made (``explorer.config()``).

    Args:
        data: the run's ``config.json``.

    Returns:
        Its ``resolved.explorer`` (a release before sections: its ``explorer``), or None (a run of a gbds
        before the record).
    """
    resolved = data.get("resolved")
    record = (
        data.get("explorer")
        if is_flat(data)
        else (resolved if isinstance(resolved, Mapping) else {}).get("explorer")
    )
    if record is not None and not isinstance(record, dict):
        raise CorruptRun("config.json's explorer record is not an object")
    return record


def own_targets(explorer: Mapping[str, Any]) -> str | None:
    """The target set an explorer trains on: its ``targets`` parameter (Goal Babbling's).

    Args:
        explorer: the config's explorer section.

    Returns:
        The set's name or file, or None for an explorer that takes no targets.
    """
    targets = explorer.get("targets")
    return None if targets is None else str(targets)
