"""Learned IK within the collision-free set (gbds.ik.collision_free): the two-link arm and a wall."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from gbds.exceptions import InvalidInput, ModelFileError
from gbds.ik.solver import LearnedIK
from gbds.runs.config import RunConfig
from gbds.runs.run import explore
from tests.conftest import DATA
from tests.test_model_file import _entries, _rewrite


@pytest.fixture(scope="module")
def ik(tmp_path_factory: pytest.TempPathFactory) -> LearnedIK:
    out = tmp_path_factory.mktemp("arm") / "run"
    config = RunConfig(
        robot={"spec": str(DATA / "two_link_arm.urdf"), "task_axes": "xy", "home": [0.0, 0.0]},
        samples=3000,
        collisions="all",
        obstacles=str(DATA / "obstacles_wall.json"),
        eval_targets=[],
    )
    explore(config, out=out)
    return LearnedIK.from_run(out)


def test_answers_stay_free_and_stop_at_the_wall(ik: LearnedIK) -> None:
    """Targets beyond the wall's face (y = 0.6 m; the ball's centre stops at y = 0.55 m) end before it;
    targets in front of it are reached."""
    assert ik.checker is not None
    X = np.array([[0.6, 0.2], [0.9, -0.3], [0.5, 0.8], [0.0, 0.95]])
    for refine in ("none", "jacobian"):
        sol = ik.solve(X, refine=refine)
        assert sol.collision_free.all()
        assert np.all(sol.position[:, 1] <= 0.55 + 1e-3)
    sol = ik.solve(X, refine="jacobian")
    assert sol.reached[:2].all() and not sol.reached[2:].any()
    # the same map and refinement without the checks go through the wall
    free_of_checks = LearnedIK(ik.robot, ik.learner, ik.region).solve(X, refine="jacobian")
    assert free_of_checks.collision_free is None and free_of_checks.reached[2:].all()
    assert ik.checker.in_collision_batch(free_of_checks.q[2:]).all()


def test_feedback_is_refused_with_collision_checks(ik: LearnedIK) -> None:
    with pytest.raises(InvalidInput, match="feedback' does not check its probes"):
        ik.solve(np.array([0.6, 0.2]), refine="feedback")
    assert ik.solve(np.array([0.6, 0.2]), refine="jacobian").collision_free is True


def test_a_model_file_keeps_the_obstacles_and_reads_no_path_it_names(ik: LearnedIK, tmp_path: Path) -> None:
    """The exported file holds the wall as data: its answers are the run's and stop at the wall; an
    obstacle that names a path outside the file is refused, not read."""
    path = tmp_path / "arm.npz"
    ik.save(path)
    saved = LearnedIK.from_file(path)
    assert ik.checker is not None and saved.checker is not None
    assert saved.checker.mode == "all" and saved.checker.key() == ik.checker.key()
    assert [o.name for o in saved.checker.obstacles.items] == ["wall"]
    X = np.array([[0.6, 0.2], [0.9, -0.3], [0.5, 0.8], [0.0, 0.95]])
    for refine in ("none", "jacobian"):
        a, b = ik.solve(X, refine=refine), saved.solve(X, refine=refine)
        assert np.array_equal(a.q, b.q) and b.collision_free.all()
        assert not ik.checker.in_collision_batch(b.q).any()
    entries = _entries(path)
    scene = json.loads(str(entries["collisions.obstacles"]))
    scene["obstacles"][0] = {"name": "shelf", "shape": "mesh", "path": "../shelf.stl", "position": [0, 0, 0]}
    entries["collisions.obstacles"] = np.array(json.dumps(scene))
    with pytest.raises(ModelFileError, match=r"names a mesh the file does not hold \('\.\./shelf\.stl'\)"):
        LearnedIK.from_file(_rewrite(path, entries, reseal=True))


def test_a_model_file_without_collision_entries_has_no_checks(ik: LearnedIK, tmp_path: Path) -> None:
    path = tmp_path / "free.npz"
    LearnedIK(ik.robot, ik.learner, ik.region).save(path)
    assert not any(k.startswith("collisions.") for k in _entries(path))
    assert int(_entries(path)["format_version"]) == 1
    assert LearnedIK.from_file(path).checker is None


def test_a_mesh_obstacle_travels_in_the_model_file(tmp_path: Path) -> None:
    """The wall as a mesh: the model file holds its bytes, so the checks stand after the run folder and
    the original mesh are gone."""
    import shutil

    import trimesh

    from tests.test_collisions import arm_config

    trimesh.creation.box(extents=(4.0, 1.0, 0.5)).export(tmp_path / "wall.stl")
    item = {"name": "wall", "shape": "mesh", "path": "wall.stl", "position": [0.0, 1.1, 0.0]}
    (tmp_path / "wall.json").write_text(json.dumps({"obstacles": [item]}))
    explore(arm_config(samples=5, obstacles=str(tmp_path / "wall.json")), out=tmp_path / "run")
    LearnedIK.from_run(tmp_path / "run").save(tmp_path / "arm.npz")
    shutil.rmtree(tmp_path / "run")
    (tmp_path / "wall.stl").unlink()
    checker = LearnedIK.from_file(tmp_path / "arm.npz").checker
    assert checker is not None and checker.obstacles.items[0].shape == "mesh"
    q_plus, _, cut = checker.last_free(np.zeros(2), np.array([1.2, 0.0]))
    assert cut and q_plus[0] <= math.asin(0.55)


def test_obstacles_of_no_file_are_not_saved(ik: LearnedIK, tmp_path: Path) -> None:
    """Obstacles built in code have no file to copy: saving them is refused, not silently dropped."""
    from gbds.robot.collision_coal import CoalBackend
    from gbds.robot.obstacles import Obstacles

    checker = CoalBackend(ik.robot, "all", Obstacles(floor=-5.0))
    with pytest.raises(InvalidInput, match="only obstacles read from an obstacles file"):
        LearnedIK(ik.robot, ik.learner, ik.region, checker=checker).save(tmp_path / "x.npz")
    assert not (tmp_path / "x.npz").exists()
