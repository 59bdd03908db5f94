"""The learned inverse's compiled solve, behind :meth:`LearnedIK.solve <gbds.ik.solver.LearnedIK.solve>`
with ``refine="jacobian"`` (one target or a batch, cold or warm) and
:meth:`~gbds.ik.solver.LearnedIK.solve_path`: per target the explored-region test, the starts and the
damped least squares (:func:`~gbds.ik._dls_kernel.dls_row`, :func:`~gbds.ik._dls_orientation.orientation_row`)
in one numba call, on a :class:`SolverState` built once per solver.

Per target the starts are tried in order until one is reached or the step budget is spent: the warm
start (a given posture, or along a path the previous target's answer; first with every joint kept within
:data:`WARM_BOX` of it, then free), the map's answer at the nearest
prototype (its linear model alone, from :mod:`gbds.ik._start_index`: the map's blend reads a few hundred
scattered rows, which cost most of a call), the home posture, the answers of the next nearest prototypes,
then the state's random postures in order (the same for every target). Of those tried the first reached
is kept, else the closest (in position, or with orientation in sqrt(|dp|^2 + (s angle)^2)); with a warm
start an unreached answer stays the one from within the box, so that a path through targets out of reach
neither chases them nor jumps to another branch of the inverse. Without refinement the answer is the
map's own, clip(g(x*)).

The state is a numba structure (a ``StructRef``): numba passes it to a kernel as one pointer, where a
tuple of the same ~30 arrays costs about 8 us a call to unpack (docs/ik.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba.core import types
from numba.experimental import structref
from numpy.typing import NDArray

from gbds._numba import entry, helper
from gbds._typing import FloatArray, IntArray
from gbds.ik._dls_kernel import dls_row, dls_work
from gbds.ik._dls_orientation import orientation_row, orientation_work
from gbds.ik._start_index import NO_PROTOTYPE, StartIndex, nearest_prototypes, start_index
from gbds.ik.dls import _joint_axes
from gbds.ik.region import ExploredRegion
from gbds.ik.trust import TrustArrays, expected_at
from gbds.learning.compiled import LlmArrays, llm_buffers, llm_local, llm_predict
from gbds.robot.chain import Chain, chain_poses, chain_positions
from gbds.robot.model import Robot
from gbds.robot.task_kernels import task_vector
from gbds.voxels import CELL_RANGE, KEY_BITS

__all__ = [
    "NEIGHBOURS",
    "START_HOME",
    "START_MAP",
    "START_NEIGHBOUR",
    "START_RANDOM",
    "START_WARM",
    "WARM_BOX",
    "Model",
    "SolverState",
    "new_state",
    "solve_one",
    "solve_rows",
    "solver_state",
]

#: The start an answer came from (:attr:`IKSolution.start <gbds.ik.solution.IKSolution.start>`).
START_MAP, START_WARM, START_HOME, START_RANDOM, START_NEIGHBOUR = 0, 1, 2, 3, 4
#: The prototypes nearest to a target whose answers are starts (the nearest first, the others after home).
NEIGHBOURS = 4
#: How far a warm start's first try may move each joint [rad; m]: along a path of targets 1 mm apart an
#: arm moves a few mrad per target, and where the target is out of reach the answer stays this close to
#: the previous one instead of chasing it (docs/ik.md).
WARM_BOX = 0.01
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
#: A solve's settings: tol [m], angle_tol [rad], max_steps (per start), damping lambda^2 [m^2],
#: max_joint_step [rad; m], whether to refine, the random restarts at most, the step budget per target.
Settings = tuple[float, float, int, float, float, bool, int, int]
#: What :func:`solve_rows` writes per target (see there).
Rows = tuple[
    FloatArray, FloatArray, FloatArray, FloatArray, IntArray, NDArray[np.bool_], IntArray, FloatArray
]


@structref.register
class _StateType(types.StructRef):
    def preprocess_fields(self, fields: Any) -> Any:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class SolverState(structref.StructRefProxy):  # type: ignore[misc]
    """What the compiled solve reads, built once per solver (:func:`new_state`): the map (learned: its
    arrays, P, cells), the start index, the explored region (its keys, cell, k), the robot (:data:`Model`),
    the random postures (R, n), the reference rotation transposed (for the answers' task vectors), the
    scratch arrays, and the single form's answer q (1, n) and its task vector x (1, k)."""

    # the fields (properties made by define_proxy; declared for the type checker)
    learned: tuple[LlmArrays, int, int]
    index: StartIndex
    region: tuple[IntArray, float, int]
    model: Model
    restarts: FloatArray
    reference_t: FloatArray
    trust: TrustArrays
    work: Any
    queries: Any
    q: FloatArray
    x: FloatArray


structref.define_proxy(
    SolverState,
    _StateType,
    ["learned", "index", "region", "model", "restarts", "reference_t", "trust", "work", "queries", "q", "x"],
)


def solver_state(
    robot: Robot,
    learned: tuple[LlmArrays, int, int],
    region: ExploredRegion,
    restarts: FloatArray,
    answer: tuple[FloatArray, FloatArray],
    trust: TrustArrays | None = None,
) -> SolverState:
    """The state of a solver of ``robot`` (:func:`new_state`), its map's index the trust's (else made here).

    Args:
        robot: the robot.
        learned: the map's arrays, its prototypes and grid cells (:meth:`LocalLinearMap.kernel_arrays`).
        region: the explored region.
        restarts: the random postures (R, n) [m, rad].
        answer: the single form's answer buffers q (1, n) and x (1, k).
        trust: the map's trust (:meth:`~gbds.ik.trust.MapTrust.kernel_arrays`); None: none (the answers'
            expected errors NaN).

    Returns:
        The state.
    """
    space = robot.task_space
    oriented = space.uses_rotation
    frames = (
        (_joint_axes(robot), robot.tip_rotation, np.ascontiguousarray(space.reference))
        if oriented
        else (np.zeros((1, 3)), np.eye(3), np.eye(3))
    )
    task = (int(space.kind), int(space.tool_axis), float(space.scale))
    model: Model = (
        robot.lower,
        robot.upper,
        robot.home,
        space.position_index,
        robot.chain,
        frames,
        task,
        oriented,
    )
    (_, (C, *_), *_), P, _ = learned
    keys = (region.keys, region.cell, region.k)
    if trust is None:  # no errors to read: expected_at is never called
        trust = (C, start_index(C, P), np.zeros(0), np.zeros((2, 1)))
    index = trust[1]  # the trust's index is the solve's: one search for both
    reference_t = space.kernel_arguments[3]
    return new_state(learned, index, keys, model, restarts, reference_t, trust, answer)  # type: ignore[no-any-return]


@entry
def new_state(
    learned: tuple[LlmArrays, int, int],
    index: StartIndex,
    region: tuple[IntArray, float, int],
    model: Model,
    restarts: FloatArray,
    reference_t: FloatArray,
    trust: TrustArrays,
    answer: tuple[FloatArray, FloatArray],
) -> SolverState:
    """The state of one solver: the arrays given (kept, not copied) and its scratch arrays.

    Args:
        learned: the map's arrays, its prototypes and grid cells (:meth:`LocalLinearMap.kernel_arrays`).
        index: the prototypes' start index (:func:`~gbds.ik._start_index.start_index`).
        region: the explored region's sorted voxel keys, its cell [m] and its dimension.
        model: the robot (:data:`Model`).
        restarts: the random postures (R, n) [m, rad], tried in order after the neighbours.
        reference_t: the task space's reference rotation, transposed (3, 3).
        trust: the map's trust (:func:`~gbds.ik.trust.expected_at`'s arrays; no errors: none).
        answer: the single form's answer q (1, n) and its task vector x (1, k), written by :func:`solve_one`.

    Returns:
        The state.
    """
    n = model[0].shape[0]
    k = answer[1].shape[1]
    joints = model[4].kinds.shape[0]
    work = (
        dls_work(model[3].shape[0], n, joints),
        orientation_work(n, joints),
        np.empty(n),
        np.empty(n),
        np.empty(NEIGHBOURS, np.int64),
        np.empty(NEIGHBOURS),
        np.empty((1, 3)),
        np.empty((1, 3, 3)),
        np.empty((3, 3)),
        (np.empty(n), np.empty(n)),
    )
    return SolverState(
        learned,
        index,
        region,
        model,
        restarts,
        reference_t,
        trust,
        work,
        llm_buffers(k, n),
        answer[0],
        answer[1],
    )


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
    s: SolverState,
    x: FloatArray,
    q0: FloatArray,
    settings: Settings,
    max_steps: int,
    limits: tuple[FloatArray, FloatArray],
    q_out: FloatArray,
) -> tuple[float, float, float, bool, int]:
    """Damped least squares from q0 towards x into q_out, at most ``max_steps`` steps, within ``limits``
    (lower, upper): its position error [m], angle error [rad] (0 for a position task), distance (the merit
    of the module), whether reached, and the steps taken."""
    _, _, _, axes, chain, frames, task, oriented = s.model
    lower, upper = limits
    tol, angle_tol, _, damping, max_joint_step = settings[:5]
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
            s.work[1],
        )
        ok = position <= tol and angle <= angle_tol
        return position, angle, math.hypot(position, task[2] * angle), ok, steps
    position, steps = dls_row(
        x, q0, (lower, upper), axes, chain, (tol, max_steps, damping, max_joint_step), q_out, s.work[0]
    )
    return position, 0.0, position, position <= tol, steps


