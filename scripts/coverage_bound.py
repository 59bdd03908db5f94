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
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gbds._typing import FloatArray
from gbds.analysis.ground_truth import ground_truth_points
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from gbds.runs.config import RunConfig
from gbds.runs.run import explore
from gbds.voxels import key_coverage, occupied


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


def run_coverage(config: RunConfig, robot: Robot, truth_keys: NDArray[np.int64], oracle: bool) -> float:
    """Coverage of the ground truth's 0.1 m voxels (``truth_keys``, from :func:`gbds.voxels.occupied`)."""
    seen = Positions()
    learner = IKOracle(robot) if oracle else None
    explore(config, robot=robot, learner=learner, observer=seen, observe_every=1000)  # type: ignore[arg-type]
    return key_coverage(occupied(np.concatenate(seen.blocks), 0.1), truth_keys)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=60_000)
    parser.add_argument("--seeds", default="0,1")
    parser.add_argument("--methods", default="ds,active")
    parser.add_argument(
        "--truth", type=lambda v: int(float(v)), default=3_000_000, help="motor babbling samples"
    )
    args = parser.parse_args()
    robot = load_robot("coman")
    truth_keys = occupied(ground_truth_points(robot, args.truth), 0.1)  # once for every run
    seeds = [int(s) for s in args.seeds.split(",")]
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
