"""Shared fixtures: robots are loaded once per session (Pinocchio models are cheap, xacro is not)."""

from __future__ import annotations

from pathlib import Path

import pytest

from gbds import Robot, load_robot

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def coman() -> Robot:
    return load_robot("coman")


@pytest.fixture(scope="session")
def planar20() -> Robot:
    return load_robot(DATA / "planar20.urdf", task_axes="xy")
