"""A first run's block kernel compiled ahead, in a second process, while the run loads its robot and
builds its map (docs/performance.md, "Cold start").

The block bound to an explorer's kernels (:mod:`gbds.runs._compiled`) is the longest compilation of a first
run, and numba compiles on one core. A child process (``python -m gbds.runs.ahead``, given the run's config)
types the block from arguments of its own and compiles it into numba's shared cache, while the run, on the
other core, loads the robot (its exact chain's probe), builds the map and compiles its evaluation's kernels.
The child's arguments are built without any kernel: the robot's exact chain taken unprobed
(:func:`~gbds.robot.exact_chain.unprobed_chain`), the map's arrays empty, with the types of a built map's
(no grid built), the evaluation's target sets left out; so the child compiles the block and what only the
block calls, the run what it calls before, and neither compiles the other's kernels.

The run waits for the child before its first block (:func:`~gbds.runs._compiled.expect_ahead`), then loads
the block from the cache. Whatever becomes of the child (it failed, timed out, or compiled the block for
other argument types), the run binds the block as it would without it and compiles it where the cache has
not got the run's signature: numba files its cache by signature, so a child's mistake costs its CPU time,
never a wrong kernel. The child writes nothing but numba's cache and the block's binding module (the same
file the run writes, :func:`~gbds.runs._compiled.block_for`), and never outlives the run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from gbds.exceptions import InvalidInput, UnsupportedRobot
from gbds.exploration.kernel_explorer import ExplorerKernels, KernelExplorer
from gbds.exploration.registry import EXPLORERS
from gbds.learning.compiled import pad_of
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.robot.exact_chain import unprobed_chain
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec
from gbds.runs._compiled import block_for, expect_ahead, loop_arrays, oracle_of
from gbds.runs.config import RunConfig, build_explorer, build_noise
from gbds.runs.sections import LEARNER
from gbds.runs.warmup import compiled_for

__all__ = [
    "AHEAD",
    "AHEAD_MODES",
    "AHEAD_TIMEOUT",
    "BlockAhead",
    "block_arguments",
    "core_free",
    "start_ahead",
]

#: When ``gbds explore`` compiles a first run's block in a second process (``--compile-ahead``): ``auto``
#: when the cache has not got the block and a core is free (:func:`core_free`), ``on`` always (a child that
#: finds the block in the cache loads it and ends: for benchmarks and tests), ``off`` never. Only a run
#: whose block the child compiles starts one: an explorer with kernels, the local linear map, no
#: collision checks.
AHEAD_MODES = ("auto", "on", "off")
#: The default of ``--compile-ahead`` and of :func:`start_ahead`.
AHEAD = "auto"
#: The longest a run waits for the child at its first block [s]; then it stops the child and compiles.
AHEAD_TIMEOUT = 300.0


def core_free() -> bool:
    """Whether a core is free for the child besides the run's own: on Linux, the processes runnable now
    (``/proc/loadavg``'s fourth field, the run itself among them) at most the cores less one; elsewhere the
    load average of the last minute at most the cores less one. On two cores shared with other work the
    child loses: it pays its own imports and, with more processes than cores, both processes' compilations
    stretch (docs/performance.md). Linux takes the processes runnable now, not the load average, because a
    minute's average still counts the install that a first run follows (the README's first command).

    Returns:
        True when a core is free by that count.
    """
    cores = os.cpu_count() or 1
    try:
        runnable = int(Path("/proc/loadavg").read_text().split()[3].split("/")[0])
    except (OSError, IndexError, ValueError):
        return os.getloadavg()[0] <= cores - 1
    return runnable <= cores - 1


def _block_kernels(config: RunConfig) -> ExplorerKernels | None:
    """The explorer's kernels of a run of ``config`` whose block the child compiles (an explorer with
    kernels, the local linear map, no collision checks: the child compiles no checker's block), else None."""
    explorer = EXPLORERS[config.explorer["method"]]
    if (
        isinstance(explorer, type)
        and issubclass(explorer, KernelExplorer)
        and LEARNER.registry[config.learner[LEARNER.key]] is LocalLinearMap
        and config.collisions["mode"] == "none"
    ):
        return explorer.kernels
    return None


class BlockAhead:
    """The child process compiling a run's block; the run's first block waits for it (:meth:`wait`).

    Args:
        process: the child.
        timeout: the longest :meth:`wait` waits [s].
    """

    def __init__(
        self, process: subprocess.Popen[bytes], kernels: ExplorerKernels, timeout: float = AHEAD_TIMEOUT
    ) -> None:
        self.process = process
        self.kernels = kernels
        self.timeout = timeout
        #: Called with what the run waits for, when it starts waiting (the progress bar's note).
        self.on_wait: Callable[[str], None] | None = None
        #: The seconds the run waited, once it has.
        self.waited: float | None = None

    def wait(self) -> bool:
        """Wait for the child to end (at most :attr:`timeout`; then it is stopped).

        Returns:
            Whether it compiled the block (exit code 0).
        """
        started = time.perf_counter()
        if self.process.poll() is None and self.on_wait is not None:
            self.on_wait("waiting for the block's compilation in a second process")
        try:
            code = self.process.wait(self.timeout)
        except subprocess.TimeoutExpired:
            self.stop()
            code = -1
        self.waited = time.perf_counter() - started
        if code != 0 and self.on_wait is not None:
            self.on_wait("compiling (the second process did not compile the block)")
        return code == 0

    def stop(self) -> None:
        """Stop the child if it still runs, and reap it; a run no longer waits for it."""
        expect_ahead(self.kernels, None)
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()

    def __enter__(self) -> BlockAhead:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.stop()


