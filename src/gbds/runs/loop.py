"""The sample loop: the explorer proposes x*, learner and noise give q, the robot gives x, the sample
is weighted and learned.

One sample's way: x*_t (explorer) -> q_t = clip(g(x*_t) + E_t(x*_t) * w) -> x_t = FK(q_t) ->
weight w_dir * w_eff -> learner update -> the explorer sees x_t. With collision checks
(``components.checker``) the command q*_t is not executed as it is: the robot moves along the joint-space
segment from its last posture q+_{t-1} towards q*_t and stops at the last collision-free posture
(:meth:`~gbds.robot.collision.CollisionChecker.last_free`); that posture is q+_t, x+_t = FK(q+_t), and
everything after (weight, learner, explorer, the sample's record) sees the outcome, the sample's event
carrying :data:`~gbds.exploration.explorer.EVENT_CUT` when the command was cut short. The loop's state
(learner, noise, explorer, the previous sample) is one flat dict of arrays, so that a run resumed from a
checkpoint goes on bit for bit; :mod:`gbds.runs.run` drives it into a run folder.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from gbds._state import nested, part
from gbds._typing import FloatArray
from gbds.exceptions import CorruptRun, GbdsWarning
from gbds.exploration.explorer import EVENT_CUT
from gbds.learning.model import FastInverseModel, InverseModel
from gbds.learning.weights import sample_weight, unit_scale
from gbds.robot.collision import CollisionChecker
from gbds.runs._compiled import CompiledPath
from gbds.runs.config import Components, build_noise
from gbds.runs.evaluation import error_summary, reaching_errors_and_angles
from gbds.runs.folder import SAMPLE_COLUMNS

__all__ = ["Loop", "Observer"]


class Observer(Protocol):
    """Something that watches a run (the live viewer): called with the samples since its last call."""

    def update(self, t: int, block: Mapping[str, NDArray[Any]]) -> None:
        """See the samples since the last call.

        Args:
            t: samples done so far.
            block: the new samples by column (q, x, x_star, weight, event); views valid during the call.
        """
        ...

    def close(self) -> None:
        """The run has ended (or failed): release what the observer holds."""
        ...


class Loop:
    """The state of one exploration, checkpointable as a flat dict of arrays.

    Args:
        components: what the run is made of (fresh: the loop starts the explorer, and seeds it and the
            noise from ``config.seed``).
        compiled: run the samples in compiled blocks when every part ships kernels
            (:mod:`gbds.runs._compiled`; the same samples bit for bit); False forces the generic loop,
            which any :class:`~gbds.exploration.explorer.Explorer` and
            :class:`~gbds.learning.model.InverseModel` take. With collision checks the loop is compiled
            only with a backend that ships kernels (:class:`~gbds.robot.collision.KernelChecker`).
    """

    def __init__(self, components: Components, compiled: bool = True) -> None:
        config, robot = components.config, components.robot
        self.config, self.robot = config, robot
        seeds = np.random.SeedSequence(config.seed).spawn(2)
        self.explorer = components.explorer
        self.explorer.start(robot.home_position.copy(), np.random.default_rng(seeds[0]))
        self.noise = build_noise(config, robot, np.random.default_rng(seeds[1]))
        self.learner = components.learner
        self.eval_sets = components.eval_sets
        self.checker = components.checker
        self.t = 0
        self.q_prev = robot.home.copy()
        self.q_from = robot.home.copy()
        self.x_prev = robot.home_position.copy()
        self.x_star_prev = robot.home_position.copy()
        self.evaluations: list[dict[str, Any]] = []
        self.compiled = compiled
        self._path: CompiledPath | None = None
        self._warned = False  # the loop said why it runs generic

    def state(self) -> dict[str, NDArray[Any]]:
        """The checkpoint: learner, noise and explorer state under their prefixes, and the loop's own.

        Returns:
            A flat dict of arrays.
        """
        out = nested("learner.", self.learner.state())
        out.update(nested("noise.", self.noise.state()))
        out.update(nested("explorer.", self.explorer.state()))
        out.update(
            {
                "loop.t": np.array(self.t),
                "loop.q_prev": self.q_prev,
                "loop.q_from": self.q_from,
                "loop.x_prev": self.x_prev,
                "loop.x_star_prev": self.x_star_prev,
            }
        )
        return out

    def set_state(self, state: Mapping[str, NDArray[Any]]) -> None:
        """Continue from a checkpoint that :meth:`state` wrote.

        Args:
            state: the checkpoint.
        """
        try:
            self.learner = type(self.learner).from_state(part(state, "learner."))
            self.noise.set_state(part(state, "noise."))
            self.explorer.set_state(part(state, "explorer."))
            self.t = int(state["loop.t"])
            self.q_prev = np.array(state["loop.q_prev"], dtype=np.float64)
            self.q_from = np.array(state["loop.q_from"], dtype=np.float64)
            self.x_prev = np.array(state["loop.x_prev"], dtype=np.float64)
            self.x_star_prev = np.array(state["loop.x_star_prev"], dtype=np.float64)
        except (KeyError, ValueError, TypeError) as exc:
            raise CorruptRun(f"checkpoint is incomplete or inconsistent: {exc}") from None

    def evaluate(self) -> dict[str, Any]:
        """One point of the learning curve: reaching errors (noise off) on each evaluation set.

        Returns:
            ``samples``, ``n_prototypes`` and mean / median / max error [m] (and angle error [deg] for a
            task space with orientation: :func:`~gbds.runs.evaluation.error_summary`); the first set's
            keys bare, the others' prefixed with the set's name.
        """
        entry: dict[str, Any] = {
            "samples": self.t,
            "n_prototypes": getattr(self.learner, "n_prototypes", None),
        }
        for name, targets in self.eval_sets.items():
            errors, angles = reaching_errors_and_angles(self.robot, self.learner, targets)
            prefix = "" if name == next(iter(self.eval_sets)) else f"{name}."
            entry.update(error_summary(errors, angles, prefix))
        return entry

    def compiled_path(self) -> CompiledPath | None:
        """The compiled path of this loop, compiled (or loaded from numba's cache) on first use.

        Returns:
            The path, or None when the loop runs generic (forced, or a part ships no kernels: said once,
            as a :class:`~gbds.exceptions.GbdsWarning` naming the part).
        """
        if not self.compiled:
            return None
        if self._path is None:
            reason = CompiledPath.unfit(self)
            if reason is not None:
                if not self._warned:
                    self._warned = True
                    warnings.warn(
                        f"exploring sample by sample in Python, a few times slower than compiled: {reason}",
                        GbdsWarning,
                        stacklevel=2,
                    )
                return None
            self._path = CompiledPath(self)
            self._path.run(_buffers(0, self.robot.n_joints, self.robot.n_task), 0, 0)
        return self._path

    def run(
        self,
        until: int,
        on_block: Callable[[int, dict[str, NDArray[Any]]], None],
        block: int,
        observer: Observer | None,
        observe_every: int,
    ) -> None:
        """Run samples ``self.t`` .. ``until`` - 1.

        Args:
            until: the sample count to stop at.
            on_block: called with (t, the block's sample columns) after each block of ``block`` samples
                (and the last, shorter one); the columns are not reused afterwards.
            block: samples per block.
            observer: watches the samples, every ``observe_every`` samples and at each block's end.
            observe_every: samples between the observer's calls.
        """
        path = self.compiled_path()
        fill = path.run if path is not None else self._generic_rows()
        n, k = self.robot.n_joints, self.robot.n_task
        while self.t < until:
            size = min(block, until - self.t)
            buf = _buffers(size, n, k)
            i = 0
            while i < size:
                stop = size if observer is None else min(size, i + observe_every)
                fill(buf, i, stop)
                if observer is not None:
                    observer.update(self.t, {c: v[i:stop] for c, v in buf.items()})
                i = stop
            on_block(self.t, buf)

    def _generic_rows(self) -> Callable[[dict[str, NDArray[Any]], int, int], None]:
        """What the compiled path's ``run`` does, one sample at a time through the parts' Python interfaces
        (the reference): a function that writes rows i0 .. i1 - 1 of a block's buffers."""
        robot, learner, noise, explorer = self.robot, self.learner, self.noise, self.explorer
        home = robot.home
        scale = unit_scale([j.type for j in robot.joints], self.config.prismatic_scale)
        eff_max = self.config.eff_max
        fk = robot.fk_unchecked
        # the loop's arrays are valid by construction: a learner's unchecked path is safe here
        predict_into: Callable[[FloatArray, FloatArray], FloatArray]
        if isinstance(learner, FastInverseModel):
            predict_into, update = learner.predict_into, learner.update_unchecked
        else:
            predict_into, update = _predict_into(learner), learner.update
        perturb = noise.perturb_into
        checker = self.checker

        def rows(buf: dict[str, NDArray[Any]], i0: int, i1: int) -> None:
            # the block's columns as locals: five dict lookups per sample add up over 10^6 samples
            Q, X, XS, W, E = (buf[c] for c in SAMPLE_COLUMNS)
            q_prev, q_from, x_prev, x_star_prev = self.q_prev, self.q_from, self.x_prev, self.x_star_prev
            for i in range(i0, i1):
                x_star, home_frac, event = explorer.propose()
                q = Q[i]
                if home_frac < 0.0:  # REACH: follow g(x*) and the noise
                    predict_into(x_star, q)
                    perturb(x_star, q)  # adds E_t(x*) w and clips to the joint limits
                    q_from = q
                else:
                    np.add(q_from, home_frac * (home - q_from), out=q)
                if checker is not None and _cut(checker, q_prev, q):
                    event |= EVENT_CUT
                x = fk(q)
                w = sample_weight(x_star, x_star_prev, x, x_prev, q, q_prev, scale, eff_max)
                update(x, q, w)
                explorer.observe(x)
                X[i] = x
                XS[i] = x_star
                W[i] = w
                E[i] = event
                q_prev, x_prev, x_star_prev = q, x, x_star
                self.t += 1
            # the block's rows are reused once it is stored: the loop state must not alias them
            self.q_prev, self.q_from = q_prev.copy(), q_from.copy()
            self.x_prev, self.x_star_prev = x_prev.copy(), np.array(x_star_prev, dtype=np.float64)

        return rows


def _cut(checker: CollisionChecker, q_prev: FloatArray, q: FloatArray) -> bool:
    """Replace the command ``q`` by the outcome q+ of moving there from ``q_prev``; whether it was cut.

    q_prev, the last outcome, is free: the segment's start needs no check. The run stores postures as
    float32, and the bisection's q+ may lie within 1e-7 rad of the contact, which rounding can cross
    (3 of 2x10^4 COMAN samples): q+ is kept as float32 rounds it, checked, and where that collides the
    robot stays at q_prev. A backend's cut kernel (:class:`~gbds.robot.collision.CollisionKernels`) does
    the same in the compiled loop.
    """
    q_plus, _, cut = checker.last_free_unchecked(q_prev, q)
    if cut:
        stored = q_plus.astype(np.float32).astype(np.float64)
        q[:] = q_prev if checker.in_collision_unchecked(stored) else stored  # q_from, a view of q, too
    return cut


def _predict_into(learner: InverseModel) -> Callable[[FloatArray, FloatArray], FloatArray]:
    def predict_into(x: FloatArray, out: FloatArray) -> FloatArray:
        out[:] = learner.predict(x)
        return out

    return predict_into


def _buffers(size: int, n: int, k: int) -> dict[str, NDArray[Any]]:
    return {
        "q": np.zeros((size, n)),
        "x": np.zeros((size, k)),
        "x_star": np.zeros((size, k)),
        "weight": np.zeros(size),
        "event": np.zeros(size, dtype=np.uint8),
    }
