"""One run: explore into a new run folder, or resume (and extend) one from its last checkpoint.

A run is fixed by its :class:`~gbds.runs.config.RunConfig` and seed: the same config gives the same
samples bit for bit, and a run resumed from a checkpoint ends identical to one that was never
interrupted. Samples are committed block by block, with the learning curve in the same commit record;
checkpoints at their counts. A run holds its folder's lock from start to end (:mod:`gbds.runs.lock`).
"""

from __future__ import annotations

import dataclasses
import json
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._io import free_bytes, human_bytes
from gbds._state import part
from gbds._typing import FloatArray
from gbds._validation import as_int
from gbds._version import __version__
from gbds.exceptions import CorruptRun, DiskFull, GbdsWarning, RunError
from gbds.exploration.explorer import EVENT_CUT, Explorer
from gbds.learning.model import FastInverseModel, InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import sample_weight
from gbds.robot.collision import CollisionChecker
from gbds.robot.collision_backends import COLLISION_BACKENDS
from gbds.robot.model import Robot
from gbds.runs.config import Components, RunConfig, build, build_learner
from gbds.runs.copies import run_components, run_files
from gbds.runs.differences import config_differences
from gbds.runs.folder import SAMPLE_COLUMNS, RunFolder
from gbds.runs.loop import Loop, Observer
from gbds.runs.scale import scale_findings
from gbds.runs.sections import LEARNER, recorded_explorer
from gbds.runs.sizes import block_size, bytes_per_sample, estimate_bytes

__all__ = [
    "RunResult",
    "check_explorer",
    "config_differences",
    "explore",
    "learner_at",
    "open_run",
    "resume",
]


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
    #: The target set the learning curve's bare errors are on (None: the run has no evaluation set).
    eval_set: str | None = None
    #: Why the run has no evaluation set, when it has none.
    eval_note: str | None = None
    #: The samples this call made (``samples`` for a new run; a resume's after its checkpoint), which
    #: ``seconds`` and ``samples_per_second`` are of.
    new_samples: int = 0
    #: The collision checks' mode ("none": commands were not checked; docs/collisions.md).
    collisions: str = "none"
    #: The commands of this call that the collision checks cut short (0 without checks).
    cut_commands: int = 0
    #: The collision checks' backend by its registered name (its class's for one not registered; None:
    #: no checks).
    collision_backend: str | None = None

    def summary(self) -> dict[str, Any]:
        """The run in one JSON-ready dict, with the last point of the learning curve.

        Returns:
            run folder, samples (the run's), new samples (this call's), seconds and samples per second
            (this call's), prototypes, the collision mode and the commands cut, ``eval_set`` (the target
            set the errors are on, or None; then ``eval_note`` says why) and the last evaluation's errors.
        """
        last = self.evaluations[-1] if self.evaluations else {}
        return {
            "run_dir": str(self.run_dir) if self.run_dir else None,
            "samples": self.samples,
            "new_samples": self.new_samples,
            "collisions": self.collisions,
            "cut_commands": self.cut_commands,
            "collision_backend": self.collision_backend,
            "seconds": round(self.seconds, 3),
            "samples_per_second": round(self.samples_per_second, 1),
            "n_prototypes": self.n_prototypes,
            "eval_set": self.eval_set,
            "eval_note": self.eval_note,
            **{k: v for k, v in last.items() if k != "samples"},
        }


