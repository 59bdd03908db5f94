"""The compiled path of the exploration loop: the Python side of :mod:`gbds.runs._block`'s kernels.

A loop made of built-in parts (the local linear map, the exploratory noise, Direction Sampling, active
Direction Sampling or Goal Babbling, on a robot whose exact chain reproduces Pinocchio's FK,
:mod:`gbds.robot.exact_chain`) runs its samples in kernel calls of many samples each, returning to Python
only where the generic loop would call something outside (the observer, the end of a block). Before each
call the parts' state is handed to the kernel as arrays, after it written back, so that checkpoints,
evaluations and a resumed run see exactly what the generic loop would have left.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray
from gbds.exceptions import InvalidInput
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.compiled import (
    built_in,
    ds_arrays,
    gb_arrays,
    grow_frontier,
    set_ds_arrays,
    set_gb_arrays,
)
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import Explorer
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.learning.compiled import (
    llm_arrays,
    llm_reserve,
    noise_arrays,
    raise_update_error,
    set_llm_counts,
    set_noise_arrays,
)
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import unit_scale
from gbds.robot.collision import CollisionChecker
from gbds.robot.model import Robot
from gbds.runs._block import DONE, NEED_ROOM, OUT_OF_RANGE, Buffers, ds_block, gb_block
from gbds.runs.config import RunConfig

__all__ = ["SAMPLES_PER_CALL", "CompiledPath", "Loop"]

#: Samples per kernel call at most: the learner's arrays are grown for this many insertions before a call
#: (a whole block's worth would inflate the grid's hash table, and its probes would miss the cache).
SAMPLES_PER_CALL = 4096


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
        robot = loop.robot
        self.loop = loop
        chain = robot.exact_chain
        assert chain is not None
        scale = unit_scale([j.type for j in robot.joints], loop.config.prismatic_scale)
        task = robot.task_space.kernel_arguments
        self.oracle = (chain, robot.tip_rotation, task, scale, np.array([loop.config.eff_max]))

    @staticmethod
    def fits(loop: Loop) -> bool:
        """Whether a loop's parts are all built in, so that the kernels reproduce the generic loop.

        Args:
            loop: the loop.

        Returns:
            True for the local linear map, the exploratory noise, a built-in explorer (its class exactly)
            and a robot with an exact chain, without collision checks (they call coal per sample).
        """
        return (
            loop.checker is None
            and type(loop.learner) is LocalLinearMap
            and type(loop.noise) is ExplorationNoise
            and built_in(loop.explorer)
            and loop.robot.exact_chain is not None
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
        s = (
            np.array([loop.robot.home, loop.q_prev, loop.q_from], dtype=np.float64),
            np.array([loop.x_prev, loop.x_star_prev], dtype=np.float64),
        )
        learner, noise, explorer = loop.learner, loop.noise, loop.explorer
        assert isinstance(learner, LocalLinearMap)
        while True:
            stop = min(i1, i0 + SAMPLES_PER_CALL)
            llm_reserve(learner, stop - i0)
            m, P, cells = llm_arrays(learner)
            e = noise_arrays(noise)
            if isinstance(explorer, GoalBabbling):
                g = gb_arrays(explorer)
                i, P, cells, normals, status = gb_block(
                    i0, stop, b, s, self.oracle, m, P, cells, e, noise.rng, g, explorer.rng
                )
                set_gb_arrays(explorer, g)
            else:
                assert isinstance(explorer, DirectionSampling)
                d = ds_arrays(explorer)
                i, P, cells, normals, status = ds_block(
                    i0, stop, b, s, self.oracle, m, P, cells, e, noise.rng, d, explorer.rng
                )
                set_ds_arrays(explorer, d)
            set_llm_counts(learner, P, cells)
            set_noise_arrays(noise, normals, int(e[5][0]))
            loop.t += i - i0
            loop.q_prev, loop.q_from = s[0][1].copy(), s[0][2].copy()
            loop.x_prev, loop.x_star_prev = s[1][0].copy(), s[1][1].copy()
            i0 = i
            if status == NEED_ROOM and isinstance(explorer, ActiveDirectionSampling):
                grow_frontier(explorer)
                continue
            if status == OUT_OF_RANGE and isinstance(explorer, ActiveDirectionSampling):
                x = buf["x"][i - 1]
                cell = explorer.frontier.cell
                raise InvalidInput(f"x {x} is not finite or lies outside the cell key range at cell {cell} m")
            if status != DONE:
                raise_update_error(learner, status, buf["x"][i], buf["q"][i], float(buf["weight"][i]))
            if i == i1:
                return
