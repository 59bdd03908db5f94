"""The compiled path of the exploration loop: the Python side of :mod:`gbds.runs._block`'s kernels.

A loop of the local linear map, the exploratory noise and an explorer that ships kernels
(:class:`~gbds.exploration.kernel_explorer.KernelExplorer`), on a robot whose exact chain reproduces
Pinocchio's FK (:mod:`gbds.robot.exact_chain`), runs its samples in kernel calls of many samples each,
returning to Python only where the generic loop would call something outside (the observer, the end of a
block, an explorer's arrays to grow). The explorer's kernels work on its own arrays, so checkpoints,
evaluations and a resumed run see exactly what the generic loop would have left.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numba
import numpy as np
from numpy.typing import NDArray

from gbds._io import cache_folder
from gbds._typing import FloatArray
from gbds.exploration.explorer import Explorer
from gbds.exploration.kernel_explorer import NEED_ROOM, ExplorerKernels, KernelExplorer
from gbds.learning.compiled import raise_update_error
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import unit_scale
from gbds.robot.collision import CollisionChecker, KernelChecker
from gbds.robot.exact_chain import ExactChain
from gbds.robot.model import Robot
from gbds.robot.task_kernels import exact_task
from gbds.runs._block import DONE, EXPLORER_ERROR, Buffers, LoopArrays, Oracle, block, no_collisions
from gbds.runs.config import RunConfig

__all__ = [
    "SAMPLES_PER_CALL",
    "CompiledPath",
    "Loop",
    "block_for",
    "expect_ahead",
    "loop_arrays",
    "oracle_of",
]

#: Samples per kernel call at most: the learner's arrays are grown for this many insertions before a call
#: (a whole block's worth would inflate the grid's hash table, and its probes would miss the cache).
SAMPLES_PER_CALL = 4096


#: The module that binds the block kernel to one explorer's kernels: a file of its own, so that numba
#: caches the bound kernel (its cache is filed by source file) under plain argument types.
_BINDING = '''"""The compiled loop's block for {propose}, {observe} and {collide} (written by gbds)."""
# sources: {sources}

from gbds._numba import entry
from gbds.runs._block import block
from {propose_module} import {propose_name} as propose
from {observe_module} import {observe_name} as observe
from {collide_module} import {collide_name} as collide


@entry
def bound(i0, i1, b, s, o, m, P, cells, e, noise_rng, a, rng, c):
    return block(i0, i1, b, s, o, m, P, cells, e, noise_rng, propose, observe, a, rng, collide, c)