def _stored(buf: Mapping[str, NDArray[Any]]) -> dict[str, NDArray[Any]]:
    """Samples as stored: float32 (positions to 0.1 um, plenty for replay and volumes), events as uint8."""
    return {c: (buf[c] if c == "event" else buf[c].astype(np.float32)) for c in SAMPLE_COLUMNS}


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
    compiled: bool = True,
    checker: CollisionChecker | None = None,
) -> RunResult:
    """Run an exploration; with ``out``, into a new run folder (see :mod:`gbds.runs.folder`).

    What is given replaces what ``config`` would build: any
    :class:`~gbds.exploration.explorer.Explorer` and :class:`~gbds.learning.model.InverseModel` work. A
    run folder of such a run can be read and evaluated; ``resume`` rebuilds only the built-in explorer and
    learner. A run folder appears complete or not at all, holds copies of the robot's URDF and of the
    target files (:mod:`gbds.runs.copies`), and is locked while the run writes it. Numbers orders of
    magnitude outside the robot's scale, and targets beyond its reach, are warned of first
    (:mod:`gbds.runs.scale`).

    Args:
        config: what fixes the run.
        out: the new run folder (None: nothing is written).
        robot: the robot, if already built.
        explorer: an explorer instead of the one of ``config.explorer`` (fresh; the loop starts it).
        learner: a learner instead of the one of ``config.learner``.
        eval_targets: the learning curve's targets (N, k) [m], or target sets by name, instead of
            ``config.eval_targets``.
        observer: watches the samples (the live view), every ``observe_every`` samples.
        observe_every: samples between the observer's calls.
        progress: called with (samples done, samples in all) after each block.
        compiled: run a run of built-in parts in compiled blocks (the same samples bit for bit); False
            forces the generic per-sample loop (see :class:`~gbds.runs.loop.Loop`).
        checker: the collision checks of ``config.collisions``, if already built (the run folder keeps
            their matrix; :mod:`gbds.runs.collisions`).

    Returns:
        What the run reports.

    Raises:
        DiskFull: the free space of ``out``'s disk is below the run's estimated size (before it starts),
            or a write found the disk full (the run resumes once there is space).
        RunError: ``out`` already holds a run (also when another process created it first).
    """
    if eval_targets is not None and not isinstance(eval_targets, Mapping):
        eval_targets = {"targets": np.asarray(eval_targets, dtype=np.float64)}
    components = build(config, robot, explorer, learner, eval_targets, checker=checker)
    for finding in scale_findings(components):
        warnings.warn(finding, GbdsWarning, stacklevel=2)
    loop = Loop(components, compiled)
    if out is None:
        return _drive(loop, None, observer, observe_every, progress, components.eval_note)
    _check_disk(Path(out), config, components.robot, 0)
    files, resolved = run_files(config, components)
    data = config.to_json()
    data["gbds_version"] = __version__
    data["resolved"] = {**resolved, "explorer": loop.explorer.config()}
    with RunFolder.create(out, data, files) as run:
        return _drive(loop, run, observer, observe_every, progress, components.eval_note)


def _check_disk(path: Path, config: RunConfig, robot: Robot, done: int) -> None:
    """Refuse to start a run whose folder cannot fit on its disk (a lower bound of its size)."""
    per_sample = bytes_per_sample(robot.n_joints, robot.n_task)
    need = estimate_bytes(config, robot) - done * per_sample
    free = free_bytes(path)
    if free is not None and free < need:
        raise DiskFull(
            f"the run needs at least {human_bytes(need)} on the disk of {path} "
            f"({config.samples - done} samples x {per_sample} B), {human_bytes(free)} are free"
        )


def open_run(run_dir: str | Path) -> tuple[RunConfig, RunFolder]:
    """Open a run folder and read its config.

    Args:
        run_dir: the run folder.

    Returns:
        The run's config and its folder.
    """
    run = RunFolder.open(run_dir)
    return RunConfig.from_json(run.config, run.path / "config.json"), run


def learner_at(run: RunFolder, n: int | None = None) -> InverseModel:
    """A run's learner as it was checkpointed, rebuilt by the class of its config's learner kind.

    Args:
        run: the run folder.
        n: the number of samples after which it was checkpointed (None: the last checkpoint).

    Returns:
        The learner restored from that checkpoint (``from_state``).
    """
    config = RunConfig.from_json(run.config, run.path / "config.json")
    learner = LEARNER.registry[config.learner[LEARNER.key]]
    return learner.from_state(part(run.checkpoint(n), "learner."))


def check_explorer(run: RunFolder, explorer: Explorer) -> None:
    """Refuse to continue or reuse a run whose recorded explorer parameters differ from ``explorer``'s.

    A run made by a gbds whose explorer had other parameters or defaults would otherwise go on under
    another algorithm (a missing key reads as its current default in :class:`RunConfig`).

    Args:
        run: the run folder (its ``config.json`` records the explorer's parameters,
            :func:`~gbds.runs.config.recorded_explorer`).
        explorer: the explorer this gbds builds from the run's config.
    """
    try:
        stored = recorded_explorer(run.config)
    except CorruptRun as exc:
        raise CorruptRun(f"{run.path}: {exc}") from None
    if stored is None:
        return
    current = json.loads(json.dumps(explorer.config()))
    if stored != current:
        differ = sorted(k for k in stored.keys() | current.keys() if stored.get(k) != current.get(k))
        raise RunError(
            f"{run.path} was explored with other explorer parameters than this gbds builds from its config "
            f"({', '.join(differ)}); explore it anew"
        )


