"""The runs layer: a run's configuration and the one place it becomes objects, the reaching error of the
learning curve, the run folder on disk (its lock, its commit record, its copies), the sample loop,
explore / resume, and the warm-up of a first run's kernels."""

from gbds.runs.config import (
    Components,
    RunConfig,
    build,
    bytes_per_sample,
    estimate_bytes,
    eval_target_names,
    method_names,
)
from gbds.runs.copies import load_run_robot, load_run_targets, run_components, training_targets
from gbds.runs.evaluation import reaching_errors
from gbds.runs.folder import SAMPLE_COLUMNS, RunFolder
from gbds.runs.loop import Loop, Observer
from gbds.runs.run import RunResult, check_explorer, config_differences, explore, learner_at, open_run, resume
from gbds.runs.warmup import compiled_before, compiled_for, warm_up

__all__ = [
    "SAMPLE_COLUMNS",
    "Components",
    "Loop",
    "Observer",
    "RunConfig",
    "RunFolder",
    "RunResult",
    "build",
    "bytes_per_sample",
    "check_explorer",
    "compiled_before",
    "compiled_for",
    "config_differences",
    "estimate_bytes",
    "eval_target_names",
    "explore",
    "learner_at",
    "load_run_robot",
    "load_run_targets",
    "method_names",
    "open_run",
    "reaching_errors",
    "resume",
    "run_components",
    "training_targets",
    "warm_up",
]
