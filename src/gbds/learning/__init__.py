"""The learning layer: the inverse estimate g(x*) (its interface and the local linear map), the
exploratory noise E_t(x*) w, and the sample weights w_dir * w_eff. It never sees the robot."""

from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import FastInverseModel, InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import sample_weight, unit_scale

__all__ = [
    "ExplorationNoise",
    "FastInverseModel",
    "InverseModel",
    "LocalLinearMap",
    "sample_weight",
    "unit_scale",
]
