"""The compiled exploration loop's kernel: whole blocks of samples in one call.

One sample is the generic loop's (:meth:`gbds.runs.loop.Loop.run`), operation by operation: the
explorer's proposal (its own propose kernel, passed in), g(x*) and the noise or the return home, the
collision cut of the command (the checker's kernel, passed in: :func:`no_collisions` without checks), FK with
Pinocchio's operations (:mod:`gbds.robot.exact_chain`), the sample weight, the learner's update
(:mod:`gbds.learning.compiled`), the explorer's observation; the sample's row is written into the block's
buffers. One kernel serves every explorer that ships kernels: :mod:`gbds.runs._compiled` binds it to an
explorer's kernels in a cached kernel of its own (numba compiles it once per explorer). It stops early
only when the explorer's arrays must grow (Python grows them and calls again) or on an error the generic
loop would raise.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._numba import helper, higher_order
from gbds._typing import FloatArray
from gbds.exploration.explorer import EVENT_CUT
from gbds.exploration.kernel_explorer import NEED_ROOM
from gbds.learning.compiled import (
    INSERTED_NEW_CELL,
    LlmArrays,
    NoiseArrays,
    llm_buffers,
    llm_predict,
    llm_update,
    noise_perturb,
)
from gbds.learning.weights import sample_weight
from gbds.robot.exact_chain import ExactChain
from gbds.robot.task_kernels import ExactTask, exact_task_vector

#: A block's status: done; the explorer's arrays must grow first (its ``make_room``); the explorer refused
#: an observation; the learner refused an update (with the component's code beside it).
DONE, EXPLORER_ERROR, LEARNER_ERROR = 0, 1, 2

#: The loop's own state: rows q_home, q_prev, q_from (n,) and rows x_prev, x_star_prev (k,) [m].
LoopArrays = tuple[FloatArray, FloatArray]
#: The sample buffers q (N, n), x (N, k), x_star (N, k), weight (N,), event (N,).
Buffers = tuple[FloatArray, FloatArray, FloatArray, FloatArray, NDArray[np.uint8]]
#: (the exact chain, the end-effector frame's rotation in its joint's frame (3, 3), the task space as
#: :func:`~gbds.robot.task_kernels.exact_task_vector` takes it (``exact_task``), the weight's unit scale S
#: (n,), [eff_max]).
Oracle = tuple[ExactChain, FloatArray, ExactTask, FloatArray, FloatArray]


@helper
def no_collisions(c: Any, q_prev: FloatArray, q: FloatArray) -> bool:
    """The collision kernel of a loop without collision checks: every command is executed as it is.

    Args:
        c: unused (a collision kernel's arrays).
        q_prev: the last executed posture (n,) [m, rad].
        q: the command (n,) [m, rad], left as it is.

    Returns:
        False: never cut.
    """
    return False


@higher_order
def block(
    i0: int,
    i1: int,
    b: Buffers,
    s: LoopArrays,
    o: Oracle,
    m: LlmArrays,
    P: int,
    cells: int,
    e: NoiseArrays,
    noise_rng: np.random.Generator,
    propose: Any,
    observe: Any,
    a: Any,
    rng: np.random.Generator,
    collide: Any,
    c: Any,
) -> tuple[int, int, int, FloatArray, int, int]:
    """Samples i0 .. i1 - 1 of a block, the explorer's kernels (its ``kernels``) over its arrays.

    Args:
        i0: the first sample's row in the buffers.
        i1: the row to stop at.
        b: the block's sample buffers, rows i0 .. i1 - 1 written.
        s: the loop's state, updated.
        o: the robot and the weight's constants.
        m: the learner's arrays (room for i1 - i0 more prototypes and cells, see ``LocalLinearMap.reserve``).
        P: the learner's prototypes.
        cells: its grid cells.
        e: the noise's arrays, updated.
        noise_rng: the noise's generator.
        propose: the explorer's propose kernel.
        observe: the explorer's observe kernel.
        a: the explorer's arrays, updated.
        rng: the explorer's generator.
        collide: the collision kernel ``(c, q_prev, q) -> cut``: replaces the command q by the executed
            posture q+ (the loop's :func:`gbds.runs.loop._cut`, the checker's kernel).
        c: its arrays.

    Returns:
        (the row reached, P, cells, the noise's normals, a status: DONE, NEED_ROOM (row not started),
        EXPLORER_ERROR (row done, its observation refused) or LEARNER_ERROR (row not done), and the
        component's own code).
    """
    normals = e[4]
    work = llm_buffers(b[1].shape[1], b[0].shape[1])  # the learner's buffers, grown by its kernels
    # FK's: the exact chain's (11, 3), then the end-effector's position, rotation, the task vector's (3, 3)
    scratch = np.empty((18, 3))
    LQ, LX = s
    for i in range(i0, i1):
        q, x, x_star = b[0][i], b[1][i], b[2][i]
        home_frac, event = propose(a, rng, x_star)
        if event == NEED_ROOM:
            return i, P, cells, normals, NEED_ROOM, 0
        if home_frac < 0.0:  # REACH
            work = llm_predict(x_star, q, m, P, cells, work)
            normals = noise_perturb(q, x_star, e, normals, noise_rng)
        else:
            for j in range(q.shape[0]):
                q[j] = LQ[2, j] + home_frac * (LQ[0, j] - LQ[2, j])
        if collide(c, LQ[1], q):
            event |= EVENT_CUT
        if home_frac < 0.0:  # a return home starts from the last executed reach
            for j in range(q.shape[0]):  # element by element: see gbds.learning._llm_grid._copy_row
                LQ[2, j] = q[j]
        exact_task_vector(q, o[0], o[1], o[2], scratch, x)  # Robot.fk's task vector: the same bits
        w = sample_weight(x_star, LX[1], x, LX[0], q, LQ[1], o[3], o[4][0])
        code, work = llm_update(x, q, w, m, P, cells, work)
        b[3][i] = w
        b[4][i] = event
        for j in range(q.shape[0]):
            LQ[1, j] = q[j]
        for j in range(x.shape[0]):
            LX[0, j] = x[j]
            LX[1, j] = x_star[j]
        if code < 0:
            return i, P, cells, normals, LEARNER_ERROR, code
        if code > 0:
            P += 1
            if code == INSERTED_NEW_CELL:
                cells += 1
        seen = observe(a, b[1][i])
        if seen != 0:
            return i + 1, P, cells, normals, EXPLORER_ERROR, seen
    return i1, P, cells, normals, DONE, 0
