"""The small interface every goal-selection strategy implements.

Each sample, the run loop asks the explorer for a :class:`Proposal`: the next target x*, and whether
to follow it with the inverse estimate (and noise) or to return towards the home posture q_home. After
the robot moved, the explorer sees the position x it reached and decides what comes next. The explorer
never sees the learner or the robot.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray

__all__ = ["EVENT_HOME", "EVENT_NEW_DIRECTION", "EVENT_NEW_TARGET", "Explorer", "Proposal"]

#: Flags of a sample's ``event`` (the run folder's ``event`` column): a new target, a new direction,
#: a return towards the home posture.
EVENT_NEW_TARGET, EVENT_NEW_DIRECTION, EVENT_HOME = 1, 2, 4


class Proposal(NamedTuple):
    """x_star (k,) [m]; home: -1 to reach for x_star with g(x*) + noise, else a fraction in (0, 1]:
    command q = q_from + home (q_home - q_from), q_from the last command before the return began;
    event: the EVENT_* flags of this sample."""

    x_star: FloatArray
    home: float
    event: int


@runtime_checkable
class Explorer(Protocol):
    """A goal-selection strategy: proposes targets x*, observes reached positions x."""

    name: str

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin at the home position x_home (k,) with the explorer's own random generator."""

    def propose(self) -> Proposal:
        """The next sample's target."""

    def observe(self, x: FloatArray) -> None:
        """The position x (k,) [m] that the last proposal reached."""

    def config(self) -> dict[str, Any]:
        """The explorer's parameters, JSON-ready (for the run's config.json)."""

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit, as arrays."""

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Restore ``state()``."""
