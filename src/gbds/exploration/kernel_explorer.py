"""The base of explorers that ship kernels: their state is a record of named arrays, their algorithm two
numba functions, and the Python methods are thin calls into them.

An explorer that derives from :class:`KernelExplorer` keeps everything it changes while exploring in
:attr:`KernelExplorer.arrays`, a ``NamedTuple`` of arrays (and constants) that numba takes as it is, and
names its two kernels in :attr:`KernelExplorer.kernels`:

- ``propose(arrays, rng, x_star) -> (home, event)``: the next target written into ``x_star`` (k,) [m], the
  home fraction (:data:`~gbds.exploration.explorer.REACH` to reach for it) and the sample's ``EVENT_*``
  flags; or, before changing anything, ``event`` :data:`NEED_ROOM` when an array must grow first
  (:meth:`KernelExplorer.make_room`, then the same call again).
- ``observe(arrays, x) -> code``: see the position reached (k,) [m]; 0, :data:`NEED_ROOM` (as above), or a
  positive code of the explorer's own that :meth:`KernelExplorer.raise_for` turns into an error. A
  ``propose`` that returned without :data:`NEED_ROOM` guarantees the following ``observe`` has room.

The compiled exploration loop (:mod:`gbds.runs._block`) calls the same two kernels inside its block of
samples, so a run is the same bit for bit on either path, and an explorer of a lab's own runs at compiled
speed as soon as it ships kernels (docs/extending.md). The random generator is numpy's: numba's draws are
numpy's and advance the same state.
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from collections.abc import Iterator
from typing import Any, ClassVar, NamedTuple, NoReturn

import numpy as np
from numpy.typing import NDArray

from gbds._state import restore, rng_state, set_rng_state
from gbds._typing import FloatArray
from gbds.exceptions import CorruptRun, GbdsError, InvalidInput
from gbds.exploration.explorer import Proposal

__all__ = ["NEED_ROOM", "ExplorerKernels", "KernelExplorer"]

#: A propose kernel's event, or an observe kernel's code, when it changed nothing because an array of the
#: explorer must grow first.
NEED_ROOM = -1


class ExplorerKernels(NamedTuple):
    """An explorer's two kernels (numba functions, see the module).

    Attributes:
        propose: ``(arrays, rng, x_star) -> (home, event)``.
        observe: ``(arrays, x) -> code``.
    """

    propose: Any
    observe: Any


class KernelExplorer(ABC):
    """An explorer whose algorithm is its :attr:`kernels` over its :attr:`arrays`.

    Subclasses set :attr:`name` and :attr:`kernels` and build their arrays in :meth:`initial_arrays`;
    :meth:`config`, :meth:`state` and :meth:`set_state` follow from the constructor's parameters and the
    arrays' fields (override them to keep other names). Those that grow arrays override :meth:`make_room`.
    """

    name: str
    kernels: ClassVar[ExplorerKernels]
    rng: np.random.Generator
    x_home: FloatArray

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin a run at the home position.

        Args:
            x_home: the home position x_home = FK(q_home) (k,) [m].
            rng: the explorer's own random generator (its state is part of :meth:`state`).
        """
        self.rng = rng
        self.x_home = np.array(x_home, dtype=np.float64)
        self._arrays = self.initial_arrays(self.x_home)

    @property
    def arrays(self) -> Any:
        """The explorer's state as its kernels take it (the explorer's own arrays, not copies). An
        explorer made of parts that grow their own arrays (a frontier, regions) puts their current
        arrays in here."""
        return self._arrays

    @abstractmethod
    def initial_arrays(self, x_home: FloatArray) -> Any:
        """The kernels' arrays at the start of a run.

        Args:
            x_home: the home position (k,) [m], a fresh float64 array.

        Returns:
            The ``NamedTuple`` the kernels take.
        """

    def propose(self) -> Proposal:
        """The next sample's target, from the propose kernel.

        Returns:
            The target x* (a new array), whether to reach for it or return home, and the sample's events.
        """
        x_star = np.empty(self.x_home.shape[0])
        propose = self.kernels.propose
        home, event = propose(self.arrays, self.rng, x_star)
        while event == NEED_ROOM:
            self.make_room()
            home, event = propose(self.arrays, self.rng, x_star)
        return Proposal(x_star, float(home), int(event))

    def observe(self, x: FloatArray) -> None:
        """See where the last proposal took the robot, through the observe kernel.

        Args:
            x: the position reached, a float64 array (k,) [m].
        """
        observe = self.kernels.observe
        code = observe(self.arrays, x)
        while code == NEED_ROOM:
            self.make_room()
            code = observe(self.arrays, x)
        if code:
            self.raise_for(int(code), x)

    def make_room(self) -> None:
        """Grow the arrays a kernel found full (it changed nothing); the kernel is then called again."""
        raise GbdsError(f"explorer {self.name!r} asked for room but grows no arrays (make_room)")

    def raise_for(self, code: int, x: FloatArray) -> NoReturn:
        """Raise the error an observe kernel's code stands for.

        Args:
            code: the kernel's positive code.
            x: the position it refused (k,) [m].

        Returns:
            Never: it raises (by default :class:`~gbds.exceptions.InvalidInput`).
        """
        raise InvalidInput(f"explorer {self.name!r} refused the position {x} (code {code})")

    def config(self) -> dict[str, Any]:
        """The explorer's parameters, for the run's ``config.json``: by default ``method`` and every
        constructor parameter, read from the attribute of the same name.

        Returns:
            A JSON-ready dict.
        """
        names = inspect.signature(type(self)).parameters
        return {"method": self.name, **{n: _json_ready(getattr(self, n)) for n in names}}

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit: by default every array of :attr:`arrays` by its
        field name (a nested record's under ``field.``) and the generator's state (``rng``).

        Returns:
            Arrays by name, copies.
        """
        return {**{k: v.copy() for k, v in _fields(self.arrays, "")}, "rng": rng_state(self.rng)}

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`): by default every array of
        :attr:`arrays` written in place from the entry of its name.

        Args:
            state: what :meth:`state` returned.

        Raises:
            CorruptRun: an entry is missing or has another shape.
        """
        try:
            for key, array in _fields(self.arrays, ""):
                restore(array, state[key], key)
            set_rng_state(self.rng, state["rng"])
        except KeyError as exc:
            raise CorruptRun(f"explorer {self.name!r} state has no entry {exc}") from None


def _fields(record: Any, prefix: str) -> Iterator[tuple[str, NDArray[Any]]]:
    """The arrays of a record of named arrays, nested records' under their field's name."""
    for name, value in zip(record._fields, record, strict=True):
        if isinstance(value, np.ndarray):
            yield prefix + name, value
        elif hasattr(value, "_fields"):
            yield from _fields(value, f"{prefix}{name}.")


def _json_ready(value: Any) -> Any:
    return value.tolist() if isinstance(value, np.ndarray) else value
