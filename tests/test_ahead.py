"""The block kernel compiled ahead in a second process (:mod:`gbds.runs.ahead`): typed as the run's, never
a kernel the run compiles too, never a change of the run's results, never a process left behind."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path
from types import ModuleType
from typing import Any

import numba
import numpy as np
import pytest
from numpy.typing import NDArray

from gbds.exceptions import InvalidInput
from gbds.robot.spec import load_robot_spec
from gbds.runs import _compiled
from gbds.runs.ahead import block_arguments, start_ahead
from gbds.runs.config import RunConfig, build
from gbds.runs.folder import RunFolder
from gbds.runs.loop import Loop, _buffers
from gbds.runs.run import explore

#: Small kernels that the run's map and the child's block both call early: each goes to whichever
#: process reaches it first, and at times to both (harmless: the same cache entry, written atomically).
SHARED_EARLY = {"gbds.learning._llm_grid.grid_dim", "gbds._hashgrid.slot"}
SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _bench_cold() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_cold", SCRIPTS / "bench_cold.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _real_arguments(config: RunConfig) -> tuple[object, ...]:
    """The arguments of a run's first block call, as the run builds them (its robot probed, its map built)."""
    loop = Loop(build(config))
    path = _compiled.CompiledPath(loop)
    buf = _buffers(0, loop.robot.n_joints, loop.robot.n_task)
    b = (buf["q"], buf["x"], buf["x_star"], buf["weight"], buf["event"])
    s = _compiled.loop_arrays(loop.robot.home, loop.q_prev, loop.q_from, loop.x_prev, loop.x_star_prev)
    return path.arguments(b, s, 0, 0)


@pytest.mark.parametrize(
    ("method", "axes"), [("ds", "xyz"), ("gb", "xyz"), ("ds", "pose"), ("ds", "xy"), ("active", "xyz")]
)
def test_the_childs_arguments_are_typed_as_the_runs(method: str, axes: str) -> None:
    config = RunConfig(robot={"spec": "coman", "task_axes": axes}, method=method, samples=200)
    child = block_arguments(config, load_robot_spec(config.robot))
    real = _real_arguments(config)
    assert tuple(numba.typeof(a) for a in child) == tuple(numba.typeof(a) for a in real)


def _samples(run_dir: Path) -> dict[str, NDArray[Any]]:
    return RunFolder.open(run_dir).samples()


def test_a_failed_child_leaves_the_run_to_compile_its_block_with_the_same_results(tmp_path: Path) -> None:
    config = RunConfig(robot={"spec": "coman"}, method="ds", samples=1500, eval_every=500)
    explore(config, out=tmp_path / "without")
    bad = RunConfig(robot={"spec": str(tmp_path / "no-such-robot.urdf")}, method="ds", samples=1500)
    ahead = start_ahead(bad, "on")  # a real child, which fails at the robot's load
    assert ahead is not None
    with ahead:
        explore(config, out=tmp_path / "with")  # its first block waits for the child, then compiles
    assert ahead.waited is not None and ahead.process.returncode not in (0, None)
    for column, values in _samples(tmp_path / "without").items():
        assert np.array_equal(values, _samples(tmp_path / "with")[column]), column


def test_the_child_is_stopped_with_the_run_and_with_its_process(tmp_path: Path) -> None:
    config = RunConfig(robot={"spec": "coman"}, method="ds", samples=200)
    ahead = start_ahead(config, "on")
    assert ahead is not None
    with pytest.raises(KeyboardInterrupt), ahead:
        raise KeyboardInterrupt  # Ctrl-C during the run's build
    assert ahead.process.returncode is not None
    assert not _compiled._ahead  # and no later run waits for it
    # a run's process killed outright (no finally runs): the system ends its child with it
    script = (
        "import os, sys\n"
        "from gbds.runs.ahead import start_ahead\n"
        "from gbds.runs.config import RunConfig\n"
        "ahead = start_ahead(RunConfig(robot={'spec': 'coman'}, method='ds'), 'on')\n"
        "print(ahead.process.pid, flush=True)\n"
        "os._exit(0)\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    pid = int(out.split()[0])
    deadline = time.monotonic() + 30
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(pid)


def _alive(pid: int) -> bool:
    """Whether a process runs (a zombie, ended but not reaped by its new parent, does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_off_starts_no_child_nor_does_a_run_the_child_does_not_compile() -> None:
    config = RunConfig(robot={"spec": "coman"}, method="ds")
    assert start_ahead(config, "off") is None
    assert start_ahead(RunConfig(robot={"spec": "coman"}, method="ds", collisions="self"), "on") is None
    with pytest.raises(InvalidInput, match="compile ahead"):
        start_ahead(config, "always")
    assert not _compiled._ahead  # nothing left for a later run to wait for


@pytest.fixture(scope="module")
def cold(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, set[str], set[str]]:
    """One cold ``gbds explore --compile-ahead on`` (empty caches), with the kernels the run and its child
    each compiled: the only cold compile of this module."""
    root = tmp_path_factory.mktemp("cold")
    run, child = _bench_cold().compiled_by(["coman", "--samples", "2000", "--out", "run"], root)
    return root, run, child


def test_no_kernel_is_compiled_by_both_the_run_and_the_child(cold: tuple[Path, set[str], set[str]]) -> None:
    _, run, child = cold
    assert any(name.endswith(".bound") for name in child)  # the block, in the child
    assert not any(name.endswith(".bound") for name in run)  # which the run loaded
    # numba's own array and builtin overloads are compiled in each process (never cached)
    gbds_kernels = {name for name in run & child if not name.startswith("numba.")} - SHARED_EARLY
    assert not gbds_kernels


def test_a_run_with_the_child_explores_as_one_without(cold: tuple[Path, set[str], set[str]]) -> None:
    root = cold[0]
    env = {**os.environ, "NUMBA_CACHE_DIR": str(root / "numba"), "GBDS_CACHE_DIR": str(root / "gbds")}
    argv = [sys.executable, "-m", "gbds.cli", "explore", "coman", "--samples", "2000", "--quiet"]
    subprocess.run([*argv, "--out", "again", "--compile-ahead", "off"], env=env, cwd=root, check=True)
    for column, values in _samples(root / "run").items():
        assert np.array_equal(values, _samples(root / "again")[column]), column