def resume(
    run_dir: str | Path,
    components: Components | None = None,
    samples: int | None = None,
    observer: Observer | None = None,
    observe_every: int = 250,
    progress: Callable[[int, int], None] | None = None,
    compiled: bool = True,
) -> RunResult:
    """Continue a run from its last checkpoint, or extend it; the result equals that of an uninterrupted
    run (with ``samples`` from the start, when extended).

    The folder's lock is taken first (:class:`~gbds.exceptions.RunLocked` while another process writes
    it) and every chunk and checkpoint is verified (:meth:`RunFolder.verify`). A run goes on from its
    last checkpoint on the block grid (:func:`resume_point`), so that an extended run, whatever its old
    length, ends with the samples, chunks, checkpoints and learning curve of the run made with
    ``samples`` from the start (:func:`curve_until`). A run killed after its last commit is completed
    (what it left removed, its metrics written) instead of run again.

    Args:
        run_dir: the run folder.
        components: what :func:`~gbds.runs.config.build` made of the run's config, if already built
            (fresh: the checkpoint's state is loaded into them); else they are built from the run's
            copies (:func:`~gbds.runs.copies.run_components`).
        samples: the run's new sample count, larger than its own, to extend it (None: its own).
        observer: watches the samples (the live view), every ``observe_every`` samples.
        observe_every: samples between the observer's calls.
        progress: called with (samples done, samples in all) after each block.
        compiled: as :func:`explore`'s.

    Returns:
        What the run reports.
    """
    with RunFolder.open(run_dir, write=True) as run:
        config = RunConfig.from_json(run.config, run.path / "config.json")
        old = config.samples
        if samples is not None:
            samples = as_int(samples, "samples", minimum=1)
            if samples < old:
                raise RunError(f"{run.path} is a run of {old} samples: it cannot be shortened to {samples}")
            config = dataclasses.replace(config, samples=samples)
        run.verify()
        if run.n_samples >= config.samples:
            if run.finished(config.samples):
                raise RunError(
                    f"{run.path}: the run already has all its {old} samples; give a larger sample count "
                    "(--samples N) to extend it"
                )
            return _complete(run)
        built = components if components is not None else run_components(run, config)
        loop = Loop(dataclasses.replace(built, config=config), compiled)
        check_explorer(run, loop.explorer)
        n = resume_point(run, config)
        _check_disk(run.path, config, loop.robot, n)
        if config.samples > old:
            run.update_config(samples=config.samples)
        if n:
            loop.set_state(run.checkpoint(n))
            if loop.t != n:
                raise CorruptRun(f"{run.path}: checkpoint {n} holds the state after {loop.t} samples")
            loop.evaluations = curve_until(run.evaluations, n, config)
        run.truncate(n)
        return _drive(loop, run, observer, observe_every, progress, built.eval_note)


def resume_point(run: RunFolder, config: RunConfig) -> int:
    """Where a run goes on from: its last checkpoint on the block grid of ``config`` (an extended run's
    old end may lie between two blocks of the longer run: it goes on from the checkpoint before, so that
    its chunks, checkpoints and learning curve are those of the run made that long).

    Args:
        run: the run folder.
        config: the run's config (with its new sample count, when extended).

    Returns:
        The checkpoint's sample count (0: from the start).
    """
    block = block_size(config)
    return max((c for c in run.checkpoints if c % block == 0 and c < config.samples), default=0)


def curve_until(evaluations: list[dict[str, Any]], n: int, config: RunConfig) -> list[dict[str, Any]]:
    """The learning curve of the run made with ``config`` up to sample ``n``: its points on the
    ``eval_every`` grid (a point at a shorter run's end, off the grid, is not one of them).

    Args:
        evaluations: the run folder's learning curve.
        n: the sample count it goes on from.
        config: the run's config.

    Returns:
        The points at or before ``n``.
    """
    return [e for e in evaluations if e["samples"] <= n and e["samples"] % config.eval_every == 0]


