"""Direction Sampling (Rolf 2013; the paper's eqs. 1-2): targets advance by a step width eps along a
random direction, a new direction is drawn when the robot stops following it, and every
``home_period`` samples the home posture is the target, so that exploration does not drift."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from gbds._state import restore, rng_state, set_rng_state
from gbds._typing import FloatArray
from gbds._validation import as_int, positive_float
from gbds.exceptions import InvalidInput
from gbds.exploration._ds_kernels import DsArrays, ds_arrays, ds_observe, ds_propose
from gbds.exploration.kernel_explorer import ExplorerKernels, KernelExplorer

__all__ = ["DirectionSampling", "refuse_poses"]


def refuse_poses(k: int, limit: int, what: str) -> None:
    """Refuse a task space of more dimensions than a Direction Sampling variant steers in.

    Args:
        k: the task space's dimension.
        limit: the variant's largest.
        what: what the variant does by task space, for the message ("steers by cells of task space").

    Raises:
        InvalidInput: k > limit, naming the plain methods that take poses.
    """
    if k > limit:
        raise InvalidInput(
            f"{what} of at most {limit} dimensions, but the task space has k = {k}: use Direction Sampling "
            "('ds') or Goal Babbling ('gb') for poses"
        )


class DirectionSampling(KernelExplorer):
    """x*_t = x*_{t-1} + eps dx / ||dx|| (eq. 1); a new direction when
    (x*_t - x*_{t-1})^T (x_t - x_{t-1}) < 0 (eq. 2), continuing from the position reached.

    The algorithm is :mod:`gbds.exploration._ds_kernels`; its variants (active, learning progress) hold its
    arrays inside theirs and reuse its steps.

    Args:
        step_width: eps [m], the target step along a direction.
        home_period: every this many samples (from the first) the home posture q_home is commanded.
    """

    name = "ds"
    kernels: ClassVar[ExplorerKernels] = ExplorerKernels(ds_propose, ds_observe)

    def __init__(self, step_width: float = 0.05, home_period: int = 100) -> None:
        self.step_width = positive_float(step_width, "step_width", "m")
        self.home_period = as_int(home_period, "home_period", minimum=1)

    def initial_arrays(self, x_home: FloatArray) -> Any:
        """Every point at home, a new direction due.

        Args:
            x_home: the home position (k,) [m].

        Returns:
            The :class:`~gbds.exploration._ds_kernels.DsArrays`.
        """
        return ds_arrays(x_home, self.step_width, self.home_period)

    def walk(self) -> DsArrays:
        """Direction Sampling's own arrays: the explorer's, or their ``walk`` part in a variant's.

        Returns:
            The arrays, the explorer's own (not copies).
        """
        a = self._arrays
        walk: DsArrays = a if isinstance(a, DsArrays) else a.walk
        return walk

    def config(self) -> dict[str, Any]:
        """The parameters, for the run's ``config.json``.

        Returns:
            ``method``, ``step_width`` (eps) [m] and ``home_period``.
        """
        return {"method": self.name, "step_width": self.step_width, "home_period": self.home_period}

    def state(self) -> dict[str, NDArray[Any]]:
        """Everything needed to continue bit for bit.

        Returns:
            The sample count ``t``, the targets ``x_star`` and ``x_star_prev`` (k,) [m], the last position
            ``x_prev`` [m], the unit ``direction``, whether the next step starts a new one (``fresh``) and
            the generator's state (``rng``).
        """
        a = self.walk()
        return {
            "t": np.array(int(a.t[0])),
            "x_star": a.x_star.copy(),
            "x_star_prev": a.x_star_prev.copy(),
            "x_prev": a.x_prev.copy(),
            "direction": a.direction.copy(),
            "fresh": np.array(bool(a.fresh[0])),
            "rng": rng_state(self.rng),
        }

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        """Continue from a recorded state (after :meth:`start`).

        Args:
            state: what :meth:`state` returned.
        """
        a = self.walk()
        restore(a.t, np.reshape(state["t"], 1), "t")
        for name in ("x_star", "x_star_prev", "x_prev", "direction"):
            restore(getattr(a, name), state[name], name)
        restore(a.fresh, np.reshape(state["fresh"], 1), "fresh")
        set_rng_state(self.rng, state["rng"])
