"""Components looked up by name: one registry per role (explorers, learners, collision backends, task
spaces).

A registry maps a name (``"ds"``, ``"llm"``, ``"coal"``) to a component's class; the parameters a user may
set, with their defaults and annotations, are read from the class's signature, so each default stays
written once, in the component. A new part is its class plus one :meth:`Registry.register` line.
"""

from __future__ import annotations

import inspect
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from gbds.exceptions import InvalidInput

__all__ = ["Parameter", "Registry"]

T = TypeVar("T")


@dataclass(frozen=True)
class Parameter:
    """One parameter of a registered component, as its constructor declares it.

    Attributes:
        name: the keyword.
        default: its default (``inspect.Parameter.empty`` when it has none).
        annotation: its annotation as written (a string under ``from __future__ import annotations``).
    """

    name: str
    default: Any
    annotation: Any

    @property
    def required(self) -> bool:
        """Whether the parameter has no default."""
        return self.default is inspect.Parameter.empty


class Registry(Generic[T]):
    """Components of one role by name.

    Args:
        role: what the components are (``"explorer"``), for the messages.
    """

    def __init__(self, role: str) -> None:
        self.role = role
        self._entries: dict[str, type[T]] = {}

    def register(self, name: str, component: type[T]) -> type[T]:
        """Add a component under ``name``.

        Args:
            name: the name users give (``--method NAME``, ``config.json``); letters, digits, ``_``, ``-``.
            component: its class.

        Returns:
            The class, so that this can decorate it.
        """
        if not (name and name.replace("_", "").replace("-", "").isalnum()):
            raise InvalidInput(f"a {self.role} name must be letters, digits, '_' or '-', got {name!r}")
        if name in self._entries and self._entries[name] is not component:
            raise InvalidInput(f"{self.role} {name!r} is registered already ({self._entries[name].__name__})")
        self._entries[name] = component
        return component

    def __getitem__(self, name: str) -> type[T]:
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise InvalidInput(f"unknown {self.role} {name!r}; valid: {', '.join(self.names())}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def names(self) -> list[str]:
        """The registered names, sorted.

        Returns:
            The names.
        """
        return sorted(self._entries)

    def name_of(self, component: type[Any]) -> str | None:
        """The name a class is registered under.

        Args:
            component: a class (a subclass is not its parent).

        Returns:
            The name, or None for a class that is not registered.
        """
        return next((n for n, c in self._entries.items() if c is component), None)

    def parameters(self, name: str) -> dict[str, Parameter]:
        """The keyword parameters of a component's constructor, in their order.

        Args:
            name: the component's name.

        Returns:
            The parameters by name (``*args`` and ``**kwargs`` left out).
        """
        signature = inspect.signature(self[name])
        return {
            p.name: Parameter(p.name, p.default, p.annotation)
            for p in signature.parameters.values()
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
