"""Collision backends (gbds.robot.collision, collision_backends, and their use by gbds.runs.collisions): a
backend of the test's own, registered by one line, builds a run's checks, is recorded in the run folder and
rebuilt on resume; unknown names and parameters are one clear error."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gbds.exceptions import InvalidInput
from gbds.exploration.explorer import EVENT_CUT
from gbds.robot.collision import CollisionChecker
from gbds.robot.collision_backends import COLLISION_BACKENDS, DEFAULT_BACKEND, UNNAMED_BACKEND
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_geometric import GeometricBackend
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from gbds.runs.collisions import MATRIX_COPY, build_checker
from gbds.runs.config import RunConfig
from gbds.runs.copies import run_components
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore, resume
from tests.conftest import DATA, as_written_by_an_older_gbds, example
from tests.test_run import all_bits, assert_identical

ARM = str(DATA / "two_link_arm.urdf")


JointWall = example("joint_wall").JointWall  # docs/extending.md's backend
COLLISION_BACKENDS.register("joint-wall", JointWall)  # the one registry line of a new backend


def arm() -> Robot:
    return load_robot(ARM, task_axes="xy", home=[0.0, 0.0])


def arm_config(**kw: Any) -> RunConfig:
    opts: dict[str, Any] = {
        "robot": {"spec": ARM, "task_axes": "xy", "home": [0.0, 0.0]},
        "method": "ds",
        "samples": 600,
        "collisions": "self",
        "eval_targets": [],
        "checkpoint_every": 300,
        "eval_every": 300,
    }
    opts.update(kw)
    return RunConfig(**opts)


def wall_checker(robot: Robot) -> CollisionChecker | None:
    return build_checker("self", robot, None, backend="joint-wall", parameters={"wall": 0.3})


def test_the_backends_are_the_protocol_and_geometric_is_the_default() -> None:
    robot = arm()
    assert DEFAULT_BACKEND == "geometric" and COLLISION_BACKENDS["geometric"] is GeometricBackend
    assert UNNAMED_BACKEND == "coal" and COLLISION_BACKENDS["coal"] is CoalBackend
    assert isinstance(CoalBackend(robot, samples=0), CollisionChecker)
    assert isinstance(JointWall(robot), CollisionChecker) and not isinstance(robot, CollisionChecker)
    checker = wall_checker(robot)
    assert isinstance(checker, JointWall) and checker.wall == 0.3 and checker.mode == "self"
    assert type(build_checker("self", robot, None)) is GeometricBackend  # no backend named: the fast one
    assert RunConfig(collisions="self").collisions["backend"] == "geometric"


def test_a_backend_of_its_own_cuts_the_commands_is_recorded_and_resumes_bit_for_bit(tmp_path: Path) -> None:
    robot = arm()
    explore(arm_config(), out=tmp_path / "full", robot=robot, checker=wall_checker(robot))
    explore(arm_config(samples=300), out=tmp_path / "part", robot=robot, checker=wall_checker(robot))
    data = json.loads((tmp_path / "part" / "config.json").read_text())
    assert data["resolved"]["collisions"] == {
        "backend": {"kind": "joint-wall", "parameters": {"wall": 0.3}},
        "matrix": None,
    }
    assert not (tmp_path / "part" / MATRIX_COPY).exists()
    resume(tmp_path / "part", samples=600)  # the checks rebuilt from the record: JointWall(wall=0.3)
    assert_identical(tmp_path / "full", tmp_path / "part")
    bits = all_bits(tmp_path / "full")
    assert bits["sample.q"][:, 0].max() <= 0.3 and np.any(bits["sample.event"] & EVENT_CUT)
    free = explore(arm_config(collisions="none"), out=tmp_path / "free", robot=robot)
    assert free.samples == 600 and all_bits(tmp_path / "free")["sample.q"][:, 0].max() > 0.3  # the wall binds
    rebuilt = run_components(RunFolder.open(tmp_path / "part")).checker
    assert isinstance(rebuilt, JointWall) and rebuilt.wall == 0.3


def test_coal_records_its_parameters_and_a_folder_without_a_backend_is_coal(tmp_path: Path) -> None:
    robot = arm()
    checker = build_checker("self", robot, None, backend="coal", parameters={"step": 0.01})
    explore(
        arm_config(samples=5, collision_backend="coal"), out=tmp_path / "run", robot=robot, checker=checker
    )
    path = tmp_path / "run" / "config.json"
    data = json.loads(path.read_text())
    record = data["resolved"]["collisions"]
    assert record["backend"] == {"kind": "coal", "parameters": {"tol": 1e-3, "step": 0.01}}
    rebuilt = run_components(RunFolder.open(tmp_path / "run")).checker
    assert isinstance(rebuilt, CoalBackend) and rebuilt.parameters() == {"tol": 1e-3, "step": 0.01}
    del record["backend"], data["collisions"]["backend"]  # what a run folder made before backends had names
    as_written_by_an_older_gbds(tmp_path / "run", data)
    old_components = run_components(RunFolder.open(tmp_path / "run"))
    assert old_components.config.collisions["backend"] == "coal"  # not today's default
    old = old_components.checker
    assert isinstance(old, CoalBackend) and old.parameters() == CoalBackend(robot, samples=0).parameters()
    assert old.key() == rebuilt.key()  # the same matrix, from the same copy


def test_an_unknown_backend_or_parameter_is_one_error_naming_the_valid_ones(tmp_path: Path) -> None:
    robot = arm()
    with pytest.raises(
        InvalidInput, match=r"^unknown collision backend 'spheres'; valid: coal, geometric, joint-wall$"
    ):
        build_checker("self", robot, None, backend="spheres")
    with pytest.raises(
        InvalidInput, match="backend 'coal' has no parameter 'wall'; its parameters: samples, seed"
    ):
        build_checker("self", robot, None, backend="coal", parameters={"wall": 0.3})
    explore(arm_config(samples=5), out=tmp_path / "run", robot=robot, checker=wall_checker(robot))
    path = tmp_path / "run" / "config.json"
    data = json.loads(path.read_text())
    data["resolved"]["collisions"]["backend"]["kind"] = "spheres"  # a run of a gbds with another backend
    as_written_by_an_older_gbds(tmp_path / "run", data)
    with pytest.raises(InvalidInput, match="unknown collision backend 'spheres'; valid: coal"):
        run_components(RunFolder.open(tmp_path / "run"))


def test_a_checker_of_no_registered_backend_makes_no_run_folder(tmp_path: Path) -> None:
    Unregistered = type("Unregistered", (JointWall,), {})  # a subclass is not its registered parent
    robot = arm()
    with pytest.raises(InvalidInput, match="Unregistered is not a registered collision backend"):
        explore(arm_config(samples=5), out=tmp_path / "run", robot=robot, checker=Unregistered(robot))
    assert not (tmp_path / "run").exists()
    assert explore(arm_config(samples=5), robot=robot, checker=Unregistered(robot)).samples == 5  # in memory


def test_the_configs_section_chooses_the_backend_and_its_parameters(tmp_path: Path) -> None:
    section = {"backend": "joint-wall", "parameters": {"wall": 0.3}, "mode": "self"}
    explore(arm_config(collisions=section), out=tmp_path / "run")
    data = json.loads((tmp_path / "run" / "config.json").read_text())
    assert data["collisions"] == {**section, "obstacles": None}
    assert data["resolved"]["collisions"]["backend"] == {"kind": "joint-wall", "parameters": {"wall": 0.3}}
    assert all_bits(tmp_path / "run")["sample.q"][:, 0].max() <= 0.3
    with pytest.raises(InvalidInput, match="unknown collision backend 'spheres'; valid: coal"):
        RunConfig(collisions={"backend": "spheres", "mode": "self"})
    with pytest.raises(InvalidInput, match="parameters must be an object"):
        RunConfig(collisions={"backend": "coal", "parameters": [1], "mode": "self"})
