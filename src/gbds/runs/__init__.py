"""The runs layer: a run's configuration and the one place it becomes objects, the reaching error of the
learning curve, the run folder on disk, the sample loop, and explore / resume."""

from gbds.runs.config import Components, RunConfig, build, method_names
from gbds.runs.evaluation import reaching_errors
from gbds.runs.folder import SAMPLE_COLUMNS, RunFolder
from gbds.runs.loop import Loop, Observer
from gbds.runs.run import RunResult, check_explorer, explore, open_run, resume

__all__ = [
    "SAMPLE_COLUMNS",
    "Components",
    "Loop",
    "Observer",
    "RunConfig",
    "RunFolder",
    "RunResult",
    "build",
    "check_explorer",
    "explore",
    "method_names",
    "open_run",
    "reaching_errors",
    "resume",
]
