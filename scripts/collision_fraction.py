"""How often does Direction Sampling drive a robot into itself when it ignores collisions?

Runs Direction Sampling with collisions off (the paper's setting) for a few seeds, reads the executed
postures q of every saved sample back from the run folder, and checks each one against every pair of
links that the robot's structure and SRDF leave enabled (``CoalBackend(robot, samples=0)``: adjacent
and rigidly joined links and the SRDF's pairs excluded, no pair pruned by sampling). Beside it, the same
postures through the checker the loop would use (the matrix pruned by 10^4 random postures): equal
figures say the sampled pruning dropped no pair these runs reach. Also the matrix's pair counts, its build
time and the cost of one check. With ``--collisions self`` the runs explore with collision checks on, and
the same independent check of every saved sample must find none (the runs' cut-short fraction beside).

Run: ``python scripts/collision_fraction.py [--robots coman,panda] [--samples 20000] [--seeds 0,1,2,3,4]
[--collisions self]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from gbds import RunConfig, RunFolder, explore, load_robot
from gbds.exploration.explorer import EVENT_CUT
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.model import Robot


def executed_postures(
    robot: Robot, name: str, samples: int, seed: int, folder: Path, collisions: str
) -> tuple[np.ndarray, float]:
    """The postures q (samples, n) [m, rad] of one Direction Sampling run, as saved, and the fraction of
    its samples whose command was cut short."""
    config = RunConfig(
        robot={"spec": name},
        method="ds",
        samples=samples,
        seed=seed,
        eval_every=samples,
        collisions=collisions,
    )
    result = explore(config, out=folder / f"{name}-{seed}-{collisions}", robot=robot)
    assert result.run_dir is not None
    with RunFolder.open(result.run_dir) as run:
        saved = run.samples()
        cut = float(np.mean((saved["event"] & EVENT_CUT) != 0))
        return np.asarray(saved["q"], dtype=np.float64), cut  # stored as float32


def report(name: str, samples: int, seeds: list[int], folder: Path, collisions: str) -> None:
    """Print one robot's matrix, check cost and self-collision fractions."""
    robot = load_robot(name)
    full = CoalBackend(robot, samples=0)
    start = time.perf_counter()
    pruned = CoalBackend(robot)
    build = time.perf_counter() - start
    counts = pruned.matrix.counts()
    structural = {k: v for k, v in full.matrix.counts().items() if v}
    print(f"{name}: {len(pruned.matrix.pairs)} link pairs; without sampling {structural}")
    print(f"  sampled matrix ({pruned.matrix.samples} postures, {build:.2f} s): {counts}")
    print(f"  geometry pairs checked: {full.n_pairs} (structural), {pruned.n_pairs} (sampled)")
    fractions, agree = [], []
    for seed in seeds:
        Q, cut = executed_postures(robot, name, samples, seed, folder, collisions)
        start = time.perf_counter()
        hits = full.in_collision_batch(Q)
        cost = (time.perf_counter() - start) / len(Q)
        fractions.append(float(hits.mean()))
        agree.append(float(pruned.in_collision_batch(Q).mean()))
        print(
            f"  seed {seed}, collisions {collisions}: {hits.sum()} of {len(Q)} = {hits.mean():.4f} "
            f"self-collide ({cost * 1e6:.0f} us a check of all pairs); commands cut short: {cut:.4f}"
        )
    mean, spread = np.mean(fractions), np.std(fractions, ddof=1) if len(fractions) > 1 else 0.0
    print(f"  self-colliding fraction: mean {mean:.4f}, std {spread:.4f}, min {min(fractions):.4f}, ", end="")
    print(f"max {max(fractions):.4f}; by the sampled matrix: mean {np.mean(agree):.4f}")


def main() -> None:
    """Parse the options and report each robot."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="coman,panda")
    parser.add_argument("--samples", type=int, default=20_000)
    parser.add_argument("--seeds", default="0,1,2,3,4")
    parser.add_argument("--collisions", choices=("none", "self"), default="none")
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    with tempfile.TemporaryDirectory() as folder:
        for name in args.robots.split(","):
            report(name, args.samples, seeds, Path(folder), args.collisions)


if __name__ == "__main__":
    main()
