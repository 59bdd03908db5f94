"""The compiled exploration loop gives the generic loop's samples bit for bit: its random draws, its FK,
every built-in method with noise weights on COMAN and a planar arm, a resumed run; and any part that is
not built in takes the generic loop."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numba
import numpy as np
import pinocchio as pin
import pytest
from numpy.typing import NDArray

from gbds import Robot, load_robot
from gbds.exceptions import GbdsWarning
from gbds.exploration.direction_sampling import DirectionSampling
from gbds.exploration.explorer import Proposal
from gbds.exploration.targets import grid
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.robot.exact_chain import exact_poses
from gbds.runs.config import RunConfig, build
from gbds.runs.loop import Loop
from gbds.runs.run import explore, resume
from tests.conftest import DATA
from tests.reference_explorers import GoalBabbling as GoalBabblingPython
from tests.test_run import assert_identical


@numba.njit(cache=True)
def _draws(rng: np.random.Generator, n: int, m: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    out = np.empty((n, 6))
    ints = np.empty(n, dtype=np.int64)
    for i in range(n):
        out[i, :3] = rng.standard_normal(3)
        out[i, 3] = rng.random()
        out[i, 4] = rng.standard_normal()
        out[i, 5] = rng.standard_normal((2, 2))[1, 1]
        ints[i] = rng.integers(0, m)
    return out, ints


@pytest.mark.parametrize("m", [44, 2**40])
def test_numba_draws_are_numpys_and_leave_the_generator_where_numpy_does(m: int) -> None:
    a, b = np.random.default_rng(11), np.random.default_rng(11)
    got, ints = _draws(a, 2000, m)
    want = np.empty((2000, 6))
    want_ints = np.empty(2000, dtype=np.int64)
    for i in range(2000):
        want[i, :3] = b.standard_normal(3)
        want[i, 3] = b.random()
        want[i, 4] = b.standard_normal()
        want[i, 5] = b.standard_normal((2, 2))[1, 1]
        want_ints[i] = b.integers(m)
    assert np.array_equal(got, want) and np.array_equal(ints, want_ints)
    assert a.bit_generator.state == b.bit_generator.state
    assert a.random() == b.random()


@pytest.mark.parametrize("name", ["coman", "planar20"])
def test_the_exact_chain_is_pinocchios_fk_bit_for_bit(request: pytest.FixtureRequest, name: str) -> None:
    robot: Robot = request.getfixturevalue(name)
    assert robot.exact_chain is not None
    Q = robot.home + np.random.default_rng(2).normal(0.0, 2.0, (3000, robot.n_joints))
    out = np.empty((len(Q), 3))
    exact_poses(Q, robot.exact_chain, np.eye(3), out, np.empty((0, 3, 3)))
    data = robot.model.createData()
    for q, x in zip(Q, out, strict=True):
        pin.forwardKinematics(robot.model, data, q)
        assert np.array_equal(pin.updateFramePlacement(robot.model, data, robot.frame_id).translation, x)


def _run(components: Any, compiled: bool, samples: int, observe: int) -> tuple[Loop, list[dict[str, Any]]]:
    loop = Loop(components, compiled)
    blocks: list[dict[str, Any]] = []
    seen: list[tuple[int, int]] = []

    class Watch:
        def update(self, t: int, block: Mapping[str, NDArray[Any]]) -> None:
            seen.append((t, len(block["q"])))

        def close(self) -> None:
            pass

    loop.run(samples, lambda t, buf: blocks.append({"t": t, **buf}), 700, Watch(), observe)
    blocks.append({"seen": np.array(seen)})
    return loop, blocks


def _components(robot: Robot, method: str, folder: Path) -> Any:
    weights = [0.4 + 0.15 * j for j in range(robot.n_joints)]
    if robot.n_task == 3:
        return build(RunConfig(method=method, seed=7, noise_weights=weights), robot)
    targets = folder / "targets.npy"
    np.save(targets, grid(robot.home_position, 0.3, (3, 3)))
    config = RunConfig(method=method, seed=7, noise_weights=weights, targets=str(targets), eval_targets=[])
    return build(config, robot)


@pytest.mark.parametrize("method", ["gb", "ds", "active"])
@pytest.mark.parametrize("name", ["coman", "planar20"])
def test_compiled_and_generic_loops_give_the_same_bits(
    request: pytest.FixtureRequest, tmp_path: Path, name: str, method: str
) -> None:
    robot: Robot = request.getfixturevalue(name)
    samples = 2500
    generic, blocks_g = _run(_components(robot, method, tmp_path), False, samples, 300)
    compiled, blocks_c = _run(_components(robot, method, tmp_path), True, samples, 300)
    assert generic.compiled_path() is None and compiled.compiled_path() is not None
    assert len(blocks_g) == len(blocks_c) == 5  # 4 blocks (700, 700, 700, 400) and the observer's calls
    for a, b in zip(blocks_g, blocks_c, strict=True):
        assert a.keys() == b.keys()
        for key in a:
            assert np.array_equal(a[key], b[key]), key
    state_g, state_c = generic.state(), compiled.state()
    assert state_g.keys() == state_c.keys()
    for key in state_g:
        assert np.array_equal(state_g[key], state_c[key]), key
    assert generic.explorer.rng.random() == compiled.explorer.rng.random()  # type: ignore[attr-defined]
    assert generic.noise.rng.random() == compiled.noise.rng.random()


@pytest.mark.parametrize("method", ["gb", "ds", "active"])
def test_a_compiled_run_resumes_to_the_generic_runs_end(tmp_path: Path, method: str) -> None:
    def config(samples: int) -> RunConfig:
        return RunConfig(method=method, samples=samples, checkpoint_every=1000, eval_every=1000, seed=3)

    explore(config(3000), out=tmp_path / "generic", compiled=False)
    explore(config(2000), out=tmp_path / "part")
    resume(tmp_path / "part", samples=3000)
    assert_identical(tmp_path / "generic", tmp_path / "part")


class _Subclass(DirectionSampling):
    """A user's explorer that derives from a built-in one and keeps its algorithm: its kernels."""


