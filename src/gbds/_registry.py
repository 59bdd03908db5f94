"""Components looked up by name: one registry per role (explorers, learners, collision backends).

A registry maps a name (``"ds"``, ``"llm"``, ``"coal"``) to a component's class; the parameters a user may
set, with their defaults, annotations and descriptions, are read from the class's signature and its
docstring's ``Args:`` section, so each default stays written once, in the component. A new part is its
class plus one :meth:`Registry.register` line; an installed package adds its own through a Python entry
point of the registry's group (``[gbds.explorers] theirs = theirlab.spiral:Spiral``), loaded at the first
lookup of its name.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Iterator
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import Any, Generic, TypeVar

from gbds.exceptions import InvalidInput

__all__ = ["Parameter", "Registry"]

T = TypeVar("T")
#: An ``Args:`` entry of a Google docstring: its name and the first line of its description.
_ARG = re.compile(r"(\*{0,2}\w+)(?: \([^)]*\))?: (.*)")
#: A Sphinx cross-reference (``:func:`~gbds.x.f```), shown as its last name.
_ROLE = re.compile(r":\w+:`~?(?:[\w.]*\.)?([^`]+)`")


@dataclass(frozen=True)
class Parameter:
    """One parameter of a registered component, as its constructor declares it.

    Attributes:
        name: the keyword.
        default: its default (``inspect.Parameter.empty`` when it has none).
        annotation: its annotation as written (a string under ``from __future__ import annotations``).
        doc: its description in the class's docstring (``Args:``), cross-references as plain names; empty
            when it has none.
    """

    name: str
    default: Any
    annotation: Any
    doc: str = ""

    @property
    def required(self) -> bool:
        """Whether the parameter has no default."""
        return self.default is inspect.Parameter.empty


def _args_section(text: str | None) -> dict[str, str]:
    """The descriptions of a Google docstring's ``Args:`` section by name, continuation lines joined."""
    lines = (text or "").splitlines()
    start = next((i + 1 for i, line in enumerate(lines) if line.strip() == "Args:"), len(lines))
    docs: dict[str, str] = {}
    indent, name = None, None
    for line in lines[start:]:
        depth = len(line) - len(line.lstrip())
        indent = depth if indent is None else indent
        if not line.strip() or depth < indent:
            break
        found = _ARG.fullmatch(line.strip()) if depth == indent else None
        if found:
            name = found.group(1)
            docs[name] = found.group(2)
        elif name is not None:
            docs[name] = f"{docs[name]} {line.strip()}"
    return {name: _ROLE.sub(r"\1", text) for name, text in docs.items()}


def _argument_docs(component: type[Any]) -> dict[str, str]:
    """A class's parameter descriptions: its docstring's ``Args:``, else its ``__init__``'s."""
    return {**_args_section(inspect.getdoc(component.__init__)), **_args_section(inspect.getdoc(component))}


class Registry(Generic[T]):
    """Components of one role by name.

    Args:
        role: what the components are (``"explorer"``), for the messages.
        group: the entry-point group whose entries add components (``"gbds.explorers"``; None: none).
    """

    def __init__(self, role: str, group: str | None = None) -> None:
        self.role = role
        self.group = group
        self._entries: dict[str, type[T]] = {}
        self._points: dict[str, EntryPoint] | None = None  # found at the first need

    def register(self, name: str, component: type[T]) -> type[T]:
        """Add a component under ``name``.

        Args:
            name: the name users give (``--method NAME``, ``config.json``); letters, digits, ``_``, ``-``.
            component: its class.

        Returns:
            The class, so that this can decorate it.
        """
        if not (isinstance(name, str) and name and name.replace("_", "").replace("-", "").isalnum()):
            raise InvalidInput(f"a {self.role} name must be letters, digits, '_' or '-', got {name!r}")
        if not inspect.isclass(component):
            raise InvalidInput(f"a {self.role} must be a class, got {component!r} for {name!r}")
        if name in self._entries and self._entries[name] is not component:
            raise InvalidInput(f"{self.role} {name!r} is registered already ({self._entries[name].__name__})")
        self._entries[name] = component
        return component

    def unregister(self, name: str) -> None:
        """Remove a component registered under ``name`` (a session's own part, a plugin being reloaded).

        Args:
            name: its name; an unknown one raises :class:`~gbds.exceptions.InvalidInput`.
        """
        self[name]  # an unknown name raises, naming the registered ones
        self._entries.pop(name, None)

    def _entry_points(self) -> dict[str, EntryPoint]:
        """The group's entry points by name (found once; a name registered in code wins)."""
        if self._points is None:
            found = entry_points(group=self.group) if self.group else ()
            self._points = {point.name: point for point in found}
        return self._points

    def _load(self, name: str) -> None:
        """Register the entry point of ``name``, if the group has one that is not loaded yet."""
        point = self._entry_points().get(name)
        if point is None or name in self._entries:
            return
        try:
            component = point.load()
        except Exception as exc:  # a third party's import: whatever it raises is its own
            raise InvalidInput(
                f"{self.role} {name!r} (entry point {point.value} of {self.group}) cannot be loaded: "
                f"{type(exc).__name__}: {exc}"
            ) from None
        self.register(name, component)

    def __getitem__(self, name: str) -> type[T]:
        if isinstance(name, str) and name not in self._entries:
            self._load(name)
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise InvalidInput(f"unknown {self.role} {name!r}; valid: {', '.join(self.names())}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._entries or (isinstance(name, str) and name in self._entry_points())

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def names(self) -> list[str]:
        """The registered names and those of the group's entry points (not loaded by this), sorted.

        Returns:
            The names.
        """
        return sorted(self._entries.keys() | self._entry_points().keys())

    def name_of(self, component: type[Any]) -> str | None:
        """The name a class is registered under.

        Args:
            component: a class (a subclass is not its parent).

        Returns:
            The name, or None for a class that is not registered (entry points not loaded are not
            searched).
        """
        return next((n for n, c in self._entries.items() if c is component), None)

    def parameters(self, name: str) -> dict[str, Parameter]:
        """The keyword parameters of a component's constructor, in their order.

        Args:
            name: the component's name.

        Returns:
            The parameters by name (``*args`` and ``**kwargs`` left out).
        """
        component = self[name]
        docs = _argument_docs(component)
        return {
            p.name: Parameter(p.name, p.default, p.annotation, docs.get(p.name, ""))
            for p in inspect.signature(component).parameters.values()
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
        }

    def default(self, name: str, parameter: str) -> Any:
        """One parameter's default: the one place it is written.

        Args:
            name: the component's name.
            parameter: the keyword.

        Returns:
            The default.
        """
        try:
            return self.parameters(name)[parameter].default
        except KeyError:
            raise InvalidInput(f"{self.role} {name!r} has no parameter {parameter!r}") from None
