"""Reaching errors of a learned inverse estimate, noise off: e_i = ||FK(clip(g(x*_i))) - x*_i|| [m]."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from gbds._typing import FloatArray
from gbds._validation import as_matrix
from gbds.learning.model import InverseModel
from gbds.robot.model import Robot
from gbds.runs.evaluation import reaching_errors

__all__ = ["Evaluation", "evaluate_model"]


@dataclass(frozen=True)
class Evaluation:
    """Reaching errors on one target set: per target [m] and summaries.

    Attributes:
        name: the target set's name.
        targets: the targets x* (N, k) [m].
        errors: the reaching error e_i (N,) [m] of each target.
        samples: the samples the evaluated learner had seen (None: unknown).
    """

    name: str
    targets: FloatArray
    errors: FloatArray
    samples: int | None = None

    def summary(self) -> dict[str, Any]:
        """The summary of the errors.

        Returns:
            ``targets`` (the set's name), ``samples``, ``n_targets`` and the mean, median and max error
            (``mean_error_m``, ``median_error_m``, ``max_error_m``) [m].
        """
        e = self.errors
        return {
            "targets": self.name,
            "samples": self.samples,
            "n_targets": int(e.size),
            "mean_error_m": float(e.mean()),
            "median_error_m": float(np.median(e)),
            "max_error_m": float(e.max()),
        }

    def per_target(self) -> list[dict[str, Any]]:
        """The error of each target.

        Returns:
            One ``{"target": x* [m], "error_m": e [m]}`` per target, in the set's order.
        """
        return [
            {"target": t.tolist(), "error_m": float(err)}
            for t, err in zip(self.targets, self.errors, strict=True)
        ]


def evaluate_model(
    robot: Robot,
    model: InverseModel,
    targets: ArrayLike,
    name: str | Path = "targets",
    samples: int | None = None,
) -> Evaluation:
    """The reaching errors of an inverse estimate g on a target set, noise off.

    Args:
        robot: the robot (FK and joint limits).
        model: the inverse estimate g(x*).
        targets: the targets x* (N, k) [m].
        name: the target set's name (a path is kept as text).
        samples: the samples the model had seen, for the record.

    Returns:
        The :class:`Evaluation`.
    """
    X = as_matrix(targets, robot.n_task, "targets")
    return Evaluation(str(name), X, reaching_errors(robot, model, X), samples)
