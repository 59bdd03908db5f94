"""What self-collision and a table take from COMAN's workspace, and what exploration finds around them.

``coronal``: the share of the paper's coronal test grid (``gbds --help``: the named target sets) that
motor babbling reaches within ``--within`` [m], with every configuration and with the collision-free
ones only (``--truth`` configurations, 10^6, the ground truth's seed; cached like every ground truth).

``table``: Direction Sampling with ``--collisions all`` and a table in front of COMAN at hand height
(docs/data/coman_table.json) for a few seeds: the samples whose hand is inside the table (it must be
none), the saved postures that an independent check (every non-disabled pair, the table included) finds
in collision (none), and the samples above and below the table's top over its footprint, beside the same
counts of the collision-free ground truth.

Run: ``python scripts/collision_workspace.py coronal`` or ``python scripts/collision_workspace.py table
[--samples 20000] [--seeds 0,1,2,3,4]``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from gbds import RunConfig, RunFolder, explore, load_robot, load_targets
from gbds.analysis.ground_truth import ground_truth_points
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.model import Robot
from gbds.robot.obstacles import Obstacle, load_obstacles

TABLE = Path(__file__).resolve().parents[1] / "docs" / "data" / "coman_table.json"


def coronal(robot: Robot, within: float, truth_samples: int) -> None:
    """Print the share of the coronal grid within ``within`` [m] of the (collision-free) ground truth."""
    targets = load_targets("coronal", robot.home_position, 3)
    for label, checker in (("every configuration", None), ("collision-free", CoalBackend(robot))):
        truth = ground_truth_points(robot, truth_samples, checker=checker)
        distance, _ = cKDTree(truth).query(targets)
        near = int(np.count_nonzero(distance <= within))
        print(f"coronal grid, {label} ({len(truth)} points): {near} of {len(targets)} within {within} m")


def _where(x: np.ndarray, table: Obstacle) -> tuple[int, int, int]:
    """Positions (N, 3) [m] inside the table, above its top and below its bottom over its footprint."""
    centre, half = np.array(table.position), np.array(table.dimensions) / 2
    over = np.all(np.abs(x[:, :2] - centre[:2]) <= half[:2], axis=1)
    inside = over & (np.abs(x[:, 2] - centre[2]) <= half[2])
    return (
        int(inside.sum()),
        int((over & (x[:, 2] > centre[2] + half[2])).sum()),
        int((over & (x[:, 2] < centre[2] - half[2])).sum()),
    )


def table(robot: Robot, samples: int, seeds: list[int], truth_samples: int) -> None:
    """Print the table runs' counts beside the collision-free ground truth's."""
    scene = load_obstacles(TABLE)
    (item,) = scene.items
    independent = CoalBackend(robot, "all", scene, samples=0)
    truth = ground_truth_points(robot, truth_samples, checker=CoalBackend(robot, "all", scene))
    inside, above, below = _where(truth, item)
    print(
        f"ground truth free of the table and self-collision ({len(truth)} points): {inside} inside, ", end=""
    )
    print(f"{above} above, {below} below the table")
    with tempfile.TemporaryDirectory() as folder:
        for seed in seeds:
            config = RunConfig(
                method="ds",
                samples=samples,
                seed=seed,
                eval_every=samples,
                collisions="all",
                obstacles=str(TABLE),
            )
            explore(config, out=Path(folder) / f"table-{seed}", robot=robot)
            saved = RunFolder.open(Path(folder) / f"table-{seed}").samples()
            x, q = saved["x"].astype(np.float64), saved["q"].astype(np.float64)
            inside, above, below = _where(x, item)
            colliding = int(independent.in_collision_batch(q).sum())
            print(
                f"seed {seed}: {inside} of {samples} samples inside the table, {colliding} postures in ",
                end="",
            )
            print(f"collision; {above} above and {below} below the table")


def main() -> None:
    """Parse the options and print the report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report", choices=("coronal", "table"))
    parser.add_argument("--within", type=float, default=0.02, help="coronal: distance that reaches [m]")
    parser.add_argument("--samples", type=lambda v: int(float(v)), default=20_000)
    parser.add_argument("--seeds", default="0,1,2,3,4")
    parser.add_argument("--truth", type=lambda v: int(float(v)), default=1_000_000, help="ground truth size")
    args = parser.parse_args()
    robot = load_robot("coman")
    if args.report == "coronal":
        coronal(robot, args.within, args.truth)
    else:
        table(robot, args.samples, [int(s) for s in args.seeds.split(",")], args.truth)


if __name__ == "__main__":
    main()
