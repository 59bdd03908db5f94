"""A run's configuration, and the one place where it becomes objects.

:class:`RunConfig` is everything that fixes a run (``config.json``). :func:`build` turns it into the
robot, the explorer, the learner and the evaluation target sets once; the loop, the viewer, the report and
the CLI take what was built. The exploratory noise is built by :func:`build_noise` when a run starts,
from the run's seed. Every default is the default of the component it configures (docs/protocol.md
says why each value): the dataclass reads them from the constructors' signatures, so a default is
written once.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from gbds._typing import FloatArray
from gbds.exceptions import CorruptRun, InvalidInput
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import Explorer
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.exploration.targets import load_targets
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import unit_scale
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec

__all__ = [
    "METHODS",
    "Components",
    "RunConfig",
    "build",
    "build_explorer",
    "build_learner",
    "build_noise",
    "build_robot",
    "method_names",
]


def _default(component: Callable[..., Any], name: str) -> Any:
    """The default of ``component``'s parameter ``name``: the one place that default is written."""
    return inspect.signature(component).parameters[name].default


@dataclass
class RunConfig:
    """Everything that fixes a run (written to ``config.json``). Units: [m], [rad]; see docs/protocol.md.

    The learner, noise, weight and explorer fields default to their components' defaults.
    """

    robot: dict[str, Any] = field(default_factory=lambda: {"spec": "coman"})
    method: str = "ds"
    samples: int = 100_000
    seed: int = 0
    #: Goal Babbling's target set (a name or a file); also the evaluation set of the learning curve.
    targets: str = "grid45"
    eval_targets: list[str] = field(default_factory=lambda: ["grid45"])
    eval_every: int = 10_000
    #: Sample counts whose learner state is kept for ``gbds evaluate --at``; the final state always is.
    keep: list[int] = field(default_factory=list)
    checkpoint_every: int = 10_000
    # the learner, the local linear map: radius d [m] and learning rate eta
    radius: float = _default(LocalLinearMap, "radius")
    learning_rate: float = _default(LocalLinearMap, "learning_rate")
    # the exploratory noise E_t(x*) w
    sigma: float = _default(ExplorationNoise, "sigma")
    sigma_delta: float = _default(ExplorationNoise, "sigma_delta")
    noise_scale: float = _default(ExplorationNoise, "scale")
    noise_weights: list[float] | None = None
    # the sample weights w_dir * w_eff
    eff_max: float = 1.0
    prismatic_scale: float = _default(unit_scale, "prismatic")
    # the explorers
    steps: int = _default(GoalBabbling, "steps")
    p_home: float = _default(GoalBabbling, "p_home")
    step_width: float = _default(DirectionSampling, "step_width")
    home_period: int = _default(DirectionSampling, "home_period")
    # active Direction Sampling
    cell: float = _default(ActiveDirectionSampling, "cell")
    p_random: float = _default(ActiveDirectionSampling, "p_random")
    max_tries: int = _default(ActiveDirectionSampling, "max_tries")
    transit_step: float = _default(ActiveDirectionSampling, "transit_step")

    def __post_init__(self) -> None:
        if self.samples < 1 or self.checkpoint_every < 1 or self.eval_every < 1:
            raise InvalidInput("samples, checkpoint_every and eval_every must be >= 1")
        if self.method not in METHODS:
            raise InvalidInput(f"unknown method {self.method!r}; valid: {', '.join(method_names())}")

    def to_json(self) -> dict[str, Any]:
        """The config as ``config.json`` holds it.

        Returns:
            A JSON-ready dict of every field.
        """
        return asdict(self)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> RunConfig:
        """The config a ``config.json`` holds.

        Args:
            data: the JSON object; the keys a run folder adds (``gbds_version``, ``explorer``,
                ``resolved``) are ignored.

        Returns:
            The config.
        """
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known - {"gbds_version", "explorer", "resolved"}
        if unknown:
            raise CorruptRun(f"config.json has unknown keys {sorted(unknown)}")
        return cls(**{k: v for k, v in data.items() if k in known})


def method_names() -> list[str]:
    """The exploration methods' names, as ``--method`` takes them.

    Returns:
        The sorted names.
    """
    return sorted(METHODS)


def build_robot(config: RunConfig) -> Robot:
    """The run's robot, from ``config.robot`` (``load_robot``'s keyword arguments).

    Args:
        config: the run's config.

    Returns:
        The loaded robot.
    """
    return load_robot_spec(config.robot)


def _goal_babbling(config: RunConfig, robot: Robot, targets: _Targets) -> Explorer:
    return GoalBabbling(targets(config.targets), steps=config.steps, p_home=config.p_home)


