"""The analysis layer: what a robot reached and discovered. Reaching errors, alpha shapes and their
Delaunay kernel, the motor-babbling ground truth, the report of a run, and its figures."""

from gbds.analysis.alpha_shape import AlphaShape, alpha_volume, hull_volume
from gbds.analysis.errors import Evaluation, evaluate_model
from gbds.analysis.ground_truth import TRUTH_SEED, ground_truth_cache, ground_truth_points, motor_babbling
from gbds.analysis.plots import new_figure, plot_learning_curve, plot_run, plot_workspace, save_figure
from gbds.analysis.report import analyse_run, evaluate_run, learner_at

__all__ = [
    "TRUTH_SEED",
    "AlphaShape",
    "Evaluation",
    "alpha_volume",
    "analyse_run",
    "evaluate_model",
    "evaluate_run",
    "ground_truth_cache",
    "ground_truth_points",
    "hull_volume",
    "learner_at",
    "motor_babbling",
    "new_figure",
    "plot_learning_curve",
    "plot_run",
    "plot_workspace",
    "save_figure",
]
