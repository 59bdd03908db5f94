"""The first run on a machine compiles the exploration kernels (numba, cached on disk): whether that is
still to come, about how long it takes, and a warm-up that does it ahead of time (``gbds warmup``).

A run made of built-in parts spends its first seconds compiling: its learner's kernels, the evaluation's,
and one block kernel per explorer (:mod:`gbds.runs._compiled`), the largest by far. numba keeps them in
its cache (``NUMBA_CACHE_DIR``, else ``__pycache__`` beside the sources) and the block's binding module in
gbds's (``GBDS_CACHE_DIR``); once there, a run loads them in about a second.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numba

from gbds.exploration.kernel_explorer import KernelExplorer
from gbds.exploration.registry import DEFAULT_EXPLORER, EXPLORERS
from gbds.learning.compiled import pad_of
from gbds.robot.collision_backends import COLLISION_BACKENDS
from gbds.robot.task_spaces import task_space
from gbds.runs._block import no_collisions
from gbds.runs._compiled import _bound_in_file
from gbds.runs.config import RunConfig
from gbds.runs.run import explore

__all__ = [
    "AHEAD_SECONDS",
    "COLD_SECONDS",
    "COLLISION_SECONDS",
    "WARMUP_SAMPLES",
    "compiled_before",
    "compiled_for",
    "compiles_collisions",
    "first_run_seconds",
    "warm_up",
]

#: About how long a first run's compilation takes on 2 quiet cores [s] (docs/performance.md, "Cold
#: start": a cold ``gbds explore coman`` used 25-30 s of CPU in session 12, single-threaded, so about that
#: long alone on a quiet machine; several times that under load).
COLD_SECONDS = 30
#: The same with the block compiled in a second process on a free core (:mod:`gbds.runs.ahead`) [s]
#: (docs/performance.md, "Cold start", session 14: about 19-19.5 s by the CPU times of both processes).
AHEAD_SECONDS = 20
#: What the geometric collision backend's kernels add to a first run with collision checks [s]
#: (docs/performance.md, "Cold start", session 17: a cold ``gbds explore coman --collisions self``
#: compiled for 98 s in all, the advancement's kernels about 65 s of it and the block bound to its cut
#: 11.5 s; the block's child process does not serve such a run).
COLLISION_SECONDS = 70
#: The samples of a warm-up's run per explorer: enough for every kernel a run calls to run once.
WARMUP_SAMPLES = 200
#: The position of the learner's arrays (``LlmArrays``, the pad last) among the bound block's arguments.
_LEARNER_ARGUMENT = 5


def first_run_seconds(collisions: bool, ahead: bool = False) -> int:
    """About how long a first run compiles [s] (:data:`COLD_SECONDS`, :data:`AHEAD_SECONDS`,
    :data:`COLLISION_SECONDS`).

    Args:
        collisions: its block is bound to a backend's collision kernel (:func:`compiles_collisions`).
        ahead: its block is compiled in a second process.

    Returns:
        The seconds.
    """
    return (AHEAD_SECONDS if ahead else COLD_SECONDS) + (COLLISION_SECONDS if collisions else 0)


def compiled_before(method: str = DEFAULT_EXPLORER, n_task: int = 3, collide: Any = no_collisions) -> bool:
    """Whether numba's cache holds the block kernel of an explorer for a task dimension and a collision
    kernel, which a first run compiles last and longest: False means that a run of this explorer starts
    with its compilation.

    The block is compiled once per pad width of the map (:func:`~gbds.learning._llm_grid.pad_of`: 3 axes
    for a position, 6 for a task space with orientation), so the cache may hold one and not the other.

    Args:
        method: the explorer's name (``--method``).
        n_task: the task dimension k of the run's task space.
        collide: the collision kernel the block is bound to (a backend's ``cut_kernel``; without checks
            :func:`~gbds.runs._block.no_collisions`).

    Returns:
        True when the cache has the block kernel for the current sources and this k's pad (or the explorer
        runs in Python, with nothing of its own to compile); False when it has not, or cannot be read.
    """
    explorer = EXPLORERS[method]
    if not (isinstance(explorer, type) and issubclass(explorer, KernelExplorer)):
        return True
    bound = _bound_in_file(*explorer.kernels, collide)  # the binding in today's cache folder
    pad = numba.typeof(pad_of(n_task))
    try:  # numba's own index, by signature: absent, or stale once a source it stamps changed
        index = bound._cache._cache_file._load_index() if bound is not None else {}
        return any(key[0][_LEARNER_ARGUMENT][-1] == pad for key in index)
    except (AttributeError, OSError, IndexError, TypeError):  # a numba with another index
        return False


def _collide_of(config: RunConfig) -> Any:
    """The collision kernel a run's block is bound to, or None for a backend that ships none (its runs take
    the generic loop: no block)."""
    section = config.collisions
    if section["mode"] == "none":
        return no_collisions
    return getattr(COLLISION_BACKENDS[section["backend"]], "cut_kernel", None)


def compiles_collisions(config: RunConfig) -> bool:
    """Whether a run of ``config`` binds its block to a backend's collision kernel (the geometric one's),
    whose kernels a first run also compiles (:data:`COLLISION_SECONDS`).

    Args:
        config: the run's config.

    Returns:
        True for collision checks by a backend with a ``cut_kernel``.
    """
    collide = _collide_of(config)
    return collide is not None and collide is not no_collisions


def compiled_for(config: RunConfig) -> bool:
    """:func:`compiled_before` for a run of ``config``: its explorer, its task space's dimension and its
    collision backend's kernel.

    Args:
        config: the run's config.

    Returns:
        Whether a run of it starts without compiling its block (True for a backend without kernels: its
        run compiles no block).
    """
    collide = _collide_of(config)
    if collide is None:
        return True
    k = task_space(str(config.robot.get("task_axes", "xyz"))).k
    return compiled_before(config.explorer["method"], k, collide)


def warm_up(
    methods: Sequence[str] = (DEFAULT_EXPLORER,), robot: str = "coman", collisions: str = "none"
) -> dict[str, float]:
    """Compile (or load) every kernel a run of each explorer calls, with a short run in memory each.

    The block kernel does not depend on the robot: one warm-up serves every robot's runs of that explorer
    with a position task space (a task space with orientation compiles its own block, for the map's 6-axis
    rows and the end-effector's rotation, and its own FK kernels of the evaluation).

    Args:
        methods: the explorers' names.
        robot: the robot of the short runs.
        collisions: their collision checks: "self" also compiles the default backend's kernels and the
            block bound to them (they serve "all" too).

    Returns:
        The seconds each took [s], by name.
    """
    seconds = {}
    for method in methods:
        started = time.perf_counter()
        explore(
            RunConfig(robot={"spec": robot}, method=method, samples=WARMUP_SAMPLES, collisions=collisions)
        )
        seconds[method] = time.perf_counter() - started
    return seconds
