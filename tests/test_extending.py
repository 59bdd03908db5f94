"""docs/extending.md's explorer, as written in docs/examples/box_goals.py: one file on the KernelExplorer
base runs on the compiled path, checkpoints and resumes bit for bit through the base's state; and a lab's
kernels compiled once leave every other run working when their module is gone."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import warnings
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from gbds import RunConfig, explore
from gbds._io import cache_folder
from gbds.exceptions import CorruptRun
from gbds.runs.config import build
from gbds.runs.folder import RunFolder
from gbds.runs.loop import Loop
from gbds.runs.run import resume
from tests.test_run import _cli, assert_identical

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "docs" / "examples" / "box_goals.py"


def _module(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def box() -> ModuleType:
    return _module(EXAMPLE, "box_goals")


def test_the_example_explorer_takes_the_compiled_path_and_learns(box: ModuleType, tmp_path: Path) -> None:
    config = RunConfig(samples=6000, eval_every=3000, checkpoint_every=3000, seed=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a run that falls back to the generic loop warns
        loop = Loop(build(config, explorer=box.BoxGoals(half_width=0.3)))
        assert loop.compiled_path() is not None
        result = explore(config, explorer=box.BoxGoals(half_width=0.3), out=tmp_path / "a")
    errors = [e["mean_error_m"] for e in result.evaluations]
    assert errors[-1] < errors[0] and errors[-1] < 0.05  # grid45 after 6000 samples
    assert RunFolder.open(tmp_path / "a").config["explorer"]["method"] == "box"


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
        return RunConfig(samples=samples, eval_every=1000, checkpoint_every=1000, seed=4)

    explore(config(3000), explorer=box.BoxGoals(), out=tmp_path / "whole")
    explore(config(2000), explorer=box.BoxGoals(), out=tmp_path / "part")
    resume(tmp_path / "part", build(config(3000), explorer=box.BoxGoals()), samples=3000)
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
