"""The paper's experiments and the protocol of a reproduction: how many runs, budgets and sizes.

Fig. 2a (Goal Babbling's learning curve), Table 1 (discovered workspace and grid45 error of Direction
Sampling by budget), Table 2 (the five test grids by budget), Table 3 (noise weights against discovered
workspace), ``active`` (active against random Direction Sampling) and ``exploration`` (coverage curves:
the samples each explorer needs to know its workspace, and its reaching errors meanwhile; on any robot).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

__all__ = ["DEFAULT_OUT", "EXPERIMENTS", "ExperimentProtocol"]

#: Where a reproduction writes by default: a folder of the current directory, not the source tree's
#: tracked files (``docs/results`` holds the committed tables: give it as the output to rewrite them).
DEFAULT_OUT = Path("gbds-results")

EXPERIMENTS = ("fig2a", "table1", "table2", "table3", "active", "exploration")
"""The experiments :func:`~gbds.experiments.reproduction.reproduce` knows, by name ("all": every one but
``exploration``, which runs for an hour)."""


@dataclass(frozen=True)
class ExperimentProtocol:
    """Budgets and sizes of one reproduction (the paper's by default, or :meth:`quick`).

    Attributes:
        runs: runs (seeds 0..runs-1) per row of every table.
        gb_samples: samples of each Goal Babbling run (Fig. 2a).
        gb_eval_every: samples between Goal Babbling's evaluations (the points of Fig. 2a).
        ds_budgets: the sample budgets of Tables 1 and 2 (Direction Sampling).
        table3_samples: samples of each Table 3 run.
        truth_samples: motor-babbling samples of the ground truth.
        radii: the alpha radii R [m] of the alpha volumes.
        cell: the voxel edge [m] of the voxel volume and the coverage.
        robot: the robot of the ``exploration`` experiment (a name or file; the others are COMAN's).
        explorers: the ``exploration`` experiment's explorers: a method name, optionally with RunConfig
            fields after a colon (``active:transit_step=0.05``).
        exploration_samples: samples of each ``exploration`` run, random Direction Sampling's excepted.
        random_samples: samples of each random Direction Sampling run of ``exploration`` (longer: it
            needs them to reach the highest coverage level).
        curve_points: log-spaced budgets of the coverage curves, from 10^3 to the run's samples.
        coverage_levels: the coverage levels whose samples ``exploration`` reports.
        error_budgets: the budgets of ``exploration``'s reaching errors.
    """

    runs: int = 5
    gb_samples: int = 20_000
    gb_eval_every: int = 400
    ds_budgets: tuple[int, ...] = (10_000, 50_000, 60_000, 100_000, 1_000_000)
    table3_samples: int = 60_000
    truth_samples: int = 3_000_000
    radii: tuple[float, ...] = (0.01, 0.05)
    cell: float = 0.1
    robot: str = "coman"
    explorers: tuple[str, ...] = (
        "ds",
        "active",
        "progress",
        "active:transit_step=0.05",
        "active:transit_step=0.2",
    )
    exploration_samples: int = 1_000_000
    random_samples: int = 2_000_000
    curve_points: int = 25
    coverage_levels: tuple[float, ...] = (0.5, 0.8, 0.85, 0.9)
    error_budgets: tuple[int, ...] = (10_000, 60_000, 100_000, 1_000_000)

    @classmethod
    def quick(cls, runs: int = 2) -> ExperimentProtocol:
        """A protocol small enough for a few minutes: fewer runs, smaller budgets and ground truth.

        Args:
            runs: runs per row.

        Returns:
            The protocol.
        """
        return cls(
            runs=runs,
            gb_samples=5_000,
            gb_eval_every=250,
            ds_budgets=(10_000, 30_000, 60_000),
            table3_samples=20_000,
            truth_samples=300_000,
            radii=(0.01, 0.05),
            exploration_samples=30_000,
            random_samples=60_000,
            curve_points=12,
            error_budgets=(10_000, 30_000),
        )
