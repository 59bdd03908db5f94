"""The run parameters of ``gbds explore`` as options, read from where they are defined: the components'
choices (``--method``, ``--learner``) and parameters from the registries, each option's help from its
component's docstring and its default from its signature; the run's own fields (the noise, the weights,
the learning curve's and the checkpoints' spacing) from :class:`~gbds.runs.config.RunConfig`. An option's
name is its keyword with dashes (``--step-width``); every option defaults to None, so that what the user
typed is told from a default (:func:`typed_options`).
"""

from __future__ import annotations

import argparse
import inspect
import re
import warnings
from collections.abc import Callable
from typing import Any

from gbds._registry import Parameter
from gbds.cli.values import number, whole
from gbds.exceptions import GbdsWarning, InvalidInput
from gbds.runs.config import RunConfig, flat_names
from gbds.runs.context import RESOLVED
from gbds.runs.fields import annotation_kinds
from gbds.runs.sections import EXPLORER, FLAT_KEYS, LEARNER, ROLES, Role, configured, resolved_defaults

__all__ = ["RUN_HELP", "add_choice_options", "add_parameter_options", "run_default", "typed_options"]

#: The help of each RunConfig field that ``gbds explore`` sets by an option of the same name; the
#: default shown is the field's own.
RUN_HELP = {
    "sigma": "noise amplitude sigma",
    "sigma_delta": "noise drift sigma_delta",
    "noise_scale": "target offset [m] that counts as one noise unit",
    "eff_max": "clip of w_eff",
    "prismatic_scale": "radians one metre of prismatic travel counts as",
    "eval_every": "evaluate every N samples",
    "checkpoint_every": "resume point every N samples",
}
#: The option that names each role's component, and what it chooses.
_CHOICES = {EXPLORER.section: ("--method", "the explorer"), LEARNER.section: ("--learner", "the learner")}
#: A docstring's note on what None means, which the option's help says with the numbers.
_NONE_NOTE = re.compile(r"\s*\(None: [^)]*\)")


def run_default(name: str) -> Any:
    """The default of one of :class:`RunConfig`'s fields: the one place it is written.

    Args:
        name: the field.

    Returns:
        Its default.
    """
    return inspect.signature(RunConfig).parameters[name].default


def _components(role: Role) -> dict[str, str]:
    """The role's components by name, each with its class's name (one that cannot be loaded: said once,
    and left out)."""
    out = {}
    for name in role.registry.names():
        try:
            out[name] = role.registry[name].__name__
        except InvalidInput as exc:
            warnings.warn(str(exc), GbdsWarning, stacklevel=3)
    return out


def add_choice_options(p: argparse.ArgumentParser) -> dict[str, dict[str, str]]:
    """``--method`` and ``--learner``: a component of each role, among every registered one.

    Args:
        p: the command's parser.

    Returns:
        The loadable components of each role by section name, as :func:`add_parameter_options` takes them.
    """
    components = {role.section: _components(role) for role in ROLES}
    for role in ROLES:
        option, what = _CHOICES[role.section]
        listed = ", ".join(f"{name} ({cls})" for name, cls in components[role.section].items())
        p.add_argument(
            option,
            dest=role.key if role is EXPLORER else role.section,
            choices=role.registry.names(),
            help=f"{what}: {listed} (default {role.default})",
        )
    return components


def _convert(parameter: Parameter) -> Callable[[str], Any]:
    """The option's value type, by the parameter's annotation: an int a whole number (>= 1 unless its
    default is smaller), a float a number, anything else text."""
    kinds = annotation_kinds(parameter.annotation)
    if "float" in kinds:
        return number()
    if "int" in kinds:
        default = parameter.default
        return whole(min(1, default) if isinstance(default, int) and not isinstance(default, bool) else 1)
    return str


def _shown(role: Role, name: str, parameter: Parameter) -> str:
    """A component's default of one parameter as the help shows it (one left to the task dimension: for
    positions and with orientation)."""
    if parameter.name in RESOLVED:
        return str(RESOLVED[parameter.name].default)
    position, pose = (resolved_defaults(role.registry[name], axes) for axes in ("xyz", "pose"))
    if parameter.default is None and parameter.name in position:
        return f"{position[parameter.name]:g} for positions, {pose[parameter.name]:g} with orientation"
    default = parameter.default
    return (
        f"{default:g}" if isinstance(default, int | float) and not isinstance(default, bool) else str(default)
    )


def _help(takers: list[tuple[Role, str, Parameter]]) -> str:
    """One option's help: the components that take it, its description (the shortest of theirs: a
    subclass's adds its own detail) and their defaults."""
    first = min((p for _, _, p in takers), key=lambda p: len(p.doc) or 10**6)
    doc = _NONE_NOTE.sub("", first.doc).replace("``", "").rstrip(".")
    text = RESOLVED[first.name].help if first.name in RESOLVED else doc
    defaults = {name: _shown(role, name, p) for role, name, p in takers}
    shown = ", ".join(dict.fromkeys(defaults.values()))
    if len(set(defaults.values())) > 1:
        shown = ", ".join(f"{name} {value}" for name, value in defaults.items())
    return f"{', '.join(defaults)}: {text} ({shown})"


def add_parameter_options(group: argparse._ArgumentGroup, components: dict[str, dict[str, str]]) -> None:
    """One option per run field of :data:`RUN_HELP` and per parameter of the registered components.

    Args:
        group: the argument group to add them to (unset options keep the defaults).
        components: the components of each role (:func:`add_choice_options`).
    """
    for name, text in RUN_HELP.items():
        default = run_default(name)
        annotation = inspect.signature(RunConfig).parameters[name].annotation
        convert = whole(1) if annotation == "int" else number()
        group.add_argument(f"--{name.replace('_', '-')}", type=convert, help=f"{text} ({default:g})")
    takers: dict[str, list[tuple[Role, str, Parameter]]] = {}
    for role in ROLES:
        for name in components[role.section]:
            for parameter in configured(role, name).values():
                takers.setdefault(parameter.name, []).append((role, name, parameter))
    taken = set(inspect.signature(RunConfig).parameters) | set(FLAT_KEYS)
    for name, of in takers.items():
        if name not in taken:
            group.add_argument(f"--{name.replace('_', '-')}", type=_convert(of[0][2]), help=_help(of))


def typed_options(args: argparse.Namespace) -> dict[str, Any]:
    """The run parameters the user typed, by :class:`RunConfig`'s keyword (the robot apart).

    Args:
        args: the parsed options of ``gbds explore`` (each None unless typed).

    Returns:
        Keyword -> value, for every keyword whose option was given (sections' entries in the flat
        spelling: ``method``, ``learner``, ``step_width``, ...).
    """
    return {n: getattr(args, n) for n in flat_names() if n != "robot" and getattr(args, n, None) is not None}
