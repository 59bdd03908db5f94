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
import warnings
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from gbds._typing import FloatArray
from gbds.exceptions import CorruptRun, GbdsWarning, InvalidInput
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import Explorer
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.exploration.progress import LearningProgress
from gbds.exploration.targets import load_targets
from gbds.learning.local_linear_map import LocalLinearMap, map_defaults
from gbds.learning.model import InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import unit_scale
from gbds.robot.collision import CollisionChecker
from gbds.robot.collision_matrix import CollisionMatrix
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec
from gbds.robot.task_space import TaskSpace
from gbds.runs.collisions import COLLISIONS, build_checker
from gbds.runs.fields import check_fields
from gbds.runs.sizes import bytes_per_sample, estimate_bytes

__all__ = [
    "COLLISIONS",
    "METHODS",
    "Components",
    "RunConfig",
    "build",
    "build_explorer",
    "build_learner",
    "build_noise",
    "build_robot",
    "bytes_per_sample",
    "estimate_bytes",
    "eval_target_names",
    "method_names",
]


def _default(component: Callable[..., Any], name: str) -> Any:
    """The default of ``component``'s parameter ``name``: the one place that default is written."""
    return inspect.signature(component).parameters[name].default


@dataclass
class RunConfig:
    """Everything that fixes a run (written to ``config.json``). Units: [m], [rad]; see docs/protocol.md.

    The learner, noise, weight and explorer fields default to their components' defaults. Each field is
    checked when the config is made (:mod:`gbds.runs.fields`): a wrong type or value raises
    :class:`~gbds.exceptions.InvalidInput` naming the field; ``robot`` may be given as a plain robot name
    or file (its ``spec``).
    """

    robot: dict[str, Any] = field(default_factory=lambda: {"spec": "coman"})
    method: str = "ds"
    samples: int = 100_000
    seed: int = 0
    #: Goal Babbling's target set (a name or a file); also its default evaluation set.
    targets: str = "grid45"
    #: The learning curve's target sets (names or files). None: Goal Babbling's training targets for
    #: Goal Babbling; grid45 for the other methods when the task space is 3-D, else none.
    eval_targets: list[str] | None = None
    eval_every: int = 10_000
    #: Sample counts whose learner state is kept for ``gbds evaluate --at``; the final state always is.
    keep: list[int] = field(default_factory=list)
    checkpoint_every: int = 10_000
    # the learner, the local linear map: radius d [m] and learning rate eta
    #: None: the map's default for the robot's task space
    #: (:func:`~gbds.learning.local_linear_map.map_defaults`), resolved when the config is made, so that
    #: ``config.json`` always holds the number.
    radius: float | None = None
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
    # learning-progress goal exploration
    max_goals: int = _default(LearningProgress, "max_goals")
    progress_window: int = _default(LearningProgress, "progress_window")
    p_any_region: float = _default(LearningProgress, "p_any_region")
    goal_margin: float = _default(LearningProgress, "goal_margin")
    #: Collision checks of each command (docs/collisions.md): one of :data:`COLLISIONS`. "none" keeps the
    #: paper's protocol, which ignores collisions.
    collisions: str = COLLISIONS[0]
    #: The obstacles file of collisions "all" (its obstacles and its floor; the run keeps a copy).
    obstacles: str | None = None

    def __post_init__(self) -> None:
        types = {f.name: str(f.type) for f in fields(self)}
        for name, value in check_fields({n: getattr(self, n) for n in types}, types).items():
            setattr(self, name, value)
        if self.method not in METHODS:
            raise InvalidInput(f"unknown method {self.method!r}; valid: {', '.join(method_names())}")
        if self.radius is None:
            self.radius = map_defaults(TaskSpace(self.robot.get("task_axes", "xyz")).k)[0]

    def to_json(self) -> dict[str, Any]:
        """The config as ``config.json`` holds it.

        Returns:
            A JSON-ready dict of every field.
        """
        return asdict(self)

    @classmethod
    def from_json(cls, data: Mapping[str, Any], source: str | Path = "config.json") -> RunConfig:
        """The config a ``config.json`` holds.

        Args:
            data: the JSON object; the keys a run folder adds (``gbds_version``, ``explorer``,
                ``resolved``, ``run_id``) are ignored.
            source: the file it came from, for the messages.

        Returns:
            The config; a key of the wrong type or value raises :class:`~gbds.exceptions.CorruptRun`
            naming it and ``source``.
        """
        if not isinstance(data, Mapping):
            raise CorruptRun(f"{source} must hold a JSON object, got {type(data).__name__}")
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known - {"gbds_version", "explorer", "resolved", "run_id"}
        if unknown:
            raise CorruptRun(f"{source} has unknown keys {sorted(unknown)}")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", GbdsWarning)  # said when the run was made
                return cls(**{k: v for k, v in data.items() if k in known})
        except InvalidInput as exc:
            raise CorruptRun(f"{source}: {exc}") from None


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
    return GoalBabbling(
        targets(config.targets), steps=config.steps, p_home=config.p_home, task_space=robot.task_space
    )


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


