"""docs/extending.md's explorer, as written in docs/examples/box_goals.py: one file on the KernelExplorer
base runs on the compiled path, checkpoints and resumes bit for bit through the base's state; and a lab's
kernels compiled once leave every other run working when their module is gone."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from gbds import RunConfig, explore
from gbds._io import cache_folder
from gbds.exceptions import CorruptRun, GbdsWarning
from gbds.exploration.registry import EXPLORERS
from gbds.exploration.targets import load_targets
from gbds.ik.solver import LearnedIK
from gbds.learning.registry import LEARNERS
from gbds.robot.task_spaces import TASK_SPACES
from gbds.runs.config import build
from gbds.runs.folder import RunFolder
from gbds.runs.loop import Loop
from gbds.runs.run import resume
from tests.conftest import EXAMPLES, example
from tests.test_registry import _package
from tests.test_run import _cli, assert_identical

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = EXAMPLES / "box_goals.py"


@pytest.fixture(scope="module")
def box() -> Iterator[ModuleType]:
    module = example("box_goals")
    EXPLORERS.register("box", module.BoxGoals)  # the one registry line
    yield module
    EXPLORERS.unregister("box")  # the other tests see the built-in explorers alone


def test_the_example_explorer_takes_the_compiled_path_and_learns(box: ModuleType, tmp_path: Path) -> None:
    config = RunConfig(explorer={"method": "box", "half_width": 0.3}, samples=6000, eval_every=3000, seed=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a run that falls back to the generic loop warns
        loop = Loop(build(config))
        assert isinstance(loop.explorer, box.BoxGoals) and loop.compiled_path() is not None
        result = explore(config, out=tmp_path / "a")
    errors = [e["mean_error_m"] for e in result.evaluations]
    assert errors[-1] < errors[0] and errors[-1] < 0.05  # grid45 after 6000 samples
    recorded = RunFolder.open(tmp_path / "a").config
    assert recorded["explorer"] == {
        "method": "box",
        "half_width": 0.3,
        "step_width": 0.05,
        "home_period": 100,
    }


def test_the_base_checkpoints_the_example_by_its_fields(box: ModuleType) -> None:
    a, b = box.BoxGoals(), box.BoxGoals()
    home = np.array([0.1, -0.2, 0.3])
    a.start(home, np.random.default_rng(0))
    b.start(home, np.random.default_rng(1))
    for _ in range(150):
        a.observe(a.propose().x_star * 0.98)
    state = a.state()
    assert set(state) == {"x_home", "x_star", "goal", "t", "rng"}
    assert a.config() == {"method": "box", "half_width": 0.5, "step_width": 0.05, "home_period": 100}
    b.set_state(state)
    for _ in range(300):
        pa, pb = a.propose(), b.propose()
        assert np.array_equal(pa.x_star, pb.x_star) and pa.event == pb.event
        a.observe(pa.x_star * 0.98)
        b.observe(pa.x_star * 0.98)
    with pytest.raises(CorruptRun, match="'goal' has shape"):
        b.set_state({**state, "goal": np.zeros(4)})
    with pytest.raises(CorruptRun, match="no entry 't'"):
        b.set_state({k: v for k, v in state.items() if k != "t"})


def test_a_resumed_example_run_is_the_whole_run(box: ModuleType, tmp_path: Path) -> None:
    def config(samples: int) -> RunConfig:
        return RunConfig(method="box", samples=samples, eval_every=1000, checkpoint_every=1000, seed=4)

    explore(config(3000), out=tmp_path / "whole")
    explore(config(2000), out=tmp_path / "part")
    resume(tmp_path / "part", samples=3000)
    assert_identical(tmp_path / "whole", tmp_path / "part")


def test_kernels_of_a_module_that_is_gone_leave_other_runs_working(tmp_path: Path) -> None:
    """numba's cache must not tie every later run to a lab module that compiled once (it did, when the
    block kernel took the explorer's kernels as arguments and was cached under their dispatchers)."""
    lab = tmp_path / "lab"
    lab.mkdir()
    (lab / "gone_explorer.py").write_text(EXAMPLE.read_text().replace('name = "box"', 'name = "gone"'))
    env = {**os.environ, "PYTHONPATH": f"{lab}{os.pathsep}{ROOT}"}
    code = (
        "import gbds, gone_explorer as g; "
        "gbds.explore(gbds.RunConfig(samples=500, eval_targets=[]), explorer=g.BoxGoals())"
    )
    command = [sys.executable, "-W", "error::gbds.GbdsWarning", "-c", code]
    subprocess.run(command, env=env, check=True, timeout=600)
    bindings = [
        p for p in cache_folder("kernels").glob("gbds_block_*.py") if "gone_explorer" in p.read_text()
    ]
    assert bindings  # the lab's kernels were bound and compiled in a cached module of their own
    (lab / "gone_explorer.py").unlink()
    try:
        run = subprocess.run(
            [*_cli("explore", "coman", "--samples", "500", "--quiet", "--out", str(tmp_path / "after"))],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert run.returncode == 0, run.stderr
    finally:
        for p in bindings:
            p.unlink()


def test_the_guide_shows_each_example_as_its_file() -> None:
    guide = (ROOT / "docs" / "extending.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", guide, flags=re.S)
    files = [EXAMPLES / f"{n}.py" for n in ("box_goals", "nearest_posture", "joint_wall", "approach")]
    assert blocks == [f.read_text() for f in files]


def test_a_labs_package_runs_the_example_explorer_compiled_from_the_cli(
    box: ModuleType, tmp_path: Path
) -> None:
    site = tmp_path / "site"
    _package(
        site, "gbds.explorers", {"box": "theirlab.box_goals:BoxGoals"}, {"box_goals": EXAMPLE.read_text()}
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    args = ["explore", "coman", "--method", "box", "--half-width", "0.3", "--samples", "2000", "--quiet"]
    run = subprocess.run(
        [*_cli(*args, "--out", str(tmp_path / "run"))], env=env, capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, run.stderr
    assert "sample by sample" not in run.stderr  # the compiled path: the generic loop would say so
    config = RunFolder.open(tmp_path / "run").config
    assert config["explorer"] == {"method": "box", "half_width": 0.3, "step_width": 0.05, "home_period": 100}


def test_the_example_learner_runs_in_the_generic_loop_and_says_so(tmp_path: Path) -> None:
    nearest = example("nearest_posture")
    LEARNERS.register("nearest", nearest.NearestPosture)
    try:
        config = RunConfig(
            learner={"kind": "nearest", "spacing": 0.05}, samples=3000, eval_every=1000, seed=1
        )
        with pytest.warns(GbdsWarning, match="the learner NearestPosture ships no kernels"):
            result = explore(config, out=tmp_path / "run")
    finally:
        LEARNERS.unregister("nearest")
    assert isinstance(result.learner, nearest.NearestPosture) and len(result.learner.X) > 50
    assert result.evaluations[-1]["mean_error_m"] < result.evaluations[0]["mean_error_m"]
    assert RunFolder.open(tmp_path / "run").config["learner"] == {
        "kind": "nearest",
        "spacing": 0.05,
        "rate": 0.5,
    }


def test_the_example_task_space_runs_compiled_resumes_and_saves(tmp_path: Path) -> None:
    approach = example("approach")
    TASK_SPACES.register("approach", approach.Approach)  # the one registry line

    def config(axes: str, samples: int) -> RunConfig:
        robot = {"spec": "panda", "task_axes": axes}
        return RunConfig(robot=robot, samples=samples, eval_every=1000, checkpoint_every=1000, seed=3)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a run that falls back to the generic loop warns
            assert Loop(build(config("approach", 2000))).compiled_path() is not None
            explore(config("approach", 2000), out=tmp_path / "approach")
        explore(config("xyz+z", 2000), out=tmp_path / "z")
        explore(config("approach", 1000), out=tmp_path / "part")
        resume(tmp_path / "part", samples=2000)
        assert_identical(tmp_path / "approach", tmp_path / "part")
        run = RunFolder.open(tmp_path / "approach")
        assert run.config["robot"] == {"spec": "panda", "task_axes": "approach"}
        # the axis kind's kernels: the samples of an xyz+z run, bit for bit
        assert np.array_equal(run.samples()["x"], RunFolder.open(tmp_path / "z").samples()["x"])
        ik = LearnedIK.from_run(tmp_path / "approach")
        ik.save(tmp_path / "approach.npz")
        saved = LearnedIK.from_file(tmp_path / "approach.npz")
        space = saved.robot.task_space
        assert (
            isinstance(space, approach.Approach) and space.describe() == "approach (approach, s = 0.3 m/rad)"
        )
        X = load_targets("poses81", saved.robot)[:9]
        assert np.array_equal(saved.solve(X).q, ik.solve(X).q)
    finally:
        TASK_SPACES.unregister("approach")


def test_a_labs_package_adds_the_example_task_space_to_the_cli(tmp_path: Path) -> None:
    site = tmp_path / "site"
    text = (EXAMPLES / "approach.py").read_text()
    _package(site, "gbds.task_spaces", {"approach": "theirlab.approach:Approach"}, {"approach": text})
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run(
        [*_cli("info", "panda", "--task-axes", "approach", "--json")],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    info = json.loads(run.stdout)
    assert info["task_space"] == "approach (approach, s = 0.3 m/rad)"
    assert info["task_coordinates"] == ["x", "y", "z", "nx", "ny", "nz"]