'''
_bound: dict[tuple[Any, Any, Any], Any] = {}
_ahead: dict[tuple[Any, Any, Any], Callable[[], object]] = {}


def _importable(kernel: Any) -> tuple[str, str] | None:
    """The module and name that import a kernel, or None (a kernel of ``__main__`` or a closure)."""
    module, name = kernel.py_func.__module__, kernel.py_func.__qualname__
    if module == "__main__" or "." in name or getattr(sys.modules.get(module), name, None) is not kernel:
        return None
    return module, name


def _sources(modules: tuple[str, ...]) -> str:
    """A digest of the sources a bound kernel is compiled from: every file of gbds and the kernels'
    modules, by size and modification time. numba checks only the stamp of the bound kernel's own file,
    so a binding made from other sources must be a file of another name."""
    files = sorted(Path(__file__).parents[1].rglob("*.py"))  # the gbds package
    files += [Path(f) for m in modules if (f := getattr(sys.modules[m], "__file__", None))]
    h = hashlib.sha256()
    for f in files:
        st = f.stat()
        h.update(f"{f}|{st.st_size}|{st.st_mtime_ns}\n".encode())
    return h.hexdigest()[:16]


def _bound_uncached(propose: Any, observe: Any, collide: Any) -> Any:
    def bound(i0, i1, b, s, o, m, P, cells, e, noise_rng, a, rng, c):  # type: ignore[no-untyped-def]
        return block(i0, i1, b, s, o, m, P, cells, e, noise_rng, propose, observe, a, rng, collide, c)

    return numba.njit(nogil=True)(bound)


def block_for(kernels: ExplorerKernels, collide: Any = no_collisions) -> Any:
    """The block kernel bound to an explorer's kernels and a collision kernel, compiled once and cached by
    numba across processes.

    The binding is a small module written to gbds's kernel cache (``cache_folder("kernels")``), named by
    its text, that imports the two kernels by name; kernels that cannot be imported by name (a script's
    own, a closure), or a cache folder that cannot be written, bind in memory instead, compiled anew in
    each process.

    Args:
        kernels: the explorer's kernels.
        collide: the collision kernel (:func:`~gbds.runs._block.no_collisions` without checks).

    Returns:
        ``bound(i0, i1, b, s, o, m, P, cells, e, noise_rng, arrays, rng, c)``, as
        :func:`~gbds.runs._block.block` without the kernels.
    """
    key = (kernels.propose, kernels.observe, collide)
    wait = _ahead.pop(key, None)
    if wait is not None:  # another process compiles it into numba's cache: loaded from there after
        wait()
    if key not in _bound:
        _bound[key] = _bound_in_file(*key) or _bound_uncached(*key)
    return _bound[key]


def expect_ahead(
    kernels: ExplorerKernels, wait: Callable[[], object] | None, collide: Any = no_collisions
) -> None:
    """Have :func:`block_for` call ``wait`` before it next binds these kernels (a run's first block):
    another process compiles that block into numba's cache (:mod:`gbds.runs.ahead`); whatever ``wait``
    finds, the block is then bound and, where the cache has not got its signature, compiled here.

    Args:
        kernels: the explorer's kernels.
        wait: returns when the other process has ended (or is given up on); None: wait for none.
        collide: the collision kernel.
    """
    key = (kernels.propose, kernels.observe, collide)
    if wait is None:
        _ahead.pop(key, None)
    else:
        _ahead[key] = wait


def loop_arrays(
    home: FloatArray, q_prev: FloatArray, q_from: FloatArray, x_prev: FloatArray, x_star_prev: FloatArray
) -> LoopArrays:
    """The loop's state as the block takes it (:data:`~gbds.runs._block.LoopArrays`).

    Args:
        home: q_home (n,) [m, rad].
        q_prev: the last executed posture (n,) [m, rad].
        q_from: the last reach's posture, where a return home starts (n,) [m, rad].
        x_prev: the last position reached (k,) [m].
        x_star_prev: the last target (k,) [m].

    Returns:
        The rows (q_home, q_prev, q_from) and (x_prev, x_star_prev), new arrays.
    """
    return np.array([home, q_prev, q_from], dtype=np.float64), np.array(
        [x_prev, x_star_prev], dtype=np.float64
    )


def oracle_of(robot: Robot, chain: ExactChain, config: RunConfig) -> Oracle:
    """The block's robot and weight constants (:data:`~gbds.runs._block.Oracle`).

    Args:
        robot: the robot.
        chain: its exact chain.
        config: the run's config (the prismatic joints' scale and eff_max).

    Returns:
        (the chain, the tip's rotation, the task, the weight's unit scale, [eff_max]).
    """
    scale = unit_scale([j.type for j in robot.joints], config.prismatic_scale)
    task = exact_task(robot.task_space.kernel_arguments)
    return chain, robot.tip_rotation, task, scale, np.array([config.eff_max])


def _bound_in_file(propose: Any, observe: Any, collide: Any = no_collisions) -> Any:
    """:func:`block_for`'s cached binding, or None where the kernels or the cache folder do not allow one."""
    names = _importable(propose), _importable(observe), _importable(collide)
    if names[0] is None or names[1] is None or names[2] is None:
        return None
    (pm, pn), (om, on), (cm, cn) = names[0], names[1], names[2]
    text = _BINDING.format(
        propose=f"{pm}.{pn}",
        observe=f"{om}.{on}",
        collide=f"{cm}.{cn}",
        sources=_sources((pm, om, cm)),
        propose_module=pm,
        propose_name=pn,
        observe_module=om,
        observe_name=on,
        collide_module=cm,
        collide_name=cn,
    )
    name = "gbds_block_" + hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = cache_folder("kernels")
    path = folder / f"{name}.py"
    try:
        if not (path.is_file() and path.read_text() == text):
            folder.mkdir(parents=True, exist_ok=True)
            tmp = folder / f"{name}.{os.getpid()}.tmp"  # one writer's own: processes may bind at once
            tmp.write_text(text)
            tmp.replace(path)
    except OSError:  # no writable cache folder: bound in memory, compiled anew in each process
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba's cache finds the function's module by name
    spec.loader.exec_module(module)
    return module.bound


class Loop(Protocol):
    """What the compiled path reads and advances of :class:`gbds.runs.loop.Loop`."""

    config: RunConfig
    robot: Robot
    explorer: Explorer
    learner: InverseModel
    noise: ExplorationNoise
    t: int
    q_prev: FloatArray
    q_from: FloatArray
    x_prev: FloatArray
    x_star_prev: FloatArray
    checker: CollisionChecker | None


class CompiledPath:
    """Runs a loop's samples in kernels, if the loop is made of built-in parts.

    Args:
        loop: the loop (its parts are read anew at each call: a resumed loop replaces its learner).
    """

    def __init__(self, loop: Loop) -> None:
        self.loop = loop
        chain = loop.robot.exact_chain
        assert chain is not None
        self.oracle = oracle_of(loop.robot, chain, loop.config)
        checks = loop.checker.kernels if isinstance(loop.checker, KernelChecker) else None
        self.collide: Any = no_collisions if checks is None else checks.cut
        self.collisions: Any = np.zeros(0) if checks is None else checks.arrays

    @staticmethod
    def unfit(loop: Loop) -> str | None:
        """Why a loop's parts cannot run in the kernels, if they cannot.

        Args:
            loop: the loop.

        Returns:
            None for the local linear map, the exploratory noise, an explorer whose algorithm is its
            kernels (a :class:`~gbds.exploration.kernel_explorer.KernelExplorer` that overrides neither
            ``propose`` nor ``observe``), a robot with an exact chain, and no collision checks or a backend
            that ships its kernels (a :class:`~gbds.robot.collision.KernelChecker`); else which part keeps
            the loop generic, and why, in a few words.
        """
        explorer = type(loop.explorer)
        if loop.checker is not None and not isinstance(loop.checker, KernelChecker):
            return f"the collision backend {type(loop.checker).__name__} ships no kernels"
        if not isinstance(loop.explorer, KernelExplorer):
            return f"the explorer {explorer.__name__} ships no kernels"
        if explorer.propose is not KernelExplorer.propose or explorer.observe is not KernelExplorer.observe:
            return f"the explorer {explorer.__name__} overrides propose or observe in Python"
        if type(loop.learner) is not LocalLinearMap:
            return f"the learner {type(loop.learner).__name__} ships no kernels"
        if type(loop.noise) is not ExplorationNoise:
            return f"the noise {type(loop.noise).__name__} ships no kernels"
        if loop.robot.exact_chain is None:
            return "the robot's FK has no exact compiled chain (a joint Pinocchio parametrises otherwise)"
        return None

    def arguments(self, b: Buffers, s: LoopArrays, i0: int, i1: int) -> tuple[Any, ...]:
        """The bound block's arguments (:func:`block_for`) for rows i0 .. i1 - 1, the learner's room made.

        Args:
            b: the block's sample buffers.
            s: the loop's state (:func:`loop_arrays`).
            i0: the first row.
            i1: the row to stop at.

        Returns:
            ``(i0, i1, b, s, o, m, P, cells, e, noise_rng, arrays, rng, c)``.
        """
        loop = self.loop
        learner, noise, explorer = loop.learner, loop.noise, loop.explorer
        assert isinstance(learner, LocalLinearMap) and isinstance(explorer, KernelExplorer)
        learner.reserve(i1 - i0)
        m, P, cells = learner.kernel_arrays()
        e = noise.kernel_arrays()
        return (
            i0,
            i1,
            b,
            s,
            self.oracle,
            m,
            P,
            cells,
            e,
            noise.rng,
            explorer.arrays,
            explorer.rng,
            self.collisions,
        )

    def run(self, buf: dict[str, NDArray[Any]], i0: int, i1: int) -> None:
        """Samples into rows i0 .. i1 - 1 of a block's buffers; the loop's state and ``t`` advance.

        Args:
            buf: the block's sample columns.
            i0: the first row.
            i1: the row to stop at (i0 for a call that only compiles the kernels).
        """
        loop = self.loop
        b: Buffers = (buf["q"], buf["x"], buf["x_star"], buf["weight"], buf["event"])
        s = loop_arrays(loop.robot.home, loop.q_prev, loop.q_from, loop.x_prev, loop.x_star_prev)
        learner, noise, explorer = loop.learner, loop.noise, loop.explorer
        assert isinstance(learner, LocalLinearMap) and isinstance(explorer, KernelExplorer)
        bound = block_for(explorer.kernels, self.collide)
        while True:
            arguments = self.arguments(b, s, i0, min(i1, i0 + SAMPLES_PER_CALL))
            e = arguments[8]
            i, P, cells, normals, status, code = bound(*arguments)
            learner.set_counts(P, cells)
            noise.set_draws(normals, int(e[5][0]))
            loop.t += i - i0
            loop.q_prev, loop.q_from = s[0][1].copy(), s[0][2].copy()
            loop.x_prev, loop.x_star_prev = s[1][0].copy(), s[1][1].copy()
            i0 = i
            if status == NEED_ROOM:
                explorer.make_room()
                continue
            if status == EXPLORER_ERROR:
                explorer.raise_for(code, buf["x"][i - 1])
            if status != DONE:
                raise_update_error(learner, code, buf["x"][i], buf["q"][i], float(buf["weight"][i]))
            if i == i1:
                return
