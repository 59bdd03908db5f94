"""Shared fixtures: robots are loaded once per session (Pinocchio models are cheap, xacro is not)."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest

from gbds import Robot, load_robot
from gbds.robot import descriptions

DATA = Path(__file__).parent / "data"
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


@pytest.fixture(scope="session", autouse=True)
def cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """gbds's disk cache (the ground truth) in a temporary folder, for this process and its children."""
    folder = tmp_path_factory.mktemp("gbds-cache")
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


@pytest.fixture(scope="session")
def coman() -> Robot:
    return load_robot("coman")


@pytest.fixture(scope="session")
def planar20() -> Robot:
    return load_robot(DATA / "planar20.urdf", task_axes="xy")
