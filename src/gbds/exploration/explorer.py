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

__all__ = [
    "EVENT_CUT",
    "EVENT_HOME",
    "EVENT_NEW_DIRECTION",
    "EVENT_NEW_TARGET",
    "REACH",
    "Explorer",
    "Proposal",
]

#: Flags of a sample's ``event`` (the run folder's ``event`` column): a new target, a new direction,
#: a return towards the home posture, and (set by the loop, not the explorer, with collision checks on)
#: a command cut short before a collision: the sample's q+ is not its command q*.
EVENT_NEW_TARGET, EVENT_NEW_DIRECTION, EVENT_HOME, EVENT_CUT = 1, 2, 4, 8
#: ``Proposal.home`` of a sample that reaches for x* with the inverse estimate g(x*) and noise (any
#: negative value means so; explorers propose exactly this one).
REACH = -1.0


class Proposal(NamedTuple):
    """One sample's target, as an explorer proposes it.

    Attributes:
        x_star: the target x* (k,) [m].
        home: :data:`REACH` (-1) to command g(x*) + noise; else a fraction in (0, 1] of a return home:
            the command is q = q_from + home (q_home - q_from), q_from the last command before the
            return began.
        event: the ``EVENT_*`` flags of this sample (0: none).
    """

    x_star: FloatArray
    home: float
    event: int


@runtime_checkable
class Explorer(Protocol):
    """A goal-selection strategy: proposes targets x*, observes reached positions x."""

    name: str

    def start(self, x_home: FloatArray, rng: np.random.Generator) -> None:
        """Begin a run at the home position.

        Args:
            x_home: the home position x_home = FK(q_home) (k,) [m].
            rng: the explorer's own random generator (its state is part of :meth:`state`).
        """

    def propose(self) -> Proposal:
        """The next sample's target.

        Returns:
            The target x*, whether to reach for it or return home, and the sample's events.
        """

    def observe(self, x: FloatArray) -> None:
        """See where the last proposal took the robot.

        Args:
            x: the position reached (k,) [m].
        """

    def config(self) -> dict[str, Any]:
        """The explorer's parameters, for the run's ``config.json``.

        Returns:
            A JSON-ready dict with the ``method`` name and the constructor's arguments.
        """

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            Arrays by name (the random generator's state included), as checkpoints store them.
        """

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`).

        Args:
            state: what :meth:`state` returned.
        """