def _direction_sampling(config: RunConfig, robot: Robot, targets: _Targets) -> Explorer:
    return DirectionSampling(step_width=config.step_width, home_period=config.home_period)


def _active_direction_sampling(config: RunConfig, robot: Robot, targets: _Targets) -> Explorer:
    return ActiveDirectionSampling(
        step_width=config.step_width,
        home_period=config.home_period,
        cell=config.cell,
        p_random=config.p_random,
        max_tries=config.max_tries,
        transit_step=config.transit_step,
    )


class _Targets:
    """Target sets of one robot by name or file, each loaded once (Goal Babbling's targets are usually
    the learning curve's too)."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self._loaded: dict[str, FloatArray] = {}

    def __call__(self, spec: str) -> FloatArray:
        if spec not in self._loaded:
            self._loaded[spec] = load_targets(spec, self.robot.home_position, self.robot.n_task)
        return self._loaded[spec]


#: Exploration methods by their CLI name: each builds its explorer from a config and a robot.
METHODS: dict[str, Callable[[RunConfig, Robot, _Targets], Explorer]] = {
    "gb": _goal_babbling,
    "ds": _direction_sampling,
    "active": _active_direction_sampling,
}


def build_explorer(config: RunConfig, robot: Robot) -> Explorer:
    """The explorer of ``config.method`` for ``robot``, not yet started.

    Args:
        config: the run's config.
        robot: the run's robot (Goal Babbling's named target sets are placed around its home position).

    Returns:
        A fresh explorer.
    """
    return METHODS[config.method](config, robot, _Targets(robot))


def build_learner(config: RunConfig, robot: Robot) -> LocalLinearMap:
    """The run's learner: a local linear map that starts as g(x*) = q_home.

    Args:
        config: the run's config (radius d [m], learning rate eta).
        robot: the run's robot (its home posture q_home and task dimension k).

    Returns:
        A learner without prototypes.
    """
    return LocalLinearMap(robot.home, robot.n_task, radius=config.radius, learning_rate=config.learning_rate)


def build_noise(config: RunConfig, robot: Robot, rng: np.random.Generator) -> ExplorationNoise:
    """The exploratory noise E_t(x*) w of a run, centred on the home position.

    Args:
        config: the run's config (sigma, sigma_delta, noise scale [m], noise weights w (n,)).
        robot: the run's robot (joint count, task dimension, home position [m], joint limits).
        rng: the noise's random generator (the loop derives it from the run's seed).

    Returns:
        The noise.
    """
    return ExplorationNoise(
        robot.n_joints,
        robot.n_task,
        sigma=config.sigma,
        sigma_delta=config.sigma_delta,
        weights=config.noise_weights,
        centre=robot.home_position,
        scale=config.noise_scale,
        rng=rng,
        lower=robot.lower,
        upper=robot.upper,
    )


@dataclass
class Components:
    """What a run is made of, built once from its config and passed on.

    Attributes:
        config: the run's config.
        robot: the oracle.
        explorer: the explorer (fresh: the loop starts it).
        learner: the inverse estimate g(x*).
        eval_sets: the learning curve's target sets by name, each (N, k) [m].
        training_targets: Goal Babbling's targets (N, k) [m] (None for the other methods).
    """

    config: RunConfig
    robot: Robot
    explorer: Explorer
    learner: InverseModel
    eval_sets: dict[str, FloatArray]
    training_targets: FloatArray | None = None


def build(
    config: RunConfig,
    robot: Robot | None = None,
    explorer: Explorer | None = None,
    learner: InverseModel | None = None,
    eval_sets: Mapping[str, FloatArray] | None = None,
) -> Components:
    """Everything ``config`` describes, built once; what is given is taken as it is.

    Args:
        config: the run's config.
        robot: the robot, if already built (else it is loaded from ``config.robot``).
        explorer: an explorer to use instead of the one of ``config.method`` (any :class:`Explorer`).
        learner: a learner to use instead of the local linear map (any :class:`InverseModel`).
        eval_sets: the learning curve's target sets by name, each (N, k) [m], instead of
            ``config.eval_targets``.

    Returns:
        The components of the run.
    """
    robot = robot if robot is not None else build_robot(config)
    targets = _Targets(robot)
    return Components(
        config=config,
        robot=robot,
        explorer=explorer if explorer is not None else METHODS[config.method](config, robot, targets),
        learner=learner if learner is not None else build_learner(config, robot),
        eval_sets=dict(eval_sets) if eval_sets is not None else {n: targets(n) for n in config.eval_targets},
        training_targets=targets(config.targets) if config.method == "gb" else None,
    )
