"""Shared fixtures: robots are loaded once per session (Pinocchio models are cheap, xacro is not)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from gbds import Robot, load_robot

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session", autouse=True)
def cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """gbds's disk cache (the ground truth) in a temporary folder, for this process and its children."""
    folder = tmp_path_factory.mktemp("gbds-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GBDS_CACHE_DIR", str(folder))
        yield folder


@pytest.fixture(scope="session")
def coman() -> Robot:
    return load_robot("coman")


@pytest.fixture(scope="session")
def planar20() -> Robot:
    return load_robot(DATA / "planar20.urdf", task_axes="xy")