def _learning_progress(config: RunConfig, robot: Robot, targets: _Targets) -> Explorer:
    return LearningProgress(
        step_width=config.step_width,
        home_period=config.home_period,
        max_goals=config.max_goals,
        progress_window=config.progress_window,
        p_any_region=config.p_any_region,
        p_random=config.p_random,
        goal_margin=config.goal_margin,
    )


class _Targets:
    """Target sets of one robot by name or file, each loaded once (Goal Babbling's targets are usually
    the learning curve's too)."""

    def __init__(self, robot: Robot, files: Mapping[str, Path] | None = None) -> None:
        self.robot = robot
        self.files = dict(files or {})  # a run's copies of its target files, by the spec they copy
        self._loaded: dict[str, FloatArray] = {}

    def __call__(self, spec: str) -> FloatArray:
        if spec not in self._loaded:
            source = self.files.get(spec, spec)
            self._loaded[spec] = load_targets(source, self.robot)
        return self._loaded[spec]


#: Exploration methods by their CLI name: each builds its explorer from a config and a robot.
METHODS: dict[str, Callable[[RunConfig, Robot, _Targets], Explorer]] = {
    "gb": _goal_babbling,
    "ds": _direction_sampling,
    "active": _active_direction_sampling,
    "progress": _learning_progress,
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
        eval_sets: the learning curve's target sets by name, each (N, k) [m] (empty: no curve).
        training_targets: Goal Babbling's targets (N, k) [m] (None for the other methods).
        eval_note: why there is no evaluation set, when there is none.
        checker: the collision checks of ``config.collisions`` (None: collisions "none").
    """

    config: RunConfig
    robot: Robot
    explorer: Explorer
    learner: InverseModel
    eval_sets: dict[str, FloatArray]
    training_targets: FloatArray | None = None
    eval_note: str | None = None
    checker: CollisionChecker | None = None


def eval_target_names(config: RunConfig, robot: Robot) -> tuple[list[str], str | None]:
    """The learning curve's target sets of a run: ``config.eval_targets``, else the default.

    The default is Goal Babbling's training targets for Goal Babbling; for the other methods ``grid45``
    when the robot's task space is 3-D (it is a 3-D grid), else none.

    Args:
        config: the run's config.
        robot: the run's robot (its task dimension k).

    Returns:
        The sets' names or files, and why the list is empty (None when it is not).
    """
    if config.eval_targets is not None:
        names = list(config.eval_targets)
        return names, None if names else "no evaluation set was given (eval_targets is empty)"
    if config.method == "gb":
        return [config.targets], None
    if robot.task_space.has_orientation:
        return ["poses81"], None
    if robot.n_task == 3:
        return ["grid45"], None
    return [], (
        f"no learning curve: the default evaluation set grid45 is 3-D and the robot's task space is "
        f"{robot.n_task}-D ({robot.task_axes}); give eval_targets (--eval-targets FILE)"
    )


def build(
    config: RunConfig,
    robot: Robot | None = None,
    explorer: Explorer | None = None,
    learner: InverseModel | None = None,
    eval_sets: Mapping[str, FloatArray] | None = None,
    target_files: Mapping[str, Path] | None = None,
    checker: CollisionChecker | None = None,
    matrix: CollisionMatrix | None = None,
    obstacles: Path | None = None,
) -> Components:
    """Everything ``config`` describes, built once; what is given is taken as it is.

    Args:
        config: the run's config.
        robot: the robot, if already built (else it is loaded from ``config.robot``).
        explorer: an explorer to use instead of the one of ``config.method`` (any :class:`Explorer`).
        learner: a learner to use instead of the local linear map (any :class:`InverseModel`).
        eval_sets: the learning curve's target sets by name, each (N, k) [m], instead of
            ``config.eval_targets``.
        target_files: files to read instead of the target files the config names, by the name the config
            gives them (a run folder's copies, :func:`gbds.runs.copies.run_components`).
        checker: the collision checks, if already built for ``config`` (else
            :func:`~gbds.runs.collisions.build_checker`).
        matrix: the collision matrix to build the checker with (a run folder's copy; None: sampled).
        obstacles: the obstacles file to read instead of ``config.obstacles`` (a run folder's copy).

    Returns:
        The components of the run.
    """
    robot = robot if robot is not None else build_robot(config)
    targets = _Targets(robot, target_files)
    if eval_sets is not None:
        sets, note = dict(eval_sets), None if eval_sets else "no evaluation set was given"
    else:
        names, note = eval_target_names(config, robot)
        sets = {n: targets(n) for n in names}
    return Components(
        config=config,
        robot=robot,
        explorer=explorer if explorer is not None else METHODS[config.method](config, robot, targets),
        learner=learner if learner is not None else build_learner(config, robot),
        eval_sets=sets,
        training_targets=targets(config.targets) if config.method == "gb" else None,
        eval_note=note,
        checker=checker
        if checker is not None
        else build_checker(
            config.collisions, robot, obstacles if obstacles is not None else config.obstacles, matrix
        ),
    )
