"""The experiments layer: the paper's protocols and numbers, sweeps of many runs, tables and figures."""

from gbds.experiments.figures import plot_active, plot_fig2a, plot_truth_and_discovered
from gbds.experiments.paper import PAPER, TABLE3_WEIGHTS
from gbds.experiments.protocol import EXPERIMENTS, ExperimentProtocol
from gbds.experiments.reproduction import ground_truth, reproduce
from gbds.experiments.sweep import Job, JobResult, executor_for, mean_std, run_job, run_sweep
from gbds.experiments.tables import write_results

__all__ = [
    "EXPERIMENTS",
    "PAPER",
    "TABLE3_WEIGHTS",
    "ExperimentProtocol",
    "Job",
    "JobResult",
    "executor_for",
    "ground_truth",
    "mean_std",
    "plot_active",
    "plot_fig2a",
    "plot_truth_and_discovered",
    "reproduce",
    "run_job",
    "run_sweep",
    "write_results",
]
