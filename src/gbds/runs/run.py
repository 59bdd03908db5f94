"""One run: explore into a new run folder, or resume one from its last checkpoint.

A run is fixed by its :class:`~gbds.runs.config.RunConfig` and seed: the same config gives the same
samples bit for bit, and a run resumed from a checkpoint ends identical to one that was never
interrupted. Samples are committed block by block, checkpoints and the learning curve at their counts.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray
from gbds._version import __version__
from gbds.exceptions import CorruptRun, RunError
from gbds.exploration.explorer import Explorer
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.learning.model import InverseModel
from gbds.learning.noise import ExplorationNoise
from gbds.learning.weights import sample_weight
from gbds.robot.model import Robot
from gbds.runs.config import Components, RunConfig, build
from gbds.runs.folder import SAMPLE_COLUMNS, RunFolder
from gbds.runs.loop import Loop, Observer

__all__ = ["RunResult", "check_explorer", "explore", "open_run", "resume"]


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
        """The run in one JSON-ready dict, with the last point of the learning curve.

        Returns:
            run folder, samples, seconds, samples per second, prototypes and the last evaluation's errors.
        """
        last = self.evaluations[-1] if self.evaluations else {}
        return {
            "run_dir": str(self.run_dir) if self.run_dir else None,
            "samples": self.samples,
            "seconds": round(self.seconds, 3),
            "samples_per_second": round(self.samples_per_second, 1),
            "n_prototypes": self.n_prototypes,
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
) -> RunResult:
    """Run an exploration; with ``out``, into a new run folder (see :mod:`gbds.runs.folder`).

    What is given replaces what ``config`` would build: any
    :class:`~gbds.exploration.explorer.Explorer` and :class:`~gbds.learning.model.InverseModel` work. A
    run folder of such a run can be read and evaluated; ``resume`` rebuilds only the built-in explorer and
    learner.

    Args:
        config: what fixes the run.
        out: the new run folder (None: nothing is written).
        robot: the robot, if already built.
        explorer: an explorer instead of the one of ``config.method`` (fresh; the loop starts it).
        learner: a learner instead of the local linear map.
        eval_targets: the learning curve's targets (N, k) [m], or target sets by name, instead of
            ``config.eval_targets``.
        observer: watches the samples (the live view), every ``observe_every`` samples.
        observe_every: samples between the observer's calls.
        progress: called with (samples done, samples in all) after each block.

    Returns:
        What the run reports.
    """
    if eval_targets is not None and not isinstance(eval_targets, Mapping):
        eval_targets = {"targets": np.asarray(eval_targets, dtype=np.float64)}
    components = build(config, robot, explorer, learner, eval_targets)
    loop = Loop(components)
    run = None
    if out is not None:
        data = config.to_json()
        data["gbds_version"] = __version__
        data["resolved"] = {
            "joints": list(components.robot.joint_names),
            "home": components.robot.home.tolist(),
        }
        data["explorer"] = loop.explorer.config()
        run = RunFolder.create(out, data)
    return _drive(loop, run, observer, observe_every, progress)


def open_run(run_dir: str | Path) -> tuple[RunConfig, RunFolder]:
    """Open a run folder and read its config.

    Args:
        run_dir: the run folder.

    Returns:
        The run's config and its folder.
    """
    run = RunFolder.open(run_dir)
    return RunConfig.from_json(run.config), run


def check_explorer(run: RunFolder, explorer: Explorer) -> None:
    """Refuse to continue or reuse a run whose recorded explorer parameters differ from ``explorer``'s.

    A run made by a gbds whose explorer had other parameters or defaults would otherwise go on under
    another algorithm (a missing key reads as its current default in :class:`RunConfig`).

    Args:
        run: the run folder (its ``config.json`` records the explorer's parameters).
        explorer: the explorer this gbds builds from the run's config.
    """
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
    components: Components | None = None,
    observer: Observer | None = None,
    observe_every: int = 250,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Continue a run from its last checkpoint; the result equals that of an uninterrupted run.

    Args:
        run_dir: the run folder.
        components: what :func:`~gbds.runs.config.build` made of the run's config, if already built
            (fresh: the checkpoint's state is loaded into them).
        observer: watches the samples (the live view), every ``observe_every`` samples.
        observe_every: samples between the observer's calls.
        progress: called with (samples done, samples in all) after each block.

    Returns:
        What the run reports.
    """
    config, run = open_run(run_dir)
    loop = Loop(components if components is not None else build(config))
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
    loop: Loop,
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
    learner = LocalLinearMap(robot.home, robot.n_task)  # the built-in learner's kernels, whatever the run's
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
