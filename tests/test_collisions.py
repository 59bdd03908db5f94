"""Exploration with collision checks (gbds.runs.collisions and the loop): commands cut at the first
contact, the run folder's copies of the matrix and the obstacles, resume bit for bit, every explorer."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from gbds.exceptions import CorruptRun, InvalidInput, UnsupportedRobot
from gbds.exploration.explorer import EVENT_CUT
from gbds.robot.collision_coal import DEFAULT_TOL, CoalBackend
from gbds.robot.loading import load_robot
from gbds.runs.collisions import MATRIX_COPY, OBSTACLES_COPY, build_checker
from gbds.runs.config import RunConfig
from gbds.runs.copies import run_components
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore, resume
from tests.conftest import DATA
from tests.test_run import all_bits, assert_identical

ARM = str(DATA / "two_link_arm.urdf")
WALL = str(DATA / "obstacles_wall.json")


class FixedCommand:
    """An inverse estimate that always commands the same posture: the loop's command is known."""

    def __init__(self, q: ArrayLike, n_task: int = 2) -> None:
        self.q = np.asarray(q, dtype=np.float64)
        self._k = n_task

    @property
    def n_task(self) -> int:
        return self._k

    @property
    def n_joints(self) -> int:
        return len(self.q)

    def predict(self, x: ArrayLike) -> NDArray[np.float64]:
        return self.q.copy()

    def predict_batch(self, X: ArrayLike) -> NDArray[np.float64]:
        return np.tile(self.q, (len(np.asarray(X)), 1))

    def update(self, x: ArrayLike, q: ArrayLike, weight: float) -> None:
        pass

    def state(self) -> dict[str, NDArray[Any]]:
        return {"q": self.q, "k": np.array(self._k)}

    @classmethod
    def from_state(cls, state: Mapping[str, ArrayLike]) -> FixedCommand:
        return cls(state["q"], int(np.asarray(state["k"])))


def arm_config(**kw: Any) -> RunConfig:
    opts: dict[str, Any] = {
        "robot": {"spec": ARM, "task_axes": "xy", "home": [0.0, 0.0]},
        "method": "ds",
        "samples": 40,
        "sigma": 0.0,  # no noise: the command is the learner's
        "collisions": "all",
        "obstacles": WALL,
        "collision_backend": "coal",  # the exact backend: the cut lands within its tolerance of the contact
        "eval_targets": [],
        "home_period": 1000,
    }
    opts.update(kw)
    return RunConfig(**opts)


def test_a_command_into_the_wall_is_cut_at_the_first_contact(tmp_path: Path) -> None:
    """The arm commanded to j1 = 1.2 rad from its home at 0 meets the wall y = 0.6 m with its ball
    (radius 0.05 m, 1 m from the axis) at sin(j1) = 0.55: it stops there, and stays there."""
    contact = math.asin(0.55)
    explore(arm_config(), out=tmp_path / "run", learner=FixedCommand([1.2, 0.0]))
    run = RunFolder.open(tmp_path / "run")
    samples = run.samples()
    q, x, event = samples["q"], samples["x"], samples["event"]
    assert event[0] & EVENT_CUT == 0 and q[0].tolist() == [0.0, 0.0]  # the home sample
    assert np.all(event[1:] & EVENT_CUT)
    assert np.all(contact - DEFAULT_TOL <= q[1:, 0]) and np.all(q[1:, 0] <= contact)
    assert np.all(q[1:, 1] == 0.0)
    robot = load_robot(ARM, task_axes="xy", home=[0.0, 0.0])
    assert np.allclose(x, robot.fk_batch(q), atol=1e-6)  # x+ = FK(q+) (samples are stored as float32)
    checker = run_components(run).checker
    assert checker is not None and not checker.in_collision_batch(q).any()
    # without collisions the same command is executed as it is
    free = explore(arm_config(collisions="none", obstacles=None), learner=FixedCommand([1.2, 0.0]))
    assert free.samples == 40


def test_the_run_keeps_the_matrix_and_the_obstacles_and_rebuilds_the_checker(tmp_path: Path) -> None:
    explore(arm_config(samples=5), out=tmp_path / "run")
    run = RunFolder.open(tmp_path / "run")
    assert (run.path / MATRIX_COPY).is_file()
    assert json.loads((run.path / OBSTACLES_COPY).read_text()) == json.loads(Path(WALL).read_text())
    checker = run_components(run).checker
    assert checker is not None and checker.obstacles.items[0].name == "wall"
    assert checker.obstacles.source == run.path / OBSTACLES_COPY
    (run.path / MATRIX_COPY).write_bytes(b"not a matrix")
    with pytest.raises(CorruptRun, match="collision matrix.*SHA-256"):
        run_components(run)
    (run.path / MATRIX_COPY).unlink()
    with pytest.raises(CorruptRun, match="collision matrix, collision_matrix.npz, is missing"):
        run_components(run)


def test_collision_options_are_checked() -> None:
    with pytest.raises(InvalidInput, match="collisions must be one of none, self, all"):
        RunConfig(collisions="yes")
    with pytest.raises(InvalidInput, match="obstacles must be given with collisions 'all'"):
        RunConfig(collisions="self", obstacles=WALL)
    with pytest.raises(InvalidInput, match="obstacles must be given with collisions 'all'"):
        RunConfig(collisions="all")


