"""The paper's experiments and the protocol of a reproduction: how many runs, budgets and sizes.

Fig. 2a (Goal Babbling's learning curve), Table 1 (discovered workspace and grid45 error of Direction
Sampling by budget), Table 2 (the five test grids by budget), Table 3 (noise weights against discovered
workspace), and ``active`` (active against random Direction Sampling).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["EXPERIMENTS", "ExperimentProtocol"]

EXPERIMENTS = ("fig2a", "table1", "table2", "table3", "active")
"""The experiments :func:`~gbds.experiments.reproduction.reproduce` knows, by name."""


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
    """

    runs: int = 5
    gb_samples: int = 20_000
    gb_eval_every: int = 400
    ds_budgets: tuple[int, ...] = (10_000, 50_000, 60_000, 100_000, 1_000_000)
    table3_samples: int = 60_000
    truth_samples: int = 3_000_000
    radii: tuple[float, ...] = (0.01, 0.05)
    cell: float = 0.1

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
        )
