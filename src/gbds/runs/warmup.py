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

from gbds.exploration.kernel_explorer import KernelExplorer
from gbds.exploration.registry import DEFAULT_EXPLORER, EXPLORERS
from gbds.runs._compiled import _bound_in_file
from gbds.runs.config import RunConfig
from gbds.runs.run import explore

__all__ = ["COLD_SECONDS", "WARMUP_SAMPLES", "compiled_before", "warm_up"]

#: About how long a first run's compilation takes on 2 quiet cores [s] (docs/performance.md, "Cold
#: start": 59 s in all before the warm-up's change, which saved 1-2%; several times that under load).
COLD_SECONDS = 55
#: The samples of a warm-up's run per explorer: enough for every kernel a run calls to run once.
WARMUP_SAMPLES = 200


def compiled_before(method: str = DEFAULT_EXPLORER) -> bool:
    """Whether numba's cache holds the block kernel of an explorer, which a first run compiles last and
    longest: False means that a run of this explorer starts with its compilation.

    Args:
        method: the explorer's name (``--method``).

    Returns:
        True when the cache has the block kernel for the current sources (or the explorer runs in Python,
        with nothing of its own to compile); False when it has not, or cannot be read.
    """
    explorer = EXPLORERS[method]
    if not (isinstance(explorer, type) and issubclass(explorer, KernelExplorer)):
        return True
    bound = _bound_in_file(*explorer.kernels)  # the binding in today's cache folder, not this process's
    try:  # numba's own index: absent, or stale once a source it stamps changed
        return bound is not None and bool(bound._cache._cache_file._load_index())
    except (AttributeError, OSError):  # a numba without that index
        return False


def warm_up(methods: Sequence[str] = (DEFAULT_EXPLORER,), robot: str = "coman") -> dict[str, float]:
    """Compile (or load) every kernel a run of each explorer calls, with a short run in memory each.

    The block kernel does not depend on the robot: one warm-up serves every robot's runs of that explorer
    with a position task space (a pose task space adds its own FK kernels of the evaluation).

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