class _Overriding(DirectionSampling):
    """A user's explorer that changes a built-in one in Python: its kernels are no longer its algorithm."""

    def propose(self) -> Proposal:
        p = super().propose()
        return Proposal(p.x_star + 0.001, p.home, p.event)


class _PythonGoalBabbling(GoalBabblingPython):
    """A user's explorer written in Python only (no checkpoints needed here)."""

    def config(self) -> dict[str, Any]:
        return {"method": "python-gb"}

    def state(self) -> dict[str, NDArray[Any]]:
        return {}

    def set_state(self, state: dict[str, NDArray[Any]]) -> None:
        pass


def test_parts_without_kernels_take_the_generic_loop_and_say_which(coman: Robot) -> None:
    config = RunConfig(seed=1)
    assert Loop(build(config, coman)).compiled_path() is not None
    assert Loop(build(config, coman, explorer=_Subclass())).compiled_path() is not None
    with pytest.warns(GbdsWarning, match="the explorer _Overriding overrides propose or observe in Python"):
        assert Loop(build(config, coman, explorer=_Overriding())).compiled_path() is None
    with pytest.warns(GbdsWarning, match="the explorer _PythonGoalBabbling ships no kernels"):
        loop = Loop(build(config, coman, explorer=_PythonGoalBabbling(coman.home_position + np.eye(3) * 0.1)))
        assert loop.compiled_path() is None
    continuous = load_robot(DATA / "branchy.urdf", end_effector="tip_a")
    assert continuous.exact_chain is None  # a continuous joint: (cos, sin) in Pinocchio's q
    with pytest.warns(GbdsWarning, match="no exact compiled chain"):
        assert Loop(build(RunConfig(eval_targets=[]), continuous)).compiled_path() is None
    assert Loop(build(config, coman, explorer=_Overriding()), compiled=False).compiled_path() is None


@pytest.mark.parametrize("method", ["gb", "ds"])
def test_compiled_and_generic_loops_give_the_same_bits_on_poses(method: str) -> None:
    """k = 6 (task_axes "pose"): the learner's 6-D kernels, 6-D directions and paths between poses."""
    robot = load_robot("panda", task_axes="pose")
    assert robot.n_task == 6 and robot.exact_chain is not None
    weights = [0.4 + 0.05 * j for j in range(robot.n_joints)]
    config = RunConfig(method=method, seed=5, noise_weights=weights, eval_targets=[], targets="poses81")
    generic, blocks_g = _run(build(config, robot), False, 2000, 300)
    compiled, blocks_c = _run(build(config, robot), True, 2000, 300)
    assert compiled.compiled_path() is not None
    assert isinstance(compiled.learner, LocalLinearMap)
    assert blocks_g[0]["x"].shape[1] == 6 and compiled.learner.n_prototypes > 100
    for a, b in zip(blocks_g, blocks_c, strict=True):
        for key in a:
            assert np.array_equal(a[key], b[key]), key
    state_g, state_c = generic.state(), compiled.state()
    for key in state_g:
        assert np.array_equal(state_g[key], state_c[key]), key
