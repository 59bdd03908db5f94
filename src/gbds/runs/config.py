"""A run's configuration, and the one place where it becomes objects.

:class:`RunConfig` is everything that fixes a run (``config.json``): one section per role (the explorer,
the learner, the collision checks: :mod:`gbds.runs.sections`), each naming its component, which the
role's registry finds (:data:`~gbds.exploration.registry.EXPLORERS`,
:data:`~gbds.learning.registry.LEARNERS`), and the run's own fields. :func:`build` turns it into the
robot, the explorer, the learner and the evaluation target sets once, each component from its section and
what the run supplies (:mod:`gbds.runs.context`); the loop, the viewer, the report and the CLI take what
was built. The exploratory noise is built by :func:`build_noise` when a run starts, from the run's seed.
Every default is the default of the component it configures (docs/protocol.md says why each value), read
from its constructor's signature, so a default is written once.
"""

from __future__ import annotations

import inspect
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from gbds._typing import FloatArray
from gbds.exceptions import CorruptRun, GbdsWarning, InvalidInput
from gbds.exploration.explorer import Explorer
from gbds.learning.model import InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import unit_scale
from gbds.robot.collision import CollisionChecker
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec
from gbds.runs.collisions import COLLISIONS, build_checker
from gbds.runs.context import RunContext, TargetSets, construct
from gbds.runs.fields import check_fields
from gbds.runs.sections import (
    EXPLORER,
    FLAT_KEYS,
    LEARNER,
    flat_values,
    is_flat,
    named_backend,
    own_targets,
    parameter_names,
    sections,
)
from gbds.runs.sizes import bytes_per_sample, estimate_bytes

__all__ = [
    "COLLISIONS",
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
    "flat_names",
    "method_names",
]

#: The keys a run folder adds to its config in ``config.json``.
RUN_KEYS = ("gbds_version", "resolved", "run_id")


def _noise(name: str) -> Any:
    """The default of the exploratory noise's parameter ``name``: the one place it is written."""
    return inspect.signature(ExplorationNoise).parameters[name].default


