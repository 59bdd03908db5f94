"""Reaching errors of a learned inverse estimate, noise off: e_i = ||FK(clip(g(x*_i))) - x*_i|| [m] of the
position part, and for a task space with orientation the angle errors [deg]."""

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
from gbds.runs.evaluation import error_summary, reaching_errors_and_angles

__all__ = ["Evaluation", "evaluate_model"]


@dataclass(frozen=True)
class Evaluation:
    """Reaching errors on one target set: per target [m] (and [rad]) and summaries.

    Attributes:
        name: the target set's name.
        targets: the targets x* (N, k) [m].
        errors: the reaching error e_i (N,) [m] of each target's position.
        samples: the samples the evaluated learner had seen (None: unknown).
        angles: the angle error (N,) [rad] of each target's orientation (None: a task space without).
    """

    name: str
    targets: FloatArray
    errors: FloatArray
    samples: int | None = None
    angles: FloatArray | None = None

    def summary(self) -> dict[str, Any]:
        """The summary of the errors.

        Returns:
            ``targets`` (the set's name), ``samples``, ``n_targets`` and the mean, median and max error
            (``mean_error_m``, ``median_error_m``, ``max_error_m``) [m]; with orientation also
            ``mean_angle_error_deg``, ``median_angle_error_deg``, ``max_angle_error_deg`` [deg].
        """
        return {
            "targets": self.name,
            "samples": self.samples,
            "n_targets": int(self.errors.size),
            **error_summary(self.errors, self.angles),
        }

    def per_target(self) -> list[dict[str, Any]]:
        """The error of each target.

        Returns:
            One ``{"target": x* [m], "error_m": e [m]}`` per target, in the set's order, with
            ``angle_error_deg`` [deg] for a task space with orientation.
        """
        rows: list[dict[str, Any]] = [
            {"target": t.tolist(), "error_m": float(err)}
            for t, err in zip(self.targets, self.errors, strict=True)
        ]
        if self.angles is not None:
            for row, angle in zip(rows, np.degrees(self.angles), strict=True):
                row["angle_error_deg"] = float(angle)
        return rows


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
    errors, angles = reaching_errors_and_angles(robot, model, X)
    return Evaluation(str(name), X, errors, samples, angles)
