"""Goal Babbling on an example-robot-data arm through the library API (no CLI, no run folder).

Run: ``python scripts/example_goal_babbling.py [--robot panda] [--samples 20000]``. Prints the reaching
error on a 3 x 3 x 3 grid of targets 10 cm apart around the hand's home position as learning goes on.
"""

from __future__ import annotations

import argparse

import numpy as np

import gbds
from gbds.exploration.targets import grid


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robot", default="panda", help="an example-robot-data arm (gbds robots)")
    parser.add_argument("--samples", type=int, default=20_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    robot = gbds.load_robot(args.robot)
    print(f"{robot.name}: {robot.n_joints} joints {robot.joint_names}, end-effector {robot.end_effector}")
    targets = grid(robot.home_position, 0.1, (3, 3, 3))

    # The explorer and the learner are ordinary objects: swap in your own strategy or regressor.
    explorer = gbds.GoalBabbling(targets, steps=5, p_home=0.1)
    learner = gbds.LocalLinearMap(robot.home, robot.n_task, radius=0.03, learning_rate=1.0)
    config = gbds.RunConfig(robot={"spec": args.robot}, method="gb", samples=args.samples, seed=args.seed)
    result = gbds.explore(config, robot=robot, explorer=explorer, learner=learner, eval_targets=targets)
    for e in result.evaluations:
        print(f"{e['samples']:>7} samples: mean reaching error {e['mean_error_m'] * 1000:6.2f} mm")
    errors = gbds.reaching_errors(robot, result.learner, targets)
    mean, worst = errors.mean() * 1000, errors.max() * 1000
    print(f"final: mean {mean:.2f} mm, max {worst:.2f} mm over {len(targets)} targets")
    q = result.learner.predict(targets[0])
    print(f"g(x*) for x* = {np.round(targets[0], 3)}: q = {np.round(q, 3)}")


if __name__ == "__main__":
    main()