def _complete(run: RunFolder) -> RunResult:
    """End a run killed after its last commit: remove what it left, write its metrics."""
    for f in run.leftovers():
        f.unlink(missing_ok=True)
    throughput = run.metrics().get("throughput")
    run.update_metrics(evaluations=run.evaluations, throughput=throughput)
    learner = learner_at(run)
    resolved = run.config.get("resolved")
    names = resolved.get("eval_targets") if isinstance(resolved, dict) else None
    return RunResult(
        run.path,
        run.n_samples,
        0.0,
        0.0,
        getattr(learner, "n_prototypes", None),
        run.evaluations,
        learner,
        str(names[0]) if isinstance(names, list) and names else None,
    )


def _drive(
    loop: Loop,
    run: RunFolder | None,
    observer: Observer | None,
    observe_every: int,
    progress: Callable[[int, int], None] | None,
    eval_note: str | None,
) -> RunResult:
    config = loop.config
    total = config.samples
    keep = set(config.keep) | {total}
    block = block_size(config)
    _compile(loop)  # outside the timing
    started, t0 = time.perf_counter(), loop.t
    cut = [0]

    def throughput(t: int) -> dict[str, Any]:
        seconds = time.perf_counter() - started
        return {"samples": t - t0, "seconds": seconds, "samples_per_second": _rate(t - t0, seconds)}

    def on_block(t: int, buf: dict[str, NDArray[Any]]) -> None:
        if loop.checker is not None:
            cut[0] += int(np.count_nonzero(buf["event"] & EVENT_CUT))
        if t % config.eval_every == 0 or t == total:
            loop.evaluations.append(loop.evaluate())
        if run is not None:
            checkpoint = t % config.checkpoint_every == 0 or t == total or t in keep
            previous = [c for c in run.checkpoints if c not in keep] if checkpoint else []
            state = loop.state() if checkpoint else None
            metrics = {"throughput": throughput(t)} if t == total else None  # the end: one commit
            run.commit(_stored(buf), state, tuple(previous), loop.evaluations, metrics)
        if progress is not None:
            progress(t, total)

    if loop.t >= total:
        raise RunError(f"the run already has all its {total} samples")
    try:
        loop.run(total, on_block, block, observer, observe_every)
    finally:
        if observer is not None:
            observer.close()
    measured = throughput(loop.t) if run is None else run.metrics()["throughput"]
    return RunResult(
        run.path if run else None,
        loop.t,
        measured["seconds"],
        measured["samples_per_second"],
        getattr(loop.learner, "n_prototypes", None),
        loop.evaluations,
        loop.learner,
        next(iter(loop.eval_sets), None),
        eval_note,
        loop.t - t0,
        str(config.collisions["mode"]),
        cut[0],
        _backend_name(loop.checker),
    )


def _backend_name(checker: CollisionChecker | None) -> str | None:
    """A checker's backend by its registered name, else its class's (None: no checker)."""
    if checker is None:
        return None
    return COLLISION_BACKENDS.name_of(type(checker)) or type(checker).__name__


def _rate(samples: int, seconds: float) -> float:
    return samples / seconds if seconds > 0 else float("inf")


def _compile(loop: Loop) -> None:
    """Run each numba kernel the loop will call once on throwaway objects: the first call compiles (or
    loads the cache), and a run's reported throughput should not include that.

    The compiled path's block kernel (compiled by :meth:`Loop.compiled_path`) holds the sample's kernels
    itself: beside it only the evaluation's kernels run, and compiling the generic loop's as well would
    double a first run's wait (docs/performance.md, "Cold start"). The evaluation's FK comes before the
    block, its prediction after: a block compiled in a second process (:mod:`gbds.runs.ahead`) compiles the
    prediction's kernels, and the run compiles the FK's while it waits for it.
    """
    robot = loop.robot
    q, x = robot.home.copy(), robot.home_position.copy()
    robot.fk_batch(q[None])
    generic = loop.compiled_path() is None
    learner = build_learner(loop.config, robot)  # a fresh one of the config's kind, whatever the run's
    learner.predict_batch(x[None])
    if not generic:
        return
    if isinstance(learner, FastInverseModel):
        learner.predict_into(x, q.copy())
        learner.update_unchecked(x, q, 0.5)
    noise = ExplorationNoise(robot.n_joints, robot.n_task, rng=0, lower=robot.lower, upper=robot.upper)
    noise.perturb_into(x, q.copy())
    sample_weight(x, x, x, x, q, q, np.ones(robot.n_joints), 1.0)
