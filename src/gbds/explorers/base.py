"""The small interface every goal-selection strategy implements.

Each sample, the run loop asks the explorer for a :class:`Proposal`: the next target x*, and whether
to follow it with the inverse estimate (and noise) or to return towards the home posture q_home. After
the robot moved, the explorer sees the position x it reached and decides what comes next. The explorer
never sees the learner or the robot.
"""

from __future__ import annotations

import json
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

__all__ = ["Explorer", "Proposal", "rng_state", "set_rng_state"]

FloatArray = NDArray[np.float64]


class Proposal(NamedTuple):
    """x_star (k,) [m]; home: -1 to reach for x_star with g(x*) + noise, else a fraction in (0, 1]:
    command q = q_from + home (q_home - q_from), q_from the last command before the return began;
    event: the store's EVENT_* flags of this sample."""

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


def rng_state(rng: np.random.Generator) -> NDArray[Any]:
    """A random generator's state as a 0-d string array (for checkpoints)."""
    return np.array(json.dumps(rng.bit_generator.state))


def set_rng_state(rng: np.random.Generator, state: NDArray[Any]) -> None:
    rng.bit_generator.state = json.loads(str(state))
