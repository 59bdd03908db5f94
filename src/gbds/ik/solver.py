"""The learned inverse as a tool: postures from a run's (or a model file's) learned map, refined or not.

:class:`LearnedIK` holds a robot, its learned map g (a :class:`~gbds.learning.local_linear_map.
LocalLinearMap` or any learner with ``predict_batch``) and the region the run explored. ``solve`` answers
one target or a batch, with one of three refinements:

- ``"none"``: the map's answer clip(g(x*)) (0 steps);
- ``"feedback"``: model-free, with the map and the robot as a black box (command q, observe
  x = FK(q)): steps q_{i+1} = clip(q_i + a S (x* - x_i)) along the map's slope S = dg/dx at the reached
  x_0, corrected by the steps observed, with a per-target step size a (default 20 steps); for a learner
  without ``slopes_batch``, target shifting x*_{i+1} = x*_i + (x* - x_i), q_{i+1} = clip(g(x*_{i+1}));
  the best posture seen is kept;
- ``"jacobian"``: damped least squares (:func:`~gbds.ik.dls.dls_batch`) from the map's answer
  (default 100 steps).

A target out of reach ends at the closest posture found, with ``reached`` False.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._state import part
from gbds._typing import FloatArray, IntArray
from gbds._validation import as_int, as_matrix, as_vector, positive_float
from gbds.exceptions import InvalidInput, ShapeError
from gbds.ik.dls import dls_batch
from gbds.ik.region import DEFAULT_CELL, ExploredRegion
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.robot.model import Robot
from gbds.runs.copies import load_run_robot
from gbds.runs.folder import RunFolder

__all__ = ["DEFAULT_STEPS", "REFINE_MODES", "IKSolution", "LearnedIK"]

#: The refinements of :meth:`LearnedIK.solve`.
REFINE_MODES = ("none", "feedback", "jacobian")
#: Their default step budgets.
DEFAULT_STEPS = {"none": 0, "feedback": 20, "jacobian": 100}


@dataclass(frozen=True)
class IKSolution:
    """The answer of :meth:`LearnedIK.solve`: per target (batch form) or for one target (single form).

    Attributes:
        q: the postures (N, n) or (n,) [m, rad], within the joint limits.
        position: where they put the end-effector, FK(q) (N, k) or (k,) [m].
        error: |FK(q) - x*| (N,) or a float [m].
        reached: error <= tol, (N,) bool or a bool.
        explored: whether the target lies in the explored region, (N,) bool or a bool.
        steps: the refinement steps taken, (N,) int or an int.
    """

    q: FloatArray
    position: FloatArray
    error: Any
    reached: Any
    explored: Any
    steps: Any


class LearnedIK:
    """A robot's learned inverse kinematics, with the region it was learned on.

    Args:
        robot: the robot the map was learned on.
        learner: the learned map g: task positions (N, k) [m] -> postures (N, n) through
            ``predict_batch``.
        region: the explored region (its k the robot's task dimension).
        source: where it came from (a run folder or a model file), for messages.
    """

    def __init__(
        self, robot: Robot, learner: Any, region: ExploredRegion, source: str | Path | None = None
    ) -> None:
        if not callable(getattr(learner, "predict_batch", None)):
            raise InvalidInput(f"learner must offer predict_batch(X), got {type(learner).__name__}")
        for what, mine, theirs in (
            ("task dimension", robot.n_task, getattr(learner, "n_task", robot.n_task)),
            ("number of joints", robot.n_joints, getattr(learner, "n_joints", robot.n_joints)),
            ("region's task dimension", robot.n_task, region.k),
        ):
            if mine != theirs:
                raise InvalidInput(
                    f"the learner does not fit the robot {robot.name}: {what} {theirs}, not {mine}"
                )
        self.robot = robot
        self.learner = learner
        self.region = region
        self.source = source

    @classmethod
    def from_run(cls, run_dir: str | Path, at: int | None = None) -> LearnedIK:
        """The learned map of a run folder, as checkpointed.

        Args:
            run_dir: the run folder.
            at: the checkpoint's sample count (None: the last checkpoint).

        Returns:
            The learner of that checkpoint, the run's robot (from its own copies) and the region its
            samples' positions x visited up to then (cell 0.1 m).
        """
        n = None if at is None else as_int(at, "at", minimum=0)
        with RunFolder.open(run_dir) as run:
            state = run.checkpoint(n)
            n = run.checkpoints[-1] if n is None else n
            learner = LocalLinearMap.from_state(part(state, "learner."))
            robot = load_run_robot(run)
            x = run.samples(stop=n)["x"] if n > 0 else np.empty((0, robot.n_task))
            region = ExploredRegion.from_points(x, DEFAULT_CELL)
            return cls(robot, learner, region, source=run.path)

    @classmethod
    def from_file(cls, path: str | Path, robot: Robot | None = None) -> LearnedIK:
        """A learned inverse exported with :meth:`save`, read and checked by
        :func:`gbds.ik.model_file.read_parts` (which never imports this module: no import cycle).

        Args:
            path: the model file (.npz).
            robot: the robot to use it with (checked against the file's); None: rebuilt from the file.

        Returns:
            The learned inverse, its ``source`` the file.
        """
        from gbds.ik.model_file import read_parts

        parts = read_parts(path, robot)
        return cls(parts.robot, parts.learner, parts.region, source=parts.source)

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
            X: one target (k,) or several (N, k) [m].

        Returns:
            A bool, or a bool array (N,).
        """
        Xv, single = self._targets(X)
        inside = self.region.contains(Xv)
        return bool(inside[0]) if single else inside

    def solve(
        self, X: ArrayLike, refine: str = "none", tol: float = 1e-4, max_steps: int | None = None
    ) -> IKSolution:
        """Postures that put the end-effector at the targets.

        Args:
            X: one target (k,) or several (N, k) [m].
            refine: ``"none"``, ``"feedback"`` or ``"jacobian"`` (see the module).
            tol: the error [m] that counts as reached, > 0 (refinement stops there).
            max_steps: the most refinement steps (None: 20 for feedback, 100 for jacobian).

        Returns:
            The solution, in the single form for one target and the batch form for several.
        """
        if not isinstance(refine, str) or refine not in REFINE_MODES:
            raise InvalidInput(f"refine must be one of {', '.join(REFINE_MODES)}, got {refine!r}")
        tol = positive_float(tol, "tol", "m")
        steps_max = DEFAULT_STEPS[refine] if max_steps is None else as_int(max_steps, "max_steps", minimum=0)
        Xv, single = self._targets(X)
        Q = self.robot.clip(self.learner.predict_batch(Xv))
        steps: IntArray = np.zeros(len(Xv), dtype=np.int64)
        if refine == "feedback":
            Q, steps = self._feedback(Xv, Q, tol, steps_max)
        elif refine == "jacobian":
            Q, _, steps = dls_batch(self.robot, Xv, Q, tol=tol, max_steps=steps_max)
        return self._solution(Xv, Q, steps, tol, single)

    def _feedback(
        self, X: FloatArray, Q: FloatArray, tol: float, max_steps: int
    ) -> tuple[FloatArray, IntArray]:
        """Model-free refinement: steps along the map's own slopes (target shifting without them).

        q_{i+1} = clip(q_i + a S_i (x* - x_i)), S_0 the map's slope dg/dx (``slopes_batch``) at the reached
        x_0 = FK(q_0), then corrected by each observed step (dq, dx) (Broyden's secant update of an
        inverse, S += (dq - S dx) dx^T / |dx|^2); a step that does not bring a target closer is not taken
        and halves that target's a (doubled back up to 1 after one that does): no row's error grows.
        """
        slopes = getattr(self.learner, "slopes_batch", None)
        if not callable(slopes):
            return self._shifting(X, Q, tol, max_steps)
        best_q = Q.copy()
        observed = self.robot.fk_batch(Q)
        best = np.linalg.norm(observed - X, axis=1)
        gain = np.ones(len(X))
        steps = np.zeros(len(X), dtype=np.int64)
        H = slopes(observed)
        for _ in range(max_steps):
            rows = np.flatnonzero(best > tol)
            if rows.size == 0:
                break
            Hr = H[rows]
            dq = np.einsum("rij,rj->ri", Hr, X[rows] - observed[rows])
            q = self.robot.clip(best_q[rows] + gain[rows, None] * dq)
            x = self.robot.fk_batch(q)
            err = np.linalg.norm(x - X[rows], axis=1)
            steps[rows] += 1
            dqa = q - best_q[rows]
            dx = x - observed[rows]
            dd = np.einsum("rj,rj->r", dx, dx)
            ok = dd > 0.0
            res = dqa - np.einsum("rij,rj->ri", Hr, dx)
            Hr[ok] += np.einsum("ri,rj->rij", res[ok], dx[ok]) / dd[ok, None, None]
            H[rows] = Hr
            better = err < best[rows]
            took = rows[better]
            best_q[took], observed[took], best[took] = q[better], x[better], err[better]
            gain[took] = np.minimum(1.0, 2.0 * gain[took])
            gain[rows[~better]] *= 0.5
        return best_q, steps

    def _shifting(
        self, X: FloatArray, Q: FloatArray, tol: float, max_steps: int
    ) -> tuple[FloatArray, IntArray]:
        """Target shifting on the map and the robot as a black box, the best posture of each row kept."""
        best_q = Q.copy()
        observed = self.robot.fk_batch(Q)
        best = np.linalg.norm(observed - X, axis=1)
        shifted = X.copy()
        steps = np.zeros(len(X), dtype=np.int64)
        for _ in range(max_steps):
            rows = np.flatnonzero(best > tol)
            if rows.size == 0:
                break
            shifted[rows] += X[rows] - observed[rows]
            q = self.robot.clip(self.learner.predict_batch(shifted[rows]))
            observed[rows] = self.robot.fk_batch(q)
            err = np.linalg.norm(observed[rows] - X[rows], axis=1)
            steps[rows] += 1
            better = err < best[rows]
            best_q[rows[better]] = q[better]
            best[rows[better]] = err[better]
        return best_q, steps

    def _solution(
        self, X: FloatArray, Q: FloatArray, steps: IntArray, tol: float, single: bool
    ) -> IKSolution:
        position = self.robot.fk_batch(Q)
        error = np.linalg.norm(position - X, axis=1)
        reached: NDArray[np.bool_] = error <= tol
        explored = self.region.contains(X)
        if single:
            return IKSolution(
                Q[0], position[0], float(error[0]), bool(reached[0]), bool(explored[0]), int(steps[0])
            )
        return IKSolution(Q, position, error, reached, explored, steps)

    def _targets(self, X: ArrayLike) -> tuple[FloatArray, bool]:
        """X as finite (N, k) rows, and whether it was one target (k,)."""
        k = self.robot.n_task
        try:
            ndim = np.ndim(X)
        except ValueError:
            raise ShapeError(
                f"X must be a target ({k},) or targets (N, {k}) [m], rows of equal length"
            ) from None
        if ndim == 1:
            return as_vector(X, k, "X")[None, :], True
        if ndim != 2:
            raise ShapeError(f"X must be a target ({k},) or targets (N, {k}) [m], got shape {np.shape(X)}")
        return as_matrix(X, k, "X"), False

    def __repr__(self) -> str:
        where = f" from {self.source}" if self.source is not None else ""
        return f"LearnedIK({self.robot.name}, {self.robot.n_joints} joints, {self.region!r}{where})"
