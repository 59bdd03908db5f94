"""The exploration loop: the explorer proposes x*, learner and noise give q, the robot gives x, the
sample is weighted and learned; samples, checkpoints and metrics go to a run folder.

One sample's way: x*_t (explorer) -> q_t = clip(g(x*_t) + E_t(x*_t) * w) -> x_t = FK(q_t) ->
weight w_dir * w_eff -> learner update -> the explorer sees x_t. A run is fixed by its
:class:`RunConfig` and seed: the same config gives the same samples bit for bit, and a run resumed from
a checkpoint ends identical to one that was never interrupted.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

import gbds
from gbds._state import nested, part
from gbds._typing import FloatArray
from gbds.analysis.errors import reaching_errors
from gbds.exceptions import CorruptRun, InvalidInput, RunError
from gbds.exploration.active import ActiveDirectionSampling
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import Explorer
from gbds.exploration.goal_babbling import GoalBabbling
from gbds.exploration.targets import load_targets
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import FastInverseModel, InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import sample_weight, unit_scale
from gbds.robot.model import Robot
from gbds.robot.spec import load_robot_spec
from gbds.runs.folder import SAMPLE_COLUMNS, RunFolder

__all__ = ["METHODS", "Observer", "RunConfig", "RunResult", "explore", "make_explorer", "resume", "start_run"]

#: Exploration methods by their CLI name: each builds its explorer from a config and a robot.
METHODS: dict[str, Callable[..., Explorer]] = {}


class Observer(Protocol):
    """Something that watches a run (the live viewer): called with the samples since its last call."""

    def update(self, t: int, block: Mapping[str, NDArray[Any]]) -> None: ...

    def close(self) -> None: ...


@dataclass
class RunConfig:
    """Everything that fixes a run (written to ``config.json``). Units: [m], [rad]; see docs/protocol.md."""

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
    # learner (the local linear map)
    radius: float = 0.03
    learning_rate: float = 1.0
    # noise
    sigma: float = 0.05
    sigma_delta: float = 0.02
    noise_scale: float = 0.3
    noise_weights: list[float] | None = None
    # weights
    eff_max: float = 1.0
    prismatic_scale: float = 1.0
    # explorers
    steps: int = 5
    p_home: float = 0.1
    step_width: float = 0.05
    home_period: int = 100
    # active Direction Sampling
    cell: float = 0.1
    p_random: float = 0.05
    max_tries: int = 2
    transit_step: float = 0.4

    def __post_init__(self) -> None:
        if self.samples < 1 or self.checkpoint_every < 1 or self.eval_every < 1:
            raise InvalidInput("samples, checkpoint_every and eval_every must be >= 1")
        if self.method not in _method_names():
            raise InvalidInput(f"unknown method {self.method!r}; valid: {', '.join(_method_names())}")

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> RunConfig:
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known - {"gbds_version", "explorer", "resolved"}
        if unknown:
            raise CorruptRun(f"config.json has unknown keys {sorted(unknown)}")
        return cls(**{k: v for k, v in data.items() if k in known})


def _method_names() -> list[str]:
    return sorted(METHODS)


def make_explorer(config: RunConfig, robot: Robot) -> Explorer:
    """The explorer of ``config.method`` for ``robot``."""
    return METHODS[config.method](config, robot)


def _goal_babbling(config: RunConfig, robot: Robot) -> Explorer:
    targets = load_targets(config.targets, robot.home_position, robot.n_task)
    return GoalBabbling(targets, steps=config.steps, p_home=config.p_home)


def _direction_sampling(config: RunConfig, robot: Robot) -> Explorer:
    return DirectionSampling(step_width=config.step_width, home_period=config.home_period)


def _active_direction_sampling(config: RunConfig, robot: Robot) -> Explorer:
    return ActiveDirectionSampling(
        step_width=config.step_width,
        home_period=config.home_period,
        cell=config.cell,
        p_random=config.p_random,
        max_tries=config.max_tries,
        transit_step=config.transit_step,
    )


METHODS.update(gb=_goal_babbling, ds=_direction_sampling, active=_active_direction_sampling)


@dataclass
class RunResult:
    """What a finished (or resumed and finished) run reports."""

    run_dir: Path | None
    samples: int
    seconds: float
    samples_per_second: float
    n_prototypes: int | None
    evaluations: list[dict[str, Any]]
    learner: InverseModel

    def summary(self) -> dict[str, Any]:
        last = self.evaluations[-1] if self.evaluations else {}
        return {
            "run_dir": str(self.run_dir) if self.run_dir else None,
            "samples": self.samples,
            "seconds": round(self.seconds, 3),
            "samples_per_second": round(self.samples_per_second, 1),
            "n_prototypes": self.n_prototypes,
            **{k: v for k, v in last.items() if k != "samples"},
        }


class _Loop:
    """The state of one exploration, checkpointable as a flat dict of arrays."""

    def __init__(
        self,
        config: RunConfig,
        robot: Robot,
        explorer: Explorer | None = None,
        learner: InverseModel | None = None,
        eval_sets: Mapping[str, FloatArray] | None = None,
    ) -> None:
        self.config, self.robot = config, robot
        seeds = np.random.SeedSequence(config.seed).spawn(2)
        self.explorer = explorer if explorer is not None else make_explorer(config, robot)
        self.explorer.start(robot.home_position.copy(), np.random.default_rng(seeds[0]))
        self.noise = ExplorationNoise(
            robot.n_joints,
            robot.n_task,
            sigma=config.sigma,
            sigma_delta=config.sigma_delta,
            weights=config.noise_weights,
            centre=robot.home_position,
            scale=config.noise_scale,
            rng=np.random.default_rng(seeds[1]),
            lower=robot.lower,
            upper=robot.upper,
        )
        self.learner: InverseModel = (
            learner
            if learner is not None
            else LocalLinearMap(
                robot.home, robot.n_task, radius=config.radius, learning_rate=config.learning_rate
            )
        )
        self.eval_sets = (
            dict(eval_sets)
            if eval_sets is not None
            else {name: load_targets(name, robot.home_position, robot.n_task) for name in config.eval_targets}
        )
        self.t = 0
        self.q_prev = robot.home.copy()
        self.q_from = robot.home.copy()
        self.x_prev = robot.home_position.copy()
        self.x_star_prev = robot.home_position.copy()
        self.evaluations: list[dict[str, Any]] = []

    def state(self) -> dict[str, NDArray[Any]]:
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
        entry: dict[str, Any] = {
            "samples": self.t,
            "n_prototypes": getattr(self.learner, "n_prototypes", None),
        }
        for name, targets in self.eval_sets.items():
            errors = reaching_errors(self.robot, self.learner, targets)
            prefix = "" if name == next(iter(self.eval_sets)) else f"{name}."
            entry[f"{prefix}mean_error_m"] = float(errors.mean())
            entry[f"{prefix}median_error_m"] = float(np.median(errors))
            entry[f"{prefix}max_error_m"] = float(errors.max())
        return entry

    def run(
        self,
        until: int,
        on_block: Callable[[int, dict[str, NDArray[Any]]], None],
        block: int,
        observer: Observer | None,
        observe_every: int,
    ) -> None:
        """Samples ``self.t`` .. ``until`` - 1; ``on_block`` gets each finished block of ``block`` samples."""
        robot, learner, noise, explorer = self.robot, self.learner, self.noise, self.explorer
        n, k = robot.n_joints, robot.n_task
        home = robot.home
        scale = unit_scale([j.type for j in robot.joints], self.config.prismatic_scale)
        eff_max = self.config.eff_max
        fk = robot.fk_unchecked
        # the loop's arrays are valid by construction: a learner's unchecked path is safe here
        if isinstance(learner, FastInverseModel):
            predict_into, update = learner.predict_into, learner.update_unchecked
        else:
            predict_into, update = _predict_into(learner), learner.update
        perturb = noise.perturb_into
        size = min(block, until - self.t)
        buf = _buffers(size, n, k)
        # the block's columns as locals: five dict lookups per sample add up over 10^6 samples
        Q, X, XS, W, E = (buf[c] for c in SAMPLE_COLUMNS)
        i = 0
        q_prev, q_from, x_prev, x_star_prev = self.q_prev, self.q_from, self.x_prev, self.x_star_prev
        last_observed = 0
        while self.t < until:
            x_star, home_frac, event = explorer.propose()
            q = Q[i]
            if home_frac < 0.0:
                predict_into(x_star, q)
                perturb(x_star, q)  # adds E_t(x*) w and clips to the joint limits
                q_from = q
            else:
                np.add(q_from, home_frac * (home - q_from), out=q)
            x = fk(q)
            w = sample_weight(x_star, x_star_prev, x, x_prev, q, q_prev, scale, eff_max)
            update(x, q, w)
            explorer.observe(x)
            X[i] = x
            XS[i] = x_star
            W[i] = w
            E[i] = event
            q_prev, x_prev, x_star_prev = q, x, x_star
            i += 1
            self.t += 1
            if observer is not None and (i - last_observed >= observe_every or i == size):
                observer.update(self.t, {c: v[last_observed:i] for c, v in buf.items()})
                last_observed = i
            if i == size:
                # the block's rows are about to be reused: the loop state must not alias them
                self.q_prev, self.q_from = q_prev.copy(), q_from.copy()
                self.x_prev, self.x_star_prev = x_prev.copy(), np.array(x_star_prev, dtype=np.float64)
                q_prev, q_from = self.q_prev, self.q_from
                on_block(self.t, buf)
                size = min(block, until - self.t)
                if size:
                    buf = _buffers(size, n, k)
                    Q, X, XS, W, E = (buf[c] for c in SAMPLE_COLUMNS)
                i = last_observed = 0


def _predict_into(learner: InverseModel) -> Callable[[FloatArray, FloatArray], Any]:
    def predict_into(x: FloatArray, out: FloatArray) -> None:
        out[:] = learner.predict(x)

    return predict_into


def _buffers(size: int, n: int, k: int) -> dict[str, NDArray[Any]]:
    return {
        "q": np.zeros((size, n)),
        "x": np.zeros((size, k)),
        "x_star": np.zeros((size, k)),
        "weight": np.zeros(size),
        "event": np.zeros(size, dtype=np.uint8),
    }


def _stored(buf: Mapping[str, NDArray[Any]]) -> dict[str, NDArray[Any]]:
    """Samples as stored: float32 (positions to 0.1 um, plenty for replay and volumes), events as uint8."""
    return {c: (buf[c] if c == "event" else buf[c].astype(np.float32)) for c in SAMPLE_COLUMNS}


def robot_from_config(config: RunConfig) -> Robot:
    """Load the run's robot from ``config.robot``."""
    return load_robot_spec(config.robot)