@dataclass(init=False)
class RunConfig:
    """Everything that fixes a run (written to ``config.json``). Units: [m], [rad]; see docs/protocol.md.

    Args:
        robot: the robot spec (``load_robot``'s keyword arguments), or a plain robot name or file.
        samples: the run's sample budget.
        seed: the run's seed.
        eval_targets: the learning curve's target sets (names or files). None: an explorer's own targets
            (Goal Babbling's), else grid45 when the task space is 3-D, poses81 with an orientation, else
            none.
        eval_every: samples between the points of the learning curve.
        keep: sample counts whose learner state is kept for ``gbds evaluate --at``; the final state
            always is.
        checkpoint_every: samples between resume points.
        explorer: the explorer section: ``{"method": NAME, PARAMETER: value, ...}``, or the method alone.
        learner: the learner section: ``{"kind": NAME, PARAMETER: value, ...}``, or the kind alone.
        sigma: the exploratory noise's amplitude sigma.
        sigma_delta: its drift sigma_delta.
        noise_scale: the target offset [m] that counts as one noise unit.
        noise_weights: the noise weights w, one per joint (None: all 1).
        eff_max: the clip of the efficiency weight w_eff.
        prismatic_scale: the radians one metre of prismatic travel counts as in the weights.
        collisions: the collision section (docs/collisions.md): ``{"backend": "geometric", "mode": MODE,
            "obstacles": FILE}``, or the mode alone, one of :data:`COLLISIONS`; "none" keeps the paper's
            protocol, which ignores collisions; "all" needs the obstacles file (the run keeps a copy).
        flat: the flat spelling of the sections (``method="gb"``, ``steps=4``, ``radius=0.04``,
            ``obstacles=FILE``, ``collision_backend="geometric"``), mapped onto them by
            :func:`~gbds.runs.sections.sections`.

    The sections are completed with every default of their components when the config is made (a radius
    None: the map's default for the robot's task space), so ``config.json`` holds every number. Each
    field is checked (:mod:`gbds.runs.fields`): a wrong one raises :class:`InvalidInput` naming it.
    """

    robot: dict[str, Any]
    samples: int
    seed: int
    eval_targets: list[str] | None
    eval_every: int
    keep: list[int]
    checkpoint_every: int
    explorer: dict[str, Any]
    learner: dict[str, Any]
    sigma: float
    sigma_delta: float
    noise_scale: float
    noise_weights: list[float] | None
    eff_max: float
    prismatic_scale: float
    collisions: dict[str, Any]

    def __init__(
        self,
        robot: str | Path | Mapping[str, Any] = "coman",
        samples: int = 100_000,
        seed: int = 0,
        eval_targets: list[str] | None = None,
        eval_every: int = 10_000,
        keep: list[int] | tuple[int, ...] = (),
        checkpoint_every: int = 10_000,
        explorer: str | Mapping[str, Any] | None = None,
        learner: str | Mapping[str, Any] | None = None,
        sigma: float = _noise("sigma"),
        sigma_delta: float = _noise("sigma_delta"),
        noise_scale: float = _noise("scale"),
        noise_weights: list[float] | None = None,
        eff_max: float = 1.0,
        prismatic_scale: float = inspect.signature(unit_scale).parameters["prismatic"].default,
        collisions: str | Mapping[str, Any] | None = None,
        **flat: Any,
    ) -> None:
        scalars = {
            "robot": robot,
            "samples": samples,
            "seed": seed,
            "eval_targets": eval_targets,
            "eval_every": eval_every,
            "keep": keep,
            "checkpoint_every": checkpoint_every,
            "sigma": sigma,
            "sigma_delta": sigma_delta,
            "noise_scale": noise_scale,
            "noise_weights": noise_weights,
            "eff_max": eff_max,
            "prismatic_scale": prismatic_scale,
        }
        types = {f.name: str(f.type) for f in fields(self) if f.name in scalars}
        for name, value in check_fields(scalars, types).items():
            setattr(self, name, value)
        task_axes = str(self.robot.get("task_axes", "xyz"))
        for name, section in sections(explorer, learner, collisions, flat, task_axes).items():
            setattr(self, name, section)

    def to_json(self) -> dict[str, Any]:
        """The config as ``config.json`` holds it.

        Returns:
            A JSON-ready dict of every field.
        """
        return asdict(self)

    def flat(self) -> dict[str, Any]:
        """The config in the flat spelling: every value under the keyword that sets it.

        Returns:
            The run's fields and :func:`~gbds.runs.sections.flat_values` of its sections.
        """
        own = {f.name: getattr(self, f.name) for f in fields(self)}
        return {**{k: v for k, v in own.items() if k not in _SECTIONS}, **flat_values(own)}

    @classmethod
    def from_json(cls, data: Mapping[str, Any], source: str | Path = "config.json") -> RunConfig:
        """The config a ``config.json`` holds; one of a release before sections (flat keys) maps onto them.

        Args:
            data: the JSON object; the keys a run folder adds (``gbds_version``, ``resolved``, ``run_id``,
                and the explorer's record of a release before sections, :func:`recorded_explorer`) are
                ignored.
            source: the file it came from, for the messages.

        Returns:
            The config; a key of the wrong type or value raises :class:`~gbds.exceptions.CorruptRun`
            naming it and ``source``.
        """
        if not isinstance(data, Mapping):
            raise CorruptRun(f"{source} must hold a JSON object, got {type(data).__name__}")
        added = {*RUN_KEYS, *(("explorer",) if is_flat(data) else ())}
        given = named_backend({k: v for k, v in data.items() if k not in added})
        unknown = set(given) - set(flat_names())
        if unknown:
            raise CorruptRun(f"{source} has unknown keys {sorted(unknown)}")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", GbdsWarning)  # said when the run was made
                return cls(**given)
        except InvalidInput as exc:
            raise CorruptRun(f"{source}: {exc}") from None


#: The fields that are sections.
_SECTIONS = (EXPLORER.section, LEARNER.section, "collisions")


def flat_names() -> list[str]:
    """Every keyword :class:`RunConfig` takes: its fields, and the flat spellings of its sections.

    Returns:
        The names, the fields first.
    """
    own = [n for n in inspect.signature(RunConfig).parameters if n != "flat"]
    return own + sorted(parameter_names() | set(FLAT_KEYS) - set(own))


