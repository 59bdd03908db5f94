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

__all__ = ["Evaluation", "evaluate_model", "reaching_errors"]


def reaching_errors(robot: Robot, model: InverseModel, targets: ArrayLike) -> FloatArray:
    """Per-target reaching error (N,) [m] of ``model`` on ``targets`` (N, k)."""
    X = as_matrix(targets, robot.n_task, "targets")
    Q = robot.clip(model.predict_batch(X))
    return np.asarray(np.linalg.norm(robot.fk_batch(Q) - X, axis=1))


@dataclass(frozen=True)
class Evaluation:
    """Reaching errors on one target set: per target [m] and summaries."""

    name: str
    targets: FloatArray
    errors: FloatArray
    samples: int | None = None

    def summary(self) -> dict[str, Any]:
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
    """An :class:`Evaluation` of ``model`` on ``targets`` (N, k)."""
    X = as_matrix(targets, robot.n_task, "targets")
    return Evaluation(str(name), X, reaching_errors(robot, model, X), samples)