@helper
def _map_answer(s: SolverState, x: FloatArray, nearest: int, out: FloatArray) -> None:
    """out = the map's answer at the prototype ``nearest`` (its linear model), or the map's own g(x)
    (:data:`~gbds.ik._start_index.NO_PROTOTYPE`: a map without prototypes)."""
    m, P, cells = s.learned
    if nearest >= 0:
        llm_local(x, out, m, nearest)
    else:
        s.queries = llm_predict(x, out, m, P, cells, s.queries)


@helper
def _box(
    q0: FloatArray, limits: tuple[FloatArray, FloatArray], box: tuple[FloatArray, FloatArray]
) -> tuple[FloatArray, FloatArray]:
    """The joint limits narrowed to :data:`WARM_BOX` around q0, into ``box``."""
    lower, upper = limits
    for c in range(q0.shape[0]):
        box[0][c] = min(max(q0[c] - WARM_BOX, lower[c]), upper[c])
        box[1][c] = max(min(q0[c] + WARM_BOX, upper[c]), lower[c])
    return box


@helper
def _solve_target(
    s: SolverState,
    x: FloatArray,
    nearest: int,
    warm: bool,
    q0: FloatArray,
    settings: Settings,
    q_out: FloatArray,
) -> tuple[float, float, int, int, bool]:
    """One target's answer into q_out (see the module), ``nearest`` its nearest prototype (:func:`_nearest`):
    its position error [m], angle error [rad], the steps of every start tried, its start (``START_*``) and
    whether reached."""
    max_steps, refine, restarts, budget = settings[2], settings[5], settings[6], settings[7]
    g, candidate, found, dist2 = s.work[2], s.work[3], s.work[4], s.work[5]
    taken, ok, merit, kept = 0, False, np.inf, START_MAP
    position, angle = np.inf, np.inf
    if not refine:
        s.queries = llm_predict(x, g, s.learned[0], s.learned[1], s.learned[2], s.queries)
        position, angle, _, ok, _ = _refine(s, x, g, settings, 0, s.model[:2], q_out)
        return position, angle, 0, START_MAP, ok
    # the nearest prototype first; the next nearest only for a target that it and home leave unreached
    count = 1
    first = 2 if warm else 0  # the warm start's two tries come first
    limits = s.model[:2]
    for t in range(first + 1 + NEIGHBOURS + restarts):
        if ok or (t > 0 and taken >= budget):
            break
        a = t - first  # the cold starts' order
        limits = s.model[:2]
        if a < 0:
            start, code = q0, START_WARM
            if a == -2:
                limits = _box(q0, s.model[:2], s.work[9])
        elif a == 0:
            _map_answer(s, x, nearest, g)
            start, code = g, START_MAP
        elif a == 1:
            start, code = s.model[2], START_HOME
        elif a < 1 + NEIGHBOURS:
            if a == 2 and nearest != NO_PROTOTYPE:
                count = nearest_prototypes(x, s.index, found, dist2)
            if a >= 1 + count:
                continue
            _map_answer(s, x, found[a - 1], g)
            start, code = g, START_NEIGHBOUR
        else:
            start, code = s.restarts[a - 1 - NEIGHBOURS], START_RANDOM
        p, w, d, okc, steps = _refine(
            s, x, start, settings, min(max_steps, max(budget - taken, 0)), limits, candidate
        )
        taken += steps
        # where nothing reaches x, the answer from within the warm start's box is kept
        if okc or (d < merit and not (warm and t > 0)) or t == 0:
            q_out[:] = candidate
            position, angle, merit, ok, kept = p, w, d, okc, code
    return position, angle, taken, kept, ok