def method_names() -> list[str]:
    """The exploration methods' names, as ``--method`` takes them.

    Returns:
        The sorted names (the registered explorers and those of installed packages' entry points).
    """
    return EXPLORER.registry.names()


def build_robot(config: RunConfig) -> Robot:
    """The run's robot, from ``config.robot`` (``load_robot``'s keyword arguments).

    Args:
        config: the run's config.

    Returns:
        The loaded robot.
    """
    return load_robot_spec(config.robot)


def build_explorer(config: RunConfig, robot: Robot) -> Explorer:
    """The explorer of ``config.explorer`` for ``robot``, not yet started.

    Args:
        config: the run's config.
        robot: the run's robot (Goal Babbling's named target sets are placed around its home position).

    Returns:
        A fresh explorer.
    """
    return construct(EXPLORER.registry, EXPLORER.key, config.explorer, RunContext(robot, TargetSets(robot)))


def build_learner(config: RunConfig, robot: Robot) -> InverseModel:
    """The learner of ``config.learner`` (the local linear map: it starts as g(x*) = q_home).

    Args:
        config: the run's config.
        robot: the run's robot (its home posture q_home and task dimension k).

    Returns:
        A learner that has learnt nothing.
    """
    return construct(LEARNER.registry, LEARNER.key, config.learner, RunContext(robot, TargetSets(robot)))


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
        training_targets: the explorer's own targets (N, k) [m], Goal Babbling's (None for explorers
            without).
        eval_note: why there is no evaluation set, when there is none.
        checker: the collision checks of ``config.collisions`` (None: mode "none").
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

    The default is the explorer's own targets for an explorer that takes targets (Goal Babbling); for the
    others the task space's (:attr:`~gbds.robot.task_space.TaskSpace.evaluation_set`: ``poses81`` for a
    task space with orientation, ``grid45`` when it is 3-D (a 3-D grid), else none).

    Args:
        config: the run's config.
        robot: the run's robot (its task dimension k).

    Returns:
        The sets' names or files, and why the list is empty (None when it is not).
    """
    if config.eval_targets is not None:
        names = list(config.eval_targets)
        return names, None if names else "no evaluation set was given (eval_targets is empty)"
    if (own := own_targets(config.explorer)) is not None:
        return [own], None
    if (name := robot.task_space.evaluation_set) is not None:
        return [name], None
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
) -> Components:
    """Everything ``config`` describes, built once; what is given is taken as it is.

    Args:
        config: the run's config.
        robot: the robot, if already built (else it is loaded from ``config.robot``).
        explorer: an explorer to use instead of the one of ``config.explorer`` (any :class:`Explorer`).
        learner: a learner to use instead of the one of ``config.learner`` (any :class:`InverseModel`).
        eval_sets: the learning curve's target sets by name, each (N, k) [m], instead of
            ``config.eval_targets``.
        target_files: files to read instead of the target files the config names, by the name the config
            gives them (a run folder's copies, :func:`gbds.runs.copies.run_components`).
        checker: the collision checks, if already built for ``config`` (a run folder's, rebuilt from its
            copies by :func:`~gbds.runs.collisions.run_checker`; else
            :func:`~gbds.runs.collisions.build_checker` of the config's section).

    Returns:
        The components of the run.
    """
    robot = robot if robot is not None else build_robot(config)
    targets = TargetSets(robot, target_files)
    if eval_sets is not None:
        sets, note = dict(eval_sets), None if eval_sets else "no evaluation set was given"
    else:
        names, note = eval_target_names(config, robot)
        sets = {n: targets(n) for n in names}
    context, own = RunContext(robot, targets), own_targets(config.explorer)
    if explorer is None:
        explorer = construct(EXPLORER.registry, EXPLORER.key, config.explorer, context)
    if learner is None:
        learner = construct(LEARNER.registry, LEARNER.key, config.learner, context)
    if checker is None:
        section = config.collisions
        checker = build_checker(
            section["mode"], robot, section["obstacles"], None, section["backend"], section["parameters"]
        )
    return Components(
        config=config,
        robot=robot,
        explorer=explorer,
        learner=learner,
        eval_sets=sets,
        training_targets=targets(own) if own is not None else None,
        eval_note=note,
        checker=checker,
    )
