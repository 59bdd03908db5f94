"""The learned inverse as a tool: postures from a run's (or a model file's) learned map, refined or not.

:class:`LearnedIK` holds a robot, its learned map g (a learner of
:data:`~gbds.learning.registry.LEARNERS`, or any with ``predict_batch``) and the region the run
explored. ``solve`` answers one target or a batch, with one of three refinements:

- ``"none"``: the map's answer clip(g(x*)) (0 steps);
- ``"feedback"``: model-free, from the map's answer with the robot as a black box (command q, observe
  x = FK(q)): one probe per joint, then damped least-squares steps on the Jacobian those probes
  estimate, corrected by every step observed, then from home and the map's neighbouring answers
  (:func:`~gbds.ik.feedback.feedback_refine`; at most 300 robot steps by default, probes included);
- ``"jacobian"``: damped least squares with the robot's Jacobian (default 100 steps a start) from
  several starts in turn until one reaches the target: for a local linear map without collision checks
  (:mod:`gbds.ik._solve_kernel`, one compiled call for one target or a batch) the map's answer at the
  nearest prototype, home, the next nearest prototypes' answers and up to :data:`DEFAULT_RESTARTS`
  random postures, within :data:`DEFAULT_BUDGET` steps per target; otherwise
  (:func:`~gbds.ik.dls.dls_batch`) the map's answer, then home.

Both refinements clamp the joints at their limits and bound each step (:mod:`gbds.ik._dls_kernel`).
With collision checks (a run explored with collisions on) the answers stay collision-free
(:mod:`gbds.ik.collision_free`): the map's answer is reached from home and each jacobian step is cut
before the first contact; feedback's probes are not checked, so it is refused there. A target out of
reach ends at the closest posture found, with ``reached`` False.

The compiled solve runs on a state made once per solver (the map's arrays, an index of its prototypes,
the robot's chain, scratch arrays), so that one target costs one kernel call and a thin Python shell;
one target alone gets its row of a batch, bit for bit. ``solve(x, q0=...)`` refines from a given
posture first (within a small box around it, then freely) and ``solve_path(X)`` from the previous
target's answer, the other starts the fallback where that fails; where nothing reaches a target the
answer stays near the warm start. ``IKSolution.start`` names the start each answer was kept from.

For a task space with orientation (``task_axes`` ``"pose"`` or ``"xyz+x|y|z"``) targets are task vectors
(:class:`~gbds.robot.task_space.TaskSpace`), a target is reached when its position lies within ``tol`` and
its orientation within ``angle_tol`` (:mod:`gbds.ik.errors`), and every answer carries both errors; the
explored region is the set of position voxels the run visited.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._typing import FloatArray, IntArray
from gbds._validation import as_int, as_matrix, as_vector, positive_float
from gbds.exceptions import InvalidInput, ShapeError
from gbds.ik._solve_kernel import (
    START_HOME,
    START_MAP,
    Settings,
    SolverState,
    solve_one,
    solve_rows,
    solver_state,
)
from gbds.ik.collision_free import free_dls, free_start
from gbds.ik.dls import DEFAULT_MAX_JOINT_STEP, DLS_DAMPING, dls_batch
from gbds.ik.errors import DEFAULT_ANGLE_TOL, reached
from gbds.ik.feedback import feedback_refine
from gbds.ik.region import DEFAULT_CELL, ExploredRegion
from gbds.ik.solution import STARTS, IKSolution
from gbds.ik.trust import DEFAULT_TRUST_TOL, MapTrust, held_back
from gbds.robot.collision import CollisionChecker
from gbds.robot.model import Robot
from gbds.runs.collisions import run_checker
from gbds.runs.copies import load_run_robot
from gbds.runs.folder import RunFolder
from gbds.runs.run import learner_at

__all__ = [
    "DEFAULT_BUDGET",
    "DEFAULT_RESTARTS",
    "DEFAULT_STEPS",
    "REFINE_MODES",
    "RESTART_SEED",
    "LearnedIK",
]

#: The refinements of :meth:`LearnedIK.solve`.
REFINE_MODES = ("none", "feedback", "jacobian")
#: Their default step budgets: feedback's in robot steps over all its starts (n + 40 each, probes
#: included: the map's answer, home and four neighbouring answers, :mod:`gbds.ik.feedback`).
DEFAULT_STEPS = {"none": 0, "feedback": 300, "jacobian": 100}
#: The seed of the random restarts' postures (:meth:`LearnedIK.solve`'s ``restarts``).
RESTART_SEED = 25
#: The random restarts a target gets at most by default (``jacobian``), after the map's answer, home and
#: the neighbouring prototypes' answers, and the refinement steps a target gets over all its starts, like
#: TRAC-IK's time budget but the same on every machine (both chosen in docs/ik.md).
DEFAULT_RESTARTS, DEFAULT_BUDGET = 50, 5000
_F64 = np.dtype(np.float64)


class LearnedIK:
    """A robot's learned inverse kinematics, with the region it was learned on.

    Args:
        robot: the robot the map was learned on.
        learner: the learned map g: task vectors (N, k) -> postures (N, n) through ``predict_batch``.
        region: the explored region (its k the number of the robot's position coordinates: its task
            dimension for a position task, 3 for a task space with orientation).
        source: where it came from (a run folder or a model file), for messages.
        checker: collision checks the answers must pass (None: none; a run's own with ``from_run``).
        trust: the map's prototype errors and their calibration (:mod:`gbds.ik.trust`; None: answers
            carry no expected error).
    """

    def __init__(
        self,
        robot: Robot,
        learner: Any,
        region: ExploredRegion,
        source: str | Path | None = None,
        checker: CollisionChecker | None = None,
        trust: MapTrust | None = None,
    ) -> None:
        if not callable(getattr(learner, "predict_batch", None)):
            raise InvalidInput(f"learner must offer predict_batch(X), got {type(learner).__name__}")
        for what, mine, theirs in (
            ("task dimension", robot.n_task, getattr(learner, "n_task", robot.n_task)),
            ("number of joints", robot.n_joints, getattr(learner, "n_joints", robot.n_joints)),
            ("region's task dimension (of positions)", len(robot.task_space.position_index), region.k),
        ):
            if mine != theirs:
                raise InvalidInput(
                    f"the learner does not fit the robot {robot.name}: {what} {theirs}, not {mine}"
                )
        self.robot = robot
        self.learner = learner
        self.region = region
        self.source = source
        self.checker = checker
        self.trust = trust
        self._state: SolverState | None = None
        self._restarts = np.empty((0, robot.n_joints))
        self._checked: dict[tuple[Any, ...], Settings] = {}
        self._one = ((robot.n_task,), np.empty(0), np.empty((1, robot.n_joints)), np.empty((1, robot.n_task)))

    @classmethod
    def from_run(cls, run_dir: str | Path, at: int | None = None) -> LearnedIK:
        """The learned map of a run folder, as checkpointed.

        Args:
            run_dir: the run folder.
            at: the checkpoint's sample count (None: the last checkpoint).

        Returns:
            The learner of that checkpoint, the run's robot (from its own copies), the region its
            samples' positions visited up to then (cell 0.1 m), the run's collision checks and the map's
            trust, calibrated on samples held back from those up to then (:func:`~gbds.ik.trust.held_back`).
        """
        n = None if at is None else as_int(at, "at", minimum=0)
        with RunFolder.open(run_dir) as run:
            learner = learner_at(run, n)
            n = run.checkpoints[-1] if n is None else n
            robot = load_run_robot(run)
            x = run.samples(stop=n)["x"] if n > 0 else np.empty((0, robot.n_task))
            region = ExploredRegion.from_points(x[:, : len(robot.task_space.position_index)], DEFAULT_CELL)
            trust = MapTrust.measure(robot, learner, x[held_back(len(x))].astype(np.float64))
            return cls(robot, learner, region, run.path, run_checker(run, robot), trust)

    @classmethod
    def from_file(cls, path: str | Path, robot: Robot | None = None) -> LearnedIK:
        """A learned inverse exported with :meth:`save`, read and checked by
        :func:`gbds.ik.model_file.read_parts` (which never imports this module: no import cycle).

        Args:
            path: the model file (.npz).
            robot: the robot to use it with (checked against the file's); None: rebuilt from the file.

        Returns:
            The learned inverse, its ``source`` the file, with the collision checks the file keeps.
        """
        from gbds.ik.model_file import read_parts

        parts = read_parts(path, robot)
        return cls(parts.robot, parts.learner, parts.region, parts.source, parts.checker, parts.trust)

    def save(self, path: str | Path) -> None:
        """Export to one model file (:func:`gbds.ik.model_file.write_model`).

        Args:
            path: the file to write (.npz), atomically.
        """
        from gbds.ik.model_file import write_model

        write_model(path, self)

    def explored(self, X: ArrayLike) -> Any:
        """Whether targets lie in the explored region.

        Args:
            X: one target (k,) or several (N, k): task vectors.

        Returns:
            A bool, or a bool array (N,).
        """
        Xv, single = self._targets(X)
        inside = self._explored(Xv)
        return bool(inside[0]) if single else inside

    def _explored(self, X: FloatArray) -> NDArray[np.bool_]:
        """Whether each target's position (its first coordinates) lies in the explored region."""
        return self.region.contains(X[:, : self.region.k])

    def expected_error(self, X: ArrayLike) -> Any:
        """The map-alone error expected at targets from the run's data near them (:mod:`gbds.ik.trust`).

        Args:
            X: one target (k,) or several (N, k): task vectors.

        Returns:
            A float, or an array (N,) [m] (task-space distance); None without a trust.
        """
        Xv, single = self._targets(X)
        expected = self._expected(Xv)
        if expected is None or not single:
            return expected
        return float(expected[0])

    def trusted(self, X: ArrayLike, tol: float = DEFAULT_TRUST_TOL) -> Any:
        """Whether the map alone is expected within ``tol`` of targets (:mod:`gbds.ik.trust`).

        Args:
            X: one target (k,) or several (N, k): task vectors.
            tol: the expected map-alone error [m] up to which a target is trusted, > 0.

        Returns:
            A bool, or a bool array (N,); refused without a trust (no prototypes, or an older model file).
        """
        tol = positive_float(tol, "tol", "m")
        if self.trust is None:
            raise InvalidInput(f"{self.source or 'this learned inverse'} has no trust (no expected errors)")
        return self.expected_error(X) <= tol

    def _expected(self, X: FloatArray) -> FloatArray | None:
        """The expected map-alone errors (N,) [m], or None without a trust."""
        return None if self.trust is None else self.trust.expected_error(self.learner, X)

    def solve(
        self,
        X: ArrayLike,
        refine: str = "none",
        tol: float = 1e-4,
        max_steps: int | None = None,
        angle_tol: float = DEFAULT_ANGLE_TOL,
        q0: ArrayLike | None = None,
        restarts: int | None = None,
        budget: int | None = None,
    ) -> IKSolution:
        """Postures that put the end-effector at the targets.

        Args:
            X: one target (k,) or several (N, k): task vectors (positions [m]; for a task space with
                orientation, :class:`~gbds.robot.task_space.TaskSpace`'s).
            refine: ``"none"``, ``"feedback"`` or ``"jacobian"`` (see the module).
            tol: the position error [m] that counts as reached, > 0 (refinement stops there).
            max_steps: the most refinement steps (None: :data:`DEFAULT_STEPS`, 300 for feedback and 100
                for jacobian); for feedback, robot steps over all its starts with the probes included, so
                that fewer than n + 1 leave the map's answer; for jacobian, per start posture (the budget
                bounds them all).
            angle_tol: the angle error [rad] that counts as reached, > 0 (task spaces with orientation;
                0.1 deg by default).
            q0: warm starts (``refine="jacobian"`` only): a posture (n,) [m, rad] for one target, or one
                per target (N, n); each target is refined from it first, then from the other starts if
                that fails (``start`` says which answer was kept; an unreached answer stays the warm one).
            restarts: for ``refine="jacobian"``, how many postures drawn uniformly within the limits a
                target that the map's answer, home and the neighbouring prototypes' answers leave unreached
                is refined from at most, in order, until one reaches it (None: :data:`DEFAULT_RESTARTS`;
                the same postures for every target, drawn once per solver with :data:`RESTART_SEED`: an
                answer does not depend on the other targets).
            budget: for ``refine="jacobian"``, the most steps per target over all its starts (None:
                :data:`DEFAULT_BUDGET`); no start begins once they are spent.

        Returns:
            The solution, in the single form for one target and the batch form for several.
        """
        settings = self._settings(refine, tol, max_steps, angle_tol, restarts, budget)
        state, (shape, cold, q, x) = self._state, self._one
        # one target: a thin shell around one compiled call (the general path below checks and batches)
        if state is not None and X.__class__ is np.ndarray and X.shape == shape and X.dtype is _F64:  # type: ignore[union-attr]
            start = (
                cold
                if q0 is None
                else q0
                if q0.__class__ is np.ndarray and q0.shape == self.robot.home.shape and q0.dtype is _F64  # type: ignore[union-attr]
                else None
            )
            if start is not None and (
                refine == "jacobian" or (q0 is None and refine == "none" and not restarts)
            ):
                error, angle, steps, explored, kept, ok, expected = solve_one(state, X, start, settings)
                if kept >= 0:  # else X or q0 is not finite: the general path says so
                    angles = angle if self.robot.task_space.uses_rotation else None
                    trusted = None if self.trust is None else expected
                    one = (error, ok, explored, steps, None, angles, STARTS[kept], trusted)
                    return IKSolution(q[0].copy(), x[0].copy(), *one)
        return self._solve(X, refine, settings, q0, restarts)

    def _solve(
        self, X: ArrayLike, refine: str, settings: Settings, q0: ArrayLike | None, restarts: int | None
    ) -> IKSolution:
        """:meth:`solve`'s general path: the targets and the warm starts checked, the compiled solve where
        it applies (``jacobian``, and one target without refinement), else the batch path."""
        Xv, single = self._targets(X)
        if q0 is not None:
            if refine != "jacobian":
                raise InvalidInput(f"q0 (a warm start) needs refine 'jacobian', got {refine!r}")
            Q0 = as_matrix(np.reshape(q0, (1, -1)) if single else q0, self.robot.n_joints, "q0")
            if len(Q0) != len(Xv):
                raise ShapeError(f"q0 must have one posture per target: {len(Q0)} rows for {len(Xv)} targets")
            return self._compiled(Xv, Q0, 1, settings, single)
        if restarts and refine != "jacobian":
            raise InvalidInput(f"restarts need refine 'jacobian', got {refine!r}")
        compiled = self._compiled_state(settings[6]) is not None
        if restarts or (compiled and (refine == "jacobian" or (refine == "none" and single))):
            return self._compiled(Xv, np.empty((0, self.robot.n_joints)), 0, settings, single)
        return self._batch(Xv, refine, settings, single)

    def solve_path(
        self,
        X: ArrayLike,
        q0: ArrayLike | None = None,
        tol: float = 1e-4,
        max_steps: int | None = None,
        angle_tol: float = DEFAULT_ANGLE_TOL,
        restarts: int | None = None,
        budget: int | None = None,
    ) -> IKSolution:
        """Postures along a path of targets, each refined (``jacobian``) from the previous one's answer
        first: the motion a robot following the path makes, not each target's own best start.

        A target the previous answer does not reach is refined from the other starts of :meth:`solve`
        (``start`` says which answer was kept, per target); where none reaches it, the answer stays the
        one refined from the previous answer, on its branch.

        Args:
            X: the targets in order (N, k): task vectors.
            q0: the posture the path starts from (n,) [m, rad] (None: the first target from the map).
            tol: the position error [m] that counts as reached, > 0.
            max_steps: the most steps per start (None: 100).
            angle_tol: the angle error [rad] that counts as reached, > 0 (with orientation).
            restarts: random restarts at most where the other starts fail (:meth:`solve`).
            budget: the most steps per target over all its starts (:meth:`solve`).

        Returns:
            The solution in the batch form.
        """
        settings = self._settings("jacobian", tol, max_steps, angle_tol, restarts, budget)
        Xv = as_matrix(X, self.robot.n_task, "X")
        Q0 = (
            np.empty((0, self.robot.n_joints))
            if q0 is None
            else as_matrix(np.reshape(q0, (1, -1)), self.robot.n_joints, "q0")
        )
        return self._compiled(Xv, Q0, 2, settings, False)

    def _settings(
        self,
        refine: str,
        tol: float,
        max_steps: int | None,
        angle_tol: float,
        restarts: int | None,
        budget: int | None,
    ) -> Settings:
        """The checked settings of a solve (:data:`~gbds.ik._solve_kernel.Settings`), remembered per
        argument values (a repeated call checks nothing)."""
        key = (refine, tol, max_steps, angle_tol, restarts, budget)
        try:
            return self._checked[key]
        except (KeyError, TypeError):  # new values, or unhashable ones (refused below)
            pass
        if not isinstance(refine, str) or refine not in REFINE_MODES:
            raise InvalidInput(f"refine must be one of {', '.join(REFINE_MODES)}, got {refine!r}")
        tol = positive_float(tol, "tol", "m")
        angle_tol = positive_float(angle_tol, "angle_tol", "rad")
        steps_max = DEFAULT_STEPS[refine] if max_steps is None else as_int(max_steps, "max_steps", minimum=0)
        tries = DEFAULT_RESTARTS if restarts is None else as_int(restarts, "restarts", minimum=0)
        steps_all = DEFAULT_BUDGET if budget is None else as_int(budget, "budget", minimum=0)
        settings = (
            tol,
            angle_tol,
            steps_max,
            DLS_DAMPING,
            DEFAULT_MAX_JOINT_STEP,
            refine != "none",
            tries if refine == "jacobian" else 0,
            steps_all,
        )
        if self._state is not None and len(self._restarts) < settings[6]:
            self._state = None  # made again with more random postures
        if len(self._checked) < 64 and all(type(v) in (str, float, int, type(None)) for v in key):
            self._checked[key] = settings
        return settings

    def _batch(self, Xv: FloatArray, refine: str, settings: Settings, single: bool) -> IKSolution:
        """Every target from the map's answer, the batch path (queries in voxel order, refinement by
        :func:`~gbds.ik.dls.dls_batch` or :func:`~gbds.ik.feedback.feedback_refine`)."""
        tol, angle_tol, steps_max = settings[:3]
        Q = self.robot.clip(self._predict(Xv))
        steps: IntArray = np.zeros(len(Xv), dtype=np.int64)
        starts: IntArray = np.full(len(Xv), START_MAP)
        if self.checker is not None:
            if refine == "feedback":
                raise InvalidInput(
                    "refine 'feedback' does not check its probes for collisions: use 'jacobian' or 'none' "
                    f"with the collision checks of {self.source or 'this learned inverse'}"
                )
            Q = free_start(self.checker, Q)
        if refine == "feedback":
            settings_fb = (DLS_DAMPING, DEFAULT_MAX_JOINT_STEP, angle_tol)
            Q, steps = feedback_refine(self.robot, Xv, Q, tol, steps_max, *settings_fb, predict=self._predict)
        elif refine == "jacobian":
            Q, steps, starts = self._jacobian(Xv, Q, (tol, angle_tol), steps_max)
        return self._solution(Xv, Q, steps, (tol, angle_tol), single, starts)

    def _compiled_state(self, restarts: int) -> SolverState | None:
        """The state of :mod:`gbds.ik._solve_kernel`, made once per solver (again for more random
        postures than it holds); None where the compiled path does not apply (a learner without the local
        linear map's kernel arrays, or collision checks). It keeps the map's arrays as they are now: a map
        that learns on afterwards needs a new solver."""
        if (
            self._state is None
            and self.checker is None
            and callable(getattr(self.learner, "kernel_arrays", None))
        ):
            if len(self._restarts) < max(restarts, DEFAULT_RESTARTS):  # every target gets the same
                self._restarts = self.robot.sample(max(restarts, DEFAULT_RESTARTS), RESTART_SEED)
            trust = None if self.trust is None else self.trust.kernel_arrays(self.learner)
            self._state = solver_state(
                self.robot, self.learner.kernel_arrays(), self.region, self._restarts, self._one[2:], trust
            )
        return self._state

    def _compiled(
        self, Xv: FloatArray, Q0: FloatArray, mode: int, settings: Settings, single: bool
    ) -> IKSolution:
        """:func:`~gbds.ik._solve_kernel.solve_rows` on the targets: mode 0 cold, 1 from Q0's rows, 2 a
        path (from Q0[0] if given)."""
        state = self._compiled_state(settings[6])
        if state is None:
            raise InvalidInput(
                "warm starts, paths and restarts need a learned map with compiled queries (a local linear "
                f"map) and no collision checks; {self.source or 'this learned inverse'} has "
                + ("collision checks" if self.checker is not None else type(self.learner).__name__)
            )
        N, n = len(Xv), self.robot.n_joints
        out = (
            np.empty((N, n)),
            np.empty((N, self.robot.n_task)),
            np.empty(N),
            np.empty(N),
            np.empty(N, np.int64),
            np.empty(N, np.bool_),
            np.empty(N, np.int64),
            np.empty(N),
        )
        solve_rows(state, np.ascontiguousarray(Xv), np.ascontiguousarray(Q0), mode, settings, out)
        Q, positions, _, _, steps, explored, starts, expected_all = out
        expected = None if self.trust is None else expected_all
        # the errors of the task vectors the kernel returns (its own differ from them by 1e-16)
        error, angles = self.robot.task_space.errors(positions, Xv)
        ok = reached(error, angles, settings[0], settings[1])
        if single:
            return IKSolution(
                Q[0],
                positions[0],
                float(error[0]),
                bool(ok[0]),
                bool(explored[0]),
                int(steps[0]),
                None,
                None if angles is None else float(angles[0]),
                STARTS[starts[0]],
                None if expected is None else float(expected[0]),
            )
        return IKSolution(
            Q, positions, error, ok, explored, steps, None, angles, np.asarray(STARTS)[starts], expected
        )

    def _jacobian(
        self, X: FloatArray, Q: FloatArray, tolerances: tuple[float, float], max_steps: int
    ) -> tuple[FloatArray, IntArray, IntArray]:
        """Damped least squares from the map's answers; the targets it leaves unreached tried again from
        the home posture (the steps of both counted), the closer posture kept, and its start.

        From a map answer far off (where the map is least accurate) the refinement can end in a local
        minimum that the home posture avoids: on COMAN 6 of 10^4 targets, 4 of which home then reaches
        (docs/ik.md). Of two postures, the one reached is kept, else the closer: in position, or for a task
        space with orientation in the scaled distance sqrt(|dp|^2 + (s angle)^2).
        """
        Q, ok, err, steps = self._dls(X, Q, tolerances, max_steps)
        starts: IntArray = np.full(len(X), START_MAP)
        todo = np.flatnonzero(~ok)
        if todo.size:
            home = np.tile(self.robot.home, (todo.size, 1))
            Qh, okh, eh, sh = self._dls(X[todo], home, tolerances, max_steps)
            steps[todo] += sh
            better = okh | (eh < err[todo])
            Q[todo[better]] = Qh[better]
            starts[todo[better]] = START_HOME
        return Q, steps, starts

    def _dls(
        self, X: FloatArray, Q: FloatArray, tolerances: tuple[float, float], max_steps: int
    ) -> tuple[FloatArray, NDArray[np.bool_], FloatArray, IntArray]:
        """:func:`~gbds.ik.dls.dls_batch`; with collision checks, its steps cut before each contact.

        Returns:
            The postures, whether each is reached, its distance to the target (the position error [m],
            with orientation the scaled distance) and the steps taken.
        """
        tol, angle_tol = tolerances
        if self.checker is None:
            found = dls_batch(self.robot, X, Q, tol=tol, max_steps=max_steps, angle_tol=angle_tol)
            Q, steps, position, angle = found.q, found.steps, found.error, found.angle_error
        else:
            Q, steps = free_dls(self.checker, X, Q, tol, max_steps, angle_tol)
            position, angle = self.robot.task_space.errors(self.robot.fk_batch(Q), X)
        ok = reached(position, angle, tol, angle_tol)
        if angle is None:
            return Q, ok, position, steps
        return Q, ok, np.hypot(position, self.robot.orientation_scale * angle), steps

    def _predict(self, X: FloatArray) -> FloatArray:
        """g(X), the queries taken in voxel order: each row's answer is the same, but neighbouring queries
        then read neighbouring prototypes, which keeps a large map's memory traffic down (docs/ik.md)."""
        order = np.lexsort(np.floor(X / self.region.cell).T)
        Q = np.empty((len(X), self.robot.n_joints))
        Q[order] = self.learner.predict_batch(X[order])
        return Q

    def _solution(
        self,
        X: FloatArray,
        Q: FloatArray,
        steps: IntArray,
        tolerances: tuple[float, float],
        single: bool,
        starts: IntArray,
        explored: NDArray[np.bool_] | None = None,
    ) -> IKSolution:
        position = self.robot.fk_batch(Q)
        error, angle = self.robot.task_space.errors(position, X)
        ok = reached(error, angle, *tolerances)
        if explored is None:
            explored = self._explored(X)
        start = np.asarray(STARTS)[starts]
        expected = self._expected(X)
        free = None if self.checker is None else ~self.checker.in_collision_batch(Q)
        if single:
            return IKSolution(
                Q[0],
                position[0],
                float(error[0]),
                bool(ok[0]),
                bool(explored[0]),
                int(steps[0]),
                None if free is None else bool(free[0]),
                None if angle is None else float(angle[0]),
                str(start[0]),
                None if expected is None else float(expected[0]),
            )
        return IKSolution(Q, position, error, ok, explored, steps, free, angle, start, expected)

    def _targets(self, X: ArrayLike) -> tuple[FloatArray, bool]:
        """X as finite (N, k) rows, and whether it was one target (k,)."""
        k = self.robot.n_task
        if X.__class__ is np.ndarray and X.shape == (k,) and X.dtype == np.float64 and np.isfinite(X).all():  # type: ignore[union-attr]
            return X.reshape(1, k), True  # type: ignore[union-attr]
        names = self._coordinates()
        try:
            ndim = np.ndim(X)
        except ValueError:
            raise ShapeError(
                f"X must be a target ({k},) or targets (N, {k}) ({names}), rows of equal length"
            ) from None
        if ndim == 1:
            return as_vector(X, k, "X")[None, :], True
        if ndim != 2:
            raise ShapeError(
                f"X must be a target ({k},) or targets (N, {k}) ({names}), got shape {np.shape(X)}"
            )
        return as_matrix(X, k, "X"), False

    def _coordinates(self) -> str:
        """The names of a target's coordinates, for messages: ``x, y, z [m]`` or with ``rx, ry, rz``."""
        return ", ".join(self.robot.task_space.coordinate_names) + " [m]"

    def __repr__(self) -> str:
        where = f" from {self.source}" if self.source is not None else ""
        return f"LearnedIK({self.robot.name}, {self.robot.n_joints} joints, {self.region!r}{where})"