@helper
def _task_vector(s: SolverState, Q: FloatArray, i: int, out: FloatArray) -> None:
    """out = the task vector of posture Q[i] (k,), as :meth:`Robot.fk_batch
    <gbds.robot.model.Robot.fk_batch>` computes it (the same kernels, the same bits)."""
    _, _, _, axes, chain, frames, task, oriented = s.model
    positions, rotations, M = s.work[6], s.work[7], s.work[8]
    if not oriented:
        chain_positions(Q[i : i + 1], chain, positions)
        for j in range(axes.shape[0]):
            out[j] = positions[0, axes[j]]
        return
    chain_poses(Q[i : i + 1], chain, frames[1], positions, rotations)
    task_vector(positions[0], rotations[0], task[0], axes, task[1], s.reference_t, task[2], M, out)


@helper
def _finite(v: FloatArray) -> bool:
    """Whether every entry of v is finite."""
    finite = True
    for j in range(v.shape[0]):
        finite = finite and math.isfinite(v[j])
    return finite


@helper
def _nearest(s: SolverState, x: FloatArray, refine: bool) -> tuple[int, float]:
    """The prototype nearest to x (:data:`~gbds.ik._start_index.NO_PROTOTYPE` for a map without any, or
    where neither the solve nor the trust needs it) and x's expected map-alone error [m]
    (:func:`~gbds.ik.trust.expected_at`; NaN without a trust): one search for the start and the trust."""
    trusted = s.trust[2].shape[0] > 0
    if s.learned[1] == 0 or not (refine or trusted):
        return NO_PROTOTYPE, math.nan
    found, dist2 = s.work[4], s.work[5]
    nearest_prototypes(x, s.index, found[:1], dist2[:1])
    return found[0], expected_at(x, s.trust, found[0], False) if trusted else math.nan


