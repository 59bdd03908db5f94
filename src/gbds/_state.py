"""Component state in checkpoints: one encoding of random generators, one namespacing of components."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds.exceptions import CorruptRun

__all__ = ["nested", "part", "restore", "rng_state", "set_rng_state"]


def rng_state(rng: np.random.Generator) -> NDArray[Any]:
    """A random generator's state as a 0-d string array (JSON), as checkpoints store it.

    Args:
        rng: the generator.

    Returns:
        A 0-d array holding the bit generator's state as JSON text.
    """
    return np.array(json.dumps(rng.bit_generator.state))


def set_rng_state(rng: np.random.Generator, state: NDArray[Any]) -> None:
    """Restore a generator to the state :func:`rng_state` recorded.

    Args:
        rng: the generator to set (its bit generator must be of the recorded kind).
        state: what :func:`rng_state` returned.
    """
    rng.bit_generator.state = json.loads(str(state))


def nested(prefix: str, state: Mapping[str, NDArray[Any]]) -> dict[str, NDArray[Any]]:
    """A component's state inside a checkpoint: its keys under ``prefix``.

    Args:
        prefix: the component's namespace, e.g. ``"learner."``.
        state: the component's state.

    Returns:
        The same arrays under prefixed keys.
    """
    return {f"{prefix}{k}": v for k, v in state.items()}


def part(state: Mapping[str, NDArray[Any]], prefix: str) -> dict[str, NDArray[Any]]:
    """The inverse of :func:`nested`: the entries of ``state`` under ``prefix``, without it.

    Args:
        state: a checkpoint (all components).
        prefix: the component's namespace.

    Returns:
        The component's state.
    """
    return {k[len(prefix) :]: v for k, v in state.items() if k.startswith(prefix)}


def restore(array: NDArray[Any], value: ArrayLike, name: str) -> None:
    """Write a recorded value into a component's own array, in place (its kernels hold the array).

    Args:
        array: the component's array.
        value: the recorded value, of the array's shape.
        name: the state entry, for the message.

    Raises:
        CorruptRun: the value has another shape or cannot be read as the array's type.
    """
    try:
        v = np.asarray(value, dtype=array.dtype)
    except (TypeError, ValueError) as exc:
        raise CorruptRun(f"state entry {name!r} cannot be read: {exc}") from None
    if v.shape != array.shape:
        raise CorruptRun(f"state entry {name!r} has shape {v.shape}, expected {array.shape}")
    array[...] = v