def explore(
    config: RunConfig,
    out: str | Path | None = None,
    robot: Robot | None = None,
    explorer: Explorer | None = None,
    learner: InverseModel | None = None,
    eval_targets: FloatArray | Mapping[str, FloatArray] | None = None,
    observer: Observer | None = None,
    observe_every: int = 250,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Run an exploration; with ``out``, into a new run folder (see :mod:`gbds.runs.folder`).

    ``robot``, ``explorer``, ``learner`` and ``eval_targets`` (N, k) replace what ``config`` would build:
    any :class:`~gbds.exploration.explorer.Explorer` and :class:`~gbds.learning.model.InverseModel` work. A run folder of
    such a run can be read and evaluated; ``resume`` rebuilds only the built-in explorer and learner.
    """
    robot = robot or robot_from_config(config)
    if eval_targets is not None and not isinstance(eval_targets, Mapping):
        eval_targets = {"targets": np.asarray(eval_targets, dtype=np.float64)}
    loop = _Loop(config, robot, explorer, learner, eval_targets)
    run = None
    if out is not None:
        data = config.to_json()
        data["gbds_version"] = gbds.__version__
        data["resolved"] = {"joints": list(robot.joint_names), "home": robot.home.tolist()}
        data["explorer"] = loop.explorer.config()
        run = RunFolder.create(out, data)
    return _drive(loop, run, observer, observe_every, progress)


def start_run(run_dir: str | Path) -> tuple[RunConfig, RunFolder]:
    """Open a run folder and its config."""
    run = RunFolder.open(run_dir)
    return RunConfig.from_json(run.config), run


def check_explorer(run: RunFolder, explorer: Explorer) -> None:
    """Refuse to continue or reuse a run whose recorded explorer parameters differ from ``explorer``'s:
    a run made by a gbds whose explorer had other parameters or defaults (a missing key reads as its
    current default in :class:`RunConfig`, which would silently change the algorithm mid-run)."""
    stored = run.config.get("explorer")
    if stored is None:
        return
    if not isinstance(stored, dict):
        raise CorruptRun(f"{run.path}: config.json's explorer is not an object")
    current = json.loads(json.dumps(explorer.config()))
    if stored != current:
        differ = sorted(k for k in stored.keys() | current.keys() if stored.get(k) != current.get(k))
        raise RunError(
            f"{run.path} was explored with other explorer parameters than this gbds builds from its config "
            f"({', '.join(differ)}); explore it anew, or set them in config.json"
        )


def resume(
    run_dir: str | Path,
    observer: Observer | None = None,
    observe_every: int = 250,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Continue a run from its last checkpoint; the result equals that of an uninterrupted run."""
    config, run = start_run(run_dir)
    robot = robot_from_config(config)
    loop = _Loop(config, robot)
    check_explorer(run, loop.explorer)
    if run.checkpoints:
        n = run.checkpoints[-1]
        loop.set_state(run.checkpoint(n))
        if loop.t != n:
            raise CorruptRun(f"{run.path}: checkpoint {n} holds the state after {loop.t} samples")
        loop.evaluations = [e for e in run.metrics().get("evaluations", []) if e["samples"] <= n]
    else:
        n = 0
    run.truncate(n)
    return _drive(loop, run, observer, observe_every, progress)


def _drive(
    loop: _Loop,
    run: RunFolder | None,
    observer: Observer | None,
    observe_every: int,
    progress: Callable[[int, int], None] | None,
) -> RunResult:
    config = loop.config
    total = config.samples
    keep = set(config.keep) | {total}
    block = _gcd_block(config)
    _compile(loop.robot)
    started, t0 = time.perf_counter(), loop.t

    def on_block(t: int, buf: dict[str, NDArray[Any]]) -> None:
        if t % config.eval_every == 0 or t == total:
            loop.evaluations.append(loop.evaluate())
        if run is not None:
            checkpoint = t % config.checkpoint_every == 0 or t == total or t in keep
            previous = [c for c in run.checkpoints if c not in keep] if checkpoint else []
            run.commit(_stored(buf), loop.state() if checkpoint else None, drop_checkpoints=tuple(previous))
            if checkpoint:
                run.update_metrics(evaluations=loop.evaluations)
        if progress is not None:
            progress(t, total)

    if loop.t >= total:
        raise RunError(f"the run already has its {total} samples")
    try:
        loop.run(total, on_block, block, observer, observe_every)
    finally:
        if observer is not None:
            observer.close()
    seconds = time.perf_counter() - started
    done = loop.t - t0
    result = RunResult(
        run.path if run else None,
        loop.t,
        seconds,
        done / seconds if seconds > 0 else float("inf"),
        getattr(loop.learner, "n_prototypes", None),
        loop.evaluations,
        loop.learner,
    )
    if run is not None:
        run.update_metrics(
            evaluations=loop.evaluations,
            throughput={"samples": done, "seconds": seconds, "samples_per_second": result.samples_per_second},
        )
    return result


def _compile(robot: Robot) -> None:
    """Run each numba kernel of the loop once on throwaway objects: the first call compiles (or loads
    the cache), and a run's reported throughput should not include that."""
    q, x = robot.home.copy(), robot.home_position.copy()
    learner = LocalLinearMap(robot.home, robot.n_task)
    learner.predict_into(x, q.copy())
    learner.update_unchecked(x, q, 0.5)
    learner.predict_batch(x[None])
    noise = ExplorationNoise(robot.n_joints, robot.n_task, rng=0, lower=robot.lower, upper=robot.upper)
    noise.perturb_into(x, q.copy())
    sample_weight(x, x, x, x, q, q, np.ones(robot.n_joints), 1.0)
    robot.fk_batch(q[None])


def _gcd_block(config: RunConfig) -> int:
    """Samples per block: every evaluation, checkpoint and kept count falls on a block boundary."""
    b = int(np.gcd(config.checkpoint_every, config.eval_every))
    for n in config.keep:
        b = int(np.gcd(b, n))
    return max(b, 1) if b <= config.samples else config.samples


def parse_counts(values: Sequence[str | int | float]) -> list[int]:
    """Sample counts such as ``1e4`` or ``60000`` as ints."""
    try:
        return [int(float(v)) for v in values]
    except ValueError:
        raise InvalidInput(f"sample counts must be numbers, got {list(values)}") from None