@entry
def solve_one(
    s: SolverState, x: FloatArray, q0: FloatArray, settings: Settings
) -> tuple[float, float, int, bool, int, bool, float]:
    """One target's answer into ``s.q[0]`` and its task vector into ``s.x[0]`` (see the module).

    Args:
        s: the solver's state.
        x: the target (k,), a task vector.
        q0: the warm start (n,) [m, rad], or (0,) for none.
        settings: the solve's settings (:data:`Settings`).

    Returns:
        The position error [m], the angle error [rad] (0 for a position task), the steps, whether
        explored, the start (``START_*``; -1: x or q0 is not finite, nothing solved), whether reached and
        the expected map-alone error [m] (NaN without a trust).
    """
    if not (_finite(x) and _finite(q0)):
        return 0.0, 0.0, 0, False, -1, False, math.nan
    keys, cell, kr = s.region
    explored = _explored(x, kr, keys, cell)
    nearest, expected = _nearest(s, x, settings[5])
    position, angle, steps, start, ok = _solve_target(s, x, nearest, q0.shape[0] > 0, q0, settings, s.q[0])
    _task_vector(s, s.q, 0, s.x[0])
    return position, angle, steps, explored, start, ok, expected


@entry
def solve_rows(
    s: SolverState,
    X: FloatArray,
    Q0: FloatArray,
    mode: int,
    settings: Settings,
    out: Rows,
) -> None:
    """Solve every target X[i] in order (see the module).

    Args:
        s: the solver's state.
        X: the targets (N, k), task vectors (finite).
        Q0: the warm starts (N, n) [m, rad] (mode 1), or the first target's (1, n) (mode 2; (0, n): none).
        mode: 0 cold (no warm start), 1 each target from its own Q0 row, 2 a path (each target from the
            previous one's answer; the first from Q0[0] if given, else cold).
        settings: the solve's settings (:data:`Settings`).
        out: written per target: the posture (N, n), its task vector (N, k), its position error (N,) [m]
            and angle error (N,) [rad], the steps of every start tried (N,), whether explored (N,), its
            start (N,) (``START_*``), its expected map-alone error (N,) [m] (NaN without a trust).
    """
    Q, positions, position_errors, angle_errors, steps, explored, starts, expected = out
    keys, cell, kr = s.region
    for i in range(X.shape[0]):
        x = X[i]
        explored[i] = _explored(x, kr, keys, cell)
        nearest, expected[i] = _nearest(s, x, settings[5])
        warm = mode == 1 or (mode == 2 and (i > 0 or Q0.shape[0] > 0))
        start = Q0[i] if mode == 1 else (Q[i - 1] if i > 0 else Q0[0] if warm else Q[0])
        position_errors[i], angle_errors[i], steps[i], starts[i], _ = _solve_target(
            s, x, nearest, warm, start, settings, Q[i]
        )
        _task_vector(s, Q, i, positions[i])
