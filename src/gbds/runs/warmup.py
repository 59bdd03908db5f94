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

import numba

from gbds.exploration.kernel_explorer import KernelExplorer
from gbds.exploration.registry import DEFAULT_EXPLORER, EXPLORERS
from gbds.learning.compiled import pad_of
from gbds.robot.task_spaces import task_space
from gbds.runs._compiled import _bound_in_file
from gbds.runs.config import RunConfig
from gbds.runs.run import explore

__all__ = ["AHEAD_SECONDS", "COLD_SECONDS", "WARMUP_SAMPLES", "compiled_before", "compiled_for", "warm_up"]

#: About how long a first run's compilation takes on 2 quiet cores [s] (docs/performance.md, "Cold
#: start": a cold ``gbds explore coman`` used 25-30 s of CPU in session 12, single-threaded, so about that
#: long alone on a quiet machine; several times that under load).
COLD_SECONDS = 30
#: The same with the block compiled in a second process on a free core (:mod:`gbds.runs.ahead`) [s]
#: (docs/performance.md, "Cold start", session 14: about 19-19.5 s by the CPU times of both processes).
AHEAD_SECONDS = 20
#: The samples of a warm-up's run per explorer: enough for every kernel a run calls to run once.
WARMUP_SAMPLES = 200
#: The position of the learner's arrays (``LlmArrays``, the pad last) among the bound block's arguments.
_LEARNER_ARGUMENT = 5


def compiled_before(method: str = DEFAULT_EXPLORER, n_task: int = 3) -> bool:
    """Whether numba's cache holds the block kernel of an explorer for a task dimension, which a first run
    compiles last and longest: False means that a run of this explorer starts with its compilation.

    The block is compiled once per pad width of the map (:func:`~gbds.learning._llm_grid.pad_of`: 3 axes
    for a position, 6 for a task space with orientation), so the cache may hold one and not the other.

    Args:
        method: the explorer's name (``--method``).
        n_task: the task dimension k of the run's task space.

    Returns:
        True when the cache has the block kernel for the current sources and this k's pad (or the explorer
        runs in Python, with nothing of its own to compile); False when it has not, or cannot be read.
    """
    explorer = EXPLORERS[method]
    if not (isinstance(explorer, type) and issubclass(explorer, KernelExplorer)):
        return True
    bound = _bound_in_file(*explorer.kernels)  # the binding in today's cache folder, not this process's
    pad = numba.typeof(pad_of(n_task))
    try:  # numba's own index, by signature: absent, or stale once a source it stamps changed
        index = bound._cache._cache_file._load_index() if bound is not None else {}
        return any(key[0][_LEARNER_ARGUMENT][-1] == pad for key in index)
    except (AttributeError, OSError, IndexError, TypeError):  # a numba with another index
        return False


def compiled_for(config: RunConfig) -> bool:
    """:func:`compiled_before` for a run of ``config``: its explorer and its task space's dimension.

    Args:
        config: the run's config.

    Returns:
        Whether a run of it starts without compiling its block.
    """
    return compiled_before(config.explorer["method"], task_space(str(config.robot.get("task_axes", "xyz"))).k)


def warm_up(methods: Sequence[str] = (DEFAULT_EXPLORER,), robot: str = "coman") -> dict[str, float]:
    """Compile (or load) every kernel a run of each explorer calls, with a short run in memory each.

    The block kernel does not depend on the robot: one warm-up serves every robot's runs of that explorer
    with a position task space (a task space with orientation compiles its own block, for the map's 6-axis
    rows and the end-effector's rotation, and its own FK kernels of the evaluation).

    Args:
        methods: the explorers' names.
        robot: the robot of the short runs.

    Returns:
        The seconds each took [s], by name.
    """
    seconds = {}
    for method in methods:
        started = time.perf_counter()
        explore(RunConfig(robot={"spec": robot}, method=method, samples=WARMUP_SAMPLES))
        seconds[method] = time.perf_counter() - started
    return seconds
