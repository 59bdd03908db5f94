"""How much coverage can Direction Sampling's rules give at a budget, if the inverse model were perfect?

The same exploration loop (eq. 1's step width, eq. 2's stop rule, home every 100 samples, the same
exploratory noise), with the learned g(x*) replaced by Pinocchio damped-least-squares IK started from the
last command, so that the robot goes wherever a target is reachable. What such a run covers is a ceiling
for any learner under the same rules; beside it, the real learner's coverage for the same explorer.
Coverage: the fraction of the ground truth's occupied 0.1 m voxels (3e6 motor-babbling samples drawn
with the truth seed, as ``gbds reproduce``: ``gbds.analysis.ground_truth.ground_truth_points``, cached)
that the run visited.

Run: ``python scripts/coverage_bound.py [--samples 60000] [--seeds 0,1] [--methods ds,active] [--truth 3e6]``.
The IK oracle costs about 0.4 ms a sample: 6e4 samples take about half a minute per run.

With ``--curve FILE.json`` only the exact inverse runs, and its coverage curve (at the log-spaced
budgets of ``gbds reproduce exploration``) and samples to each coverage level go to the file, per
method and seed; ``gbds reproduce exploration`` draws them beside the learned map's when the file is
``docs/results/coverage_bound-coman.json``.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._io import atomic_write_json
from gbds._typing import FloatArray
from gbds.analysis.ground_truth import ground_truth_points
from gbds.experiments.exploration import curve_budgets
from gbds.experiments.protocol import ExperimentProtocol
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from gbds.runs.config import RunConfig
from gbds.runs.run import explore
from gbds.voxels import coverage_curve, key_coverage, occupied, samples_to_coverage


class IKOracle:
    """An inverse model that is exact where the target is reachable: damped least squares on the
    Pinocchio Jacobian from the previous command (so consecutive commands stay continuous)."""

    def __init__(self, robot: Robot, iterations: int = 30, damping: float = 1e-4) -> None:
        self.robot, self.iterations, self.damping = robot, iterations, damping
        self.q = robot.home.copy()

    def solve(self, x: FloatArray, q0: FloatArray) -> FloatArray:
        robot, q = self.robot, q0.copy()
        for _ in range(self.iterations):
            e = x - robot.fk_unchecked(q)
            if e @ e < 1e-10:
                break
            J = robot.jacobian(q)
            q = robot.clip(q + J.T @ np.linalg.solve(J @ J.T + self.damping * np.eye(len(x)), e))
        return q

    @property
    def n_task(self) -> int:
        return self.robot.n_task

    @property
    def n_joints(self) -> int:
        return self.robot.n_joints

    def predict(self, x: FloatArray) -> FloatArray:
        return self.solve(x, self.q)

    def predict_into(self, x: FloatArray, out: FloatArray) -> FloatArray:
        out[:] = self.solve(x, self.q)
        return out

    def predict_batch(self, X: FloatArray) -> FloatArray:
        return np.array([self.solve(x, self.robot.home) for x in X])

    def update(self, x: FloatArray, q: FloatArray, weight: float) -> None:
        self.q = q.copy()  # the command actually executed (with noise) is where the next solve starts

    update_unchecked = update

    def state(self) -> dict[str, NDArray[Any]]:
        return {"q": self.q.copy()}

    @classmethod
    def from_state(cls, state: Mapping[str, Any]) -> IKOracle:
        raise NotImplementedError("the oracle is rebuilt from its robot, not from a checkpoint")


class Positions:
    """Observer that keeps the reached positions x of a run."""

    def __init__(self) -> None:
        self.blocks: list[FloatArray] = []

    def update(self, t: int, block: Mapping[str, NDArray[Any]]) -> None:
        self.blocks.append(np.array(block["x"]))

    def close(self) -> None:
        pass


def run_positions(config: RunConfig, robot: Robot, oracle: bool) -> FloatArray:
    """The positions x (N, k) [m] a run reached, with the learned map or the exact inverse."""
    seen = Positions()
    learner = IKOracle(robot) if oracle else None
    explore(config, robot=robot, learner=learner, observer=seen, observe_every=1000)  # type: ignore[arg-type]
    return np.concatenate(seen.blocks)


def run_coverage(config: RunConfig, robot: Robot, truth_keys: NDArray[np.int64], oracle: bool) -> float:
    """Coverage of the ground truth's 0.1 m voxels (``truth_keys``, from :func:`gbds.voxels.occupied`)."""
    return key_coverage(occupied(run_positions(config, robot, oracle), 0.1), truth_keys)


def write_curves(
    path: str, robot: Robot, methods: list[str], seeds: list[int], samples: int, truth_keys: NDArray[np.int64]
) -> None:
    """The exact inverse's coverage curves and samples to each coverage level, per method and seed."""
    p = ExperimentProtocol()
    budgets = curve_budgets(samples, p.curve_points)
    curves: dict[str, list[list[float]]] = {}
    needed: dict[str, dict[str, list[int | None]]] = {}
    for method in methods:
        for s in seeds:
            config = RunConfig(method=method, samples=samples, seed=s, eval_every=samples)
            x = run_positions(config, robot, oracle=True)
            curves.setdefault(method, []).append(coverage_curve(x, truth_keys, p.cell, budgets).tolist())
            for level, n in zip(
                p.coverage_levels, samples_to_coverage(x, truth_keys, p.cell, p.coverage_levels), strict=True
            ):
                needed.setdefault(method, {}).setdefault(str(level), []).append(n)
            print(f"{method} seed {s}: coverage {100 * curves[method][-1][-1]:.1f}% at {samples}", flush=True)
    data = {"robot": "coman", "samples": samples, "seeds": seeds, "budgets": budgets, "curves": curves}
    atomic_write_json(Path(path), {**data, "samples_to_coverage": needed})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=60_000)
    parser.add_argument("--seeds", default="0,1")
    parser.add_argument("--methods", default="ds,active")
    parser.add_argument(
        "--truth", type=lambda v: int(float(v)), default=3_000_000, help="motor babbling samples"
    )
    parser.add_argument("--curve", help="write the exact inverse's coverage curves to this JSON file")
    args = parser.parse_args()
    robot = load_robot("coman")
    truth_keys = occupied(ground_truth_points(robot, args.truth), 0.1)  # once for every run
    seeds = [int(s) for s in args.seeds.split(",")]
    if args.curve:
        write_curves(args.curve, robot, args.methods.split(","), seeds, args.samples, truth_keys)
        return
    print(f"COMAN, {args.samples} samples, coverage of the 0.1 m voxels, seeds {seeds}")
    print(f"{'method':8} {'inverse model':14} {'mean':>6} {'std':>6}  per seed")
    for method in args.methods.split(","):
        for oracle in (False, True):
            values = [
                run_coverage(
                    RunConfig(method=method, samples=args.samples, seed=s, eval_every=args.samples),
                    robot,
                    truth_keys,
                    oracle,
                )
                for s in seeds
            ]
            name = "IK oracle" if oracle else "learned (LLM)"
            per_seed = " ".join(f"{100 * v:.1f}" for v in values)
            print(
                f"{method:8} {name:14} {100 * np.mean(values):6.1f} {100 * np.std(values):6.1f}  {per_seed}"
            )


if __name__ == "__main__":
    main()