def test_a_home_in_collision_is_refused() -> None:
    with pytest.raises(InvalidInput, match="home posture is in collision .*link2-wall"):
        explore(arm_config(robot={"spec": ARM, "task_axes": "xy", "home": [1.0, 0.0]}))


@pytest.mark.parametrize("method", ["ds", "active", "gb", "progress"])
def test_coman_with_self_collisions_resumes_bit_for_bit_and_never_collides(
    tmp_path: Path, method: str
) -> None:
    # the paper's two explorers by the default backend, in the compiled loop; active and progress by coal's
    # generic loop: the block bound to the geometric cut is the same code for every explorer, and each
    # explorer's binding costs 20-30 s of compilation on CI's empty caches
    backend = "geometric" if method in ("ds", "gb") else "coal"
    opts: dict[str, Any] = {"method": method, "collisions": "self", "collision_backend": backend}
    opts.update(checkpoint_every=500, eval_every=500, eval_targets=[])
    explore(RunConfig(samples=1000, **opts), out=tmp_path / "full")
    explore(RunConfig(samples=500, **opts), out=tmp_path / "part")
    resume(tmp_path / "part", samples=1000)
    assert_identical(tmp_path / "full", tmp_path / "part")
    q = all_bits(tmp_path / "full")["sample.q"]
    robot = load_robot("coman")
    # an independent check of every enabled pair (a checker of its own, not the run's)
    assert not CoalBackend(robot).in_collision_batch(q).any()


def test_the_cli_takes_the_collision_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from gbds.cli.main import main

    assert main(["explore", "coman", "--collisions", "all", "--out", str(tmp_path / "a"), "--quiet"]) != 0
    assert "--obstacles must be given with collisions 'all'" in capsys.readouterr().err
    args = ["explore", ARM, "--task-axes", "xy", "--home", "0,0", "--samples", "300"]
    args += ["--collisions", "all", "--obstacles", WALL, "--out", str(tmp_path / "b"), "--quiet"]
    assert main(args) == 0
    config = json.loads((tmp_path / "b" / "config.json").read_text())
    assert (
        config["collisions"]["mode"] == "all"
        and config["resolved"]["collisions"]["obstacles"]["copy"] == OBSTACLES_COPY
    )


def test_a_mesh_obstacle_is_copied_with_its_file_and_checks_the_same(tmp_path: Path) -> None:
    """The wall as a mesh in a folder of its own: the run keeps the mesh beside its copy of the file, and
    the rebuilt checker stops the arm at the same posture after the original is gone."""
    import trimesh

    scene = tmp_path / "scene"
    (scene / "meshes").mkdir(parents=True)
    trimesh.creation.box(extents=(4.0, 1.0, 0.5)).export(scene / "meshes" / "wall.stl")
    item = {"name": "wall", "shape": "mesh", "path": "meshes/wall.stl", "position": [0.0, 1.1, 0.0]}
    (scene / "wall.json").write_text(json.dumps({"obstacles": [item]}))
    explore(arm_config(samples=5, obstacles=str(scene / "wall.json")), out=tmp_path / "run")
    copy = json.loads((tmp_path / "run" / OBSTACLES_COPY).read_text())
    assert copy["obstacles"][0]["path"] == "00-wall.stl"
    for f in (scene / "meshes" / "wall.stl", scene / "wall.json"):
        f.unlink()
    checker = run_components(RunFolder.open(tmp_path / "run")).checker
    assert checker is not None
    q_plus, _, cut = checker.last_free(np.zeros(2), np.array([1.2, 0.0]))
    assert cut and math.asin(0.55) - DEFAULT_TOL <= q_plus[0] <= math.asin(0.55)
    # the mesh copy moved 0.2 m, or scaled: the folder is refused, naming the copy
    mesh = tmp_path / "run" / "obstacles" / "00-wall.stl"
    trimesh.creation.box(extents=(4.0, 1.0, 0.5)).apply_translation((0.0, 0.2, 0.0)).export(mesh)
    with pytest.raises(CorruptRun, match=r"obstacles/00-wall\.stl has changed since the run wrote it"):
        RunFolder.open(tmp_path / "run")


def test_the_geometric_backend_refuses_a_mesh_obstacle_too_large_for_its_cover(tmp_path: Path) -> None:
    """Files are data: a 4 m wall as a mesh would take the sphere cover's fit more than 24 GB at its
    default error; the backend refuses it, naming the obstacle, and takes it as a box."""
    import trimesh

    robot = load_robot(ARM, task_axes="xy", home=[0.0, 0.0])
    trimesh.creation.box(extents=(4.0, 1.0, 0.5)).export(tmp_path / "wall.stl")
    item = {"name": "wall", "shape": "mesh", "path": "wall.stl", "position": [0.0, 1.1, 0.0]}
    (tmp_path / "mesh.json").write_text(json.dumps({"obstacles": [item]}))
    with pytest.raises(UnsupportedRobot, match=r"wall.*too large for a sphere cover.*coal backend"):
        build_checker("all", robot, str(tmp_path / "mesh.json"), backend="geometric")
    checker = build_checker("all", robot, WALL, backend="geometric")  # the same wall as a box
    assert checker is not None
    assert checker.last_free(np.zeros(2), np.array([1.2, 0.0]))[2]  # the arm is stopped at the wall