def _die_with_parent() -> None:
    """In the child, before it runs: killed when the run's process ends, however it ends (Linux)."""
    try:
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # another system: the run's own stop() is all there is
        pass


def start_ahead(config: RunConfig, mode: str = AHEAD, trust_xacro: bool = False) -> BlockAhead | None:
    """Start the child compiling the block of a run of ``config``, if ``mode`` says so (see
    :data:`AHEAD_MODES`), and have the run's first block wait for it.

    Use the result as a context manager around the run: the child is stopped when the run ends or fails.

    Args:
        config: the run's config.
        mode: ``auto``, ``on`` or ``off``.
        trust_xacro: whether the robot's xacro may be expanded (as the run's load takes it).

    Returns:
        The child, or None when none was started (off, the run compiles no block the child compiles, or
        ``auto`` and the cache has the block or no core is free).
    """
    if mode not in AHEAD_MODES:
        raise InvalidInput(f"compile ahead: {mode!r} is none of {', '.join(AHEAD_MODES)}")
    kernels = _block_kernels(config)
    if mode == "off" or kernels is None or (mode == "auto" and (compiled_for(config) or not core_free())):
        return None
    process = subprocess.Popen(
        [sys.executable, "-m", "gbds.runs.ahead"],
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        preexec_fn=_die_with_parent if sys.platform == "linux" else None,
    )
    assert process.stdin is not None
    try:
        process.stdin.write(json.dumps({"config": config.to_json(), "trust_xacro": trust_xacro}).encode())
        process.stdin.close()
    except OSError:  # the child ended already: the run compiles the block itself
        pass
    ahead = BlockAhead(process, kernels)
    expect_ahead(ahead.kernels, ahead.wait)
    return ahead


def block_arguments(config: RunConfig, robot: Robot) -> tuple[Any, ...]:
    """The arguments of a run's first block call as the child builds them, typed as the run's: the exact
    chain unprobed, the map empty without its grid built, the explorer started, no collision arrays.

    Args:
        config: the run's config.
        robot: its robot, loaded (its exact chain not probed).

    Returns:
        ``(i0, i1, b, s, o, m, P, cells, e, noise_rng, arrays, rng, c)`` (:func:`block_for`'s), no rows.

    Raises:
        UnsupportedRobot: the robot has no exact chain (the run would not compile the block).
    """
    chain = unprobed_chain(robot.model, robot.frame_id)
    if chain is None:
        raise UnsupportedRobot("the robot has no exact chain: a run of it compiles no block")
    n, k, home, x_home = robot.n_joints, robot.n_task, robot.home, robot.home_position
    seeds = np.random.SeedSequence(config.seed).spawn(2)
    explorer = build_explorer(config, robot)
    explorer.start(x_home.copy(), np.random.default_rng(seeds[0]))
    assert isinstance(explorer, KernelExplorer)
    noise = build_noise(config, robot, np.random.default_rng(seeds[1]))
    b = (np.zeros((0, n)), np.zeros((0, k)), np.zeros((0, k)), np.zeros(0), np.zeros(0, dtype=np.uint8))
    s = loop_arrays(home, home, home, x_home, x_home)
    # the map's arrays (C, F, links, slots, kd_order, kd_rows, table): their types are dtype and dimensions
    rows, ints = np.zeros((0, 0)), np.zeros((0, 0), dtype=np.int64)
    maps = (rows, rows, ints, rows, ints, rows, ints)
    m = (home.copy(), maps, np.zeros(3), np.array([k], dtype=np.int64), pad_of(k))
    e = noise.kernel_arrays()
    arrays, c = explorer.arrays, np.zeros(0)
    return 0, 0, b, s, oracle_of(robot, chain, config), m, 0, 0, e, noise.rng, arrays, explorer.rng, c


def compile_block(config: RunConfig, trust_xacro: bool = False) -> None:
    """The child's work: compile (or find in numba's cache) the block of a run of ``config``.

    Args:
        config: the run's config.
        trust_xacro: as the run's robot load takes it.
    """
    robot = load_robot_spec(config.robot, trust_xacro=trust_xacro)
    arguments = block_arguments(config, robot)
    kernels = _block_kernels(config)
    assert kernels is not None  # start_ahead starts no child for another run
    bound = block_for(kernels)
    bound.compile(tuple(bound.typeof_pyval(a) for a in arguments))


def _main() -> int:
    """``python -m gbds.runs.ahead``: the config on stdin (``{"config": ..., "trust_xacro": ...}``)."""
    given = json.loads(sys.stdin.read())
    compile_block(RunConfig.from_json(given["config"]), bool(given["trust_xacro"]))
    return 0


if __name__ == "__main__":
    sys.exit(_main())
