"""The learned inverse's compiled solve, behind :meth:`LearnedIK.solve <gbds.ik.solver.LearnedIK.solve>`
for one target, a warm start and :meth:`~gbds.ik.solver.LearnedIK.solve_path`: per target the
explored-region test, the map's query, the clip to the limits and the damped least squares
(:func:`~gbds.ik._dls_kernel.dls_row`, :func:`~gbds.ik._dls_orientation.orientation_row`) in one numba
call.

Per target the starts are tried in order until one is reached: the warm start (a given posture, or along
a path the previous target's answer), the map's answer clip(g(x*)), the home posture, then the given
random postures in order (the same for every target). Of those tried the
first reached is kept, else the closest (in position, or with orientation in sqrt(|dp|^2 + (s angle)^2)).
Without a warm start this is, bit for bit, the batch path's ``jacobian`` refinement (map, then home).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds.ik._dls_kernel import DlsWork, dls_row, dls_work
from gbds.ik._dls_orientation import OrientationWork, orientation_row, orientation_work
from gbds.learning.compiled import LlmArrays, llm_buffers, llm_predict
from gbds.robot.chain import Chain
from gbds.voxels import CELL_RANGE, KEY_BITS

__all__ = ["START_HOME", "START_MAP", "START_RANDOM", "START_WARM", "Model", "solve_kernel"]

#: The start an answer came from (:attr:`IKSolution.start <gbds.ik.solver.IKSolution.start>`).
START_MAP, START_WARM, START_HOME, START_RANDOM = 0, 1, 2, 3
_OFFSET = -CELL_RANGE[0]

#: The robot as the kernel takes it: lower, upper, home (n,) each; the position task's axes (k,); the
#: chain; the orientation rows' frames and task (:func:`~gbds.ik._dls_orientation.orientation_row`); and
#: whether the task space has an orientation.
Model = tuple[
    FloatArray,
    FloatArray,
    FloatArray,
    NDArray[np.int64],
    Chain,
    tuple[FloatArray, FloatArray, FloatArray],
    tuple[int, int, float],
    bool,
]


@helper
def _explored(x: FloatArray, k: int, keys: IntArray, cell: float) -> bool:
    """Whether the point x[:k] lies in a visited voxel: its key as :func:`gbds.voxels.voxel_keys` makes it,
    looked up in the sorted ``keys``."""
    key = 0
    for a in range(k):
        c = math.floor(x[a] / cell)
        if not (-_OFFSET <= c < _OFFSET):
            return False
        key |= (int(c) + _OFFSET) << (KEY_BITS * a)
    i = np.searchsorted(keys, key)
    return i < keys.shape[0] and keys[i] == key


@helper
def _refine(
    x: FloatArray,
    q0: FloatArray,
    model: Model,
    settings: tuple[float, float, int, float, float],
    q_out: FloatArray,
    work: tuple[DlsWork, OrientationWork],
) -> tuple[float, float, float, bool, int]:
    """Damped least squares from q0 towards x into q_out: its position error [m], angle error [rad] (0
    for a position task), distance (the merit of the module), whether reached, and the steps taken."""
    lower, upper, _, axes, chain, frames, task, oriented = model
    tol, angle_tol, max_steps, damping, max_joint_step = settings
    if oriented:
        position, angle, steps = orientation_row(
            x,
            q0,
            (lower, upper),
            chain,
            frames,
            task,
            (tol, angle_tol),
            (max_steps, damping, max_joint_step),
            q_out,
            work[1],
        )
        ok = position <= tol and angle <= angle_tol
        return position, angle, math.hypot(position, task[2] * angle), ok, steps
    position, steps = dls_row(
        x, q0, (lower, upper), axes, chain, (tol, max_steps, damping, max_joint_step), q_out, work[0]
    )
    return position, 0.0, position, position <= tol, steps


@entry
def solve_kernel(
    X: FloatArray,
    Q0: FloatArray,
    mode: int,
    learned: tuple[LlmArrays, int, int],
    region: tuple[IntArray, float, int],
    model: Model,
    settings: tuple[float, float, int, float, float],
    refine: bool,
    restarts: FloatArray,
    out: tuple[FloatArray, FloatArray, FloatArray, NDArray[np.int64], NDArray[np.bool_], NDArray[np.int64]],
) -> None:
    """Solve every target X[i] in order (see the module).

    Args:
        X: the targets (N, k), task vectors.
        Q0: the warm starts (N, n) [m, rad] (mode 1), or the first target's (1, n) (mode 2; (0, n): none).
        mode: 0 cold (no warm start), 1 each target from its own Q0 row, 2 a path (each target from the
            previous one's answer; the first from Q0[0] if given, else cold).
        learned: the map's arrays, its prototypes and grid cells (:meth:`LocalLinearMap.kernel_arrays`).
        region: the explored region's sorted voxel keys, its cell [m] and its dimension.
        model: the robot (:data:`Model`).
        settings: tol [m], angle_tol [rad], max_steps (per start), damping lambda^2 [m^2] and
            max_joint_step [rad; m].
        refine: False: the map's answer alone (no steps, no other start).
        restarts: the random starts (R, n) [m, rad] tried in order after home.
        out: written per target: the posture (N, n), its position error (N,) [m] and angle error (N,)
            [rad], the steps of every start tried (N,), whether explored (N,), its start (N,) (``START_*``).
    """
    Q, position_errors, angle_errors, steps, explored, starts = out
    m, P, cells = learned
    keys, cell, kr = region
    home = model[2]
    n = Q.shape[1]
    k = X.shape[1]
    queries = llm_buffers(k, n)
    g = np.empty(n)
    work = (dls_work(len(model[3]), n, model[4].kinds.shape[0]), orientation_work(n, model[4].kinds.shape[0]))
    candidate = np.empty(n)
    for i in range(X.shape[0]):
        x = X[i]
        explored[i] = _explored(x, kr, keys, cell)
        taken = 0
        ok = False
        merit = np.inf
        warm = mode == 1 or (mode == 2 and (i > 0 or Q0.shape[0] > 0))
        if warm and refine:
            start = Q0[i] if mode == 1 else (Q[i - 1] if i > 0 else Q0[0])
            position, angle, merit, ok, s = _refine(x, start, model, settings, candidate, work)
            taken += s
            Q[i], position_errors[i], angle_errors[i], starts[i] = candidate, position, angle, START_WARM
        if not ok:
            queries = llm_predict(x, g, m, P, cells, queries)
            tries = settings if refine else (settings[0], settings[1], 0, settings[3], settings[4])
            position, angle, d, okm, s = _refine(x, g, model, tries, candidate, work)
            taken += s
            if okm or d < merit or not (warm and refine):
                Q[i], position_errors[i], angle_errors[i], starts[i] = candidate, position, angle, START_MAP
                ok, merit = okm, d
        if refine and not ok:
            position, angle, d, okh, s = _refine(x, home, model, settings, candidate, work)
            taken += s
            if okh or d < merit:
                Q[i], position_errors[i], angle_errors[i], starts[i] = candidate, position, angle, START_HOME
                ok, merit = okh, d
        if refine and not ok:
            for r in range(restarts.shape[0]):
                position, angle, d, okr, s = _refine(x, restarts[r], model, settings, candidate, work)
                taken += s
                if okr or d < merit:
                    Q[i], position_errors[i], angle_errors[i], starts[i] = (
                        candidate,
                        position,
                        angle,
                        START_RANDOM,
                    )
                    ok, merit = okr, d
                if ok:
                    break
        steps[i] = taken
