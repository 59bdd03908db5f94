"""Shared fixtures: robots are loaded once per session (Pinocchio models are cheap, xacro is not)."""

from __future__ import annotations

import fcntl
import importlib.util
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar, cast

import pytest

from gbds import Robot, load_robot
from gbds.robot import descriptions

DATA = Path(__file__).parent / "data"
T = TypeVar("T")
#: docs/extending.md's complete examples, one file each, run by the tests as written.
EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def example(name: str) -> ModuleType:
    """The example ``docs/examples/NAME.py``, imported once as the module ``NAME``.

    Args:
        name: the file's name without ``.py``.

    Returns:
        The module.
    """
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


#: The first line of a child program that a test ends with Ctrl-C: SIGINT as a terminal gives it. A pytest
#: started in the background by a script (``pytest &``) hands its children SIGINT ignored, and Python then
#: never raises KeyboardInterrupt (the tests timed out so on some machines, never in CI).
CTRL_C = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"


def _run_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """This test run's temporary folder, shared by its pytest-xdist workers (each worker's own lies in it)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session", autouse=True)
def cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """gbds's disk cache (the ground truth, the block kernels' bindings) in a temporary folder of this test
    run, for this process and its children, one for all of the run's workers: a binding's numba cache is
    filed by the binding's path, so workers with caches of their own would each compile every block kernel
    (docs/performance.md, "The test suite")."""
    folder = _run_folder(tmp_path_factory) / "gbds-cache"
    folder.mkdir(exist_ok=True)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GBDS_CACHE_DIR", str(folder))
        yield folder


@pytest.fixture
def empty_cache() -> Iterator[None]:
    """A fresh xacro cache, so that a test sees xacro run."""
    saved = dict(descriptions._XACRO_CACHE)
    descriptions._XACRO_CACHE.clear()
    yield
    descriptions._XACRO_CACHE.clear()
    descriptions._XACRO_CACHE.update(saved)


#: The explorers whose kernels :func:`warm_kernels` compiles: those the tests' ``gbds`` subprocesses run.
WARM_METHODS = "ds,gb,active"
#: A cold compile of :data:`WARM_METHODS` under load, and more [s] (docs/performance.md, "Cold start").
WARM_TIMEOUT = 1800


def warm(test: T) -> T:
    """Mark a test that starts ``gbds explore`` in a subprocess: the kernels are warmed first
    (:func:`warm_kernels`, in its setup if it comes first), within a timeout above their cold compile.

    Args:
        test: the test function.

    Returns:
        The test, marked.
    """
    marked = pytest.mark.timeout(WARM_TIMEOUT)(pytest.mark.usefixtures("warm_kernels")(test))
    return cast(T, marked)


@pytest.fixture(scope="session")
def warm_kernels(cache_dir: Path) -> None:
    """The exploration kernels compiled once per test run (``gbds warmup``), before the tests that start
    ``gbds explore`` in a subprocess with a timeout: a cold compile under load takes minutes
    (docs/performance.md, "Cold start"), far more than such a test's own run. Of the run's pytest-xdist
    workers the first one warms, under a lock, and the others wait for it. The timeout here only guards
    against a hang."""
    done = cache_dir / "warmed"
    with (cache_dir / "warmup.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not done.exists():
            subprocess.run(
                [sys.executable, "-m", "gbds.cli", "warmup", "--method", WARM_METHODS],
                check=True,
                capture_output=True,
                timeout=WARM_TIMEOUT,
            )
            done.touch()


@pytest.fixture(scope="session")
def coman() -> Robot:
    return load_robot("coman")


@pytest.fixture(scope="session")
def planar20() -> Robot:
    return load_robot(DATA / "planar20.urdf", task_axes="xy")


def as_written_by_an_older_gbds(run_dir: str | Path, config: dict[str, Any]) -> None:
    """Write ``config`` as the config.json of a run folder of an older gbds, whose commit record has no
    ``files`` (a folder of this gbds refuses an edited config.json)."""
    (Path(run_dir) / "config.json").write_text(json.dumps(config))
    progress = json.loads((Path(run_dir) / "progress.json").read_text())
    progress.pop("files", None)
    (Path(run_dir) / "progress.json").write_text(json.dumps(progress))
