"""The scripts that are not benchmarks: they run, and the parts they define do what they say."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from gbds import load_robot, load_targets
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_geometric import GeometricBackend
from gbds.robot.obstacles import load_obstacles

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _script(
    name: str, *argv: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> str:
    """What a script prints, run in this process as ``python scripts/NAME.py ARGV...`` would run it (without
    a second start of Python, gbds and its compiled kernels); the scripts' folder first on the path, as
    there, so that a script can import another."""
    monkeypatch.setattr(sys, "argv", [str(SCRIPTS / f"{name}.py"), *argv])
    monkeypatch.syspath_prepend(str(SCRIPTS))
    assert not _module(name).main()
    return capsys.readouterr().out


def _module(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_ik_oracle_reaches_reachable_targets() -> None:
    robot = load_robot("coman")
    oracle = _module("coverage_bound").IKOracle(robot)
    # as in the loop: each solve starts from the last command, a few centimetres from the target
    rng = np.random.default_rng(3)
    q_true = robot.sample(20, 3)
    for q_t in q_true:
        oracle.update(robot.fk(q_t), robot.clip(q_t + rng.normal(0.0, 0.05, robot.n_joints)), 1.0)
        oracle.predict_into(robot.fk(q_t), q := np.empty(robot.n_joints))
        assert np.linalg.norm(robot.fk(q) - robot.fk(q_t)) < 1e-5
        assert (q >= robot.lower).all() and (q <= robot.upper).all()
    # from q_home (the evaluation's start) the training grid around the hand is reached
    grid = load_targets("grid45", robot.home_position, 3)
    assert np.abs(robot.fk_batch(oracle.predict_batch(grid)) - grid).max() < 1e-4
    far = robot.home_position + np.array([5.0, 0.0, 0.0])  # beyond the base's reach: as close as it gets
    oracle.predict_into(far, out := np.empty(robot.n_joints))
    assert np.isclose(out[0], robot.upper[0]) and robot.fk(out)[0] < far[0]


def test_coverage_bound_runs(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    argv = ("--samples", "2000", "--seeds", "0", "--methods", "ds", "--truth", "2e5")
    out = _script("coverage_bound", *argv, capsys=capsys, monkeypatch=monkeypatch)
    rows = [line.split() for line in out.splitlines() if line.startswith("ds ")]
    assert [r[1] for r in rows] == ["learned", "IK"]
    coverage = [float(r[3]) for r in rows]  # "ds learned (LLM) MEAN ..." and "ds IK oracle MEAN ..."
    assert all(0.0 < c <= 100.0 for c in coverage)


def test_coverage_bound_writes_the_exact_inverses_curves(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "bound.json"
    argv = (
        "--samples",
        "1500",
        "--seeds",
        "0",
        "--methods",
        "progress",
        "--truth",
        "2e5",
        "--curve",
        str(path),
    )
    _script("coverage_bound", *argv, capsys=capsys, monkeypatch=monkeypatch)
    data = json.loads(path.read_text())
    curve = data["curves"]["progress"][0]
    assert data["budgets"][-1] == 1500 and len(curve) == len(data["budgets"])
    assert 0.0 < curve[0] <= curve[-1] < 1.0
    assert data["samples_to_coverage"]["progress"]["0.9"] == [None]  # 1500 samples know little of COMAN


def test_bad_inputs_script_judges_its_cases(tmp_path: Path) -> None:
    """A slice of scripts/bad_inputs.py (docs/robustness.md): each case gets what it expects, and the table
    names what the user sees."""
    table = tmp_path / "table.md"
    res = subprocess.run(
        [sys.executable, str(SCRIPTS / "bad_inputs.py"), "--only=--samples", "--markdown", str(table)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    rows = [line for line in table.read_text().splitlines() if line.startswith("| ") and "---" not in line][
        1:
    ]
    assert len(rows) >= 5
    assert all("**FAIL**" not in row for row in rows)
    assert any("--samples must be a whole number >= 1, got 1.5" in row for row in rows)


@pytest.mark.parametrize("collisions", ["none", "self"])
def test_collision_fraction_runs(
    collisions: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """scripts/collision_fraction.py (docs/collisions.md) on short COMAN runs: a fraction per seed, and the
    pruned matrix's verdict beside the check of every pair; with collisions self, none collide."""
    argv = ("--robots", "coman", "--samples", "500", "--seeds", "0,1", "--collisions", collisions)
    out = _script("collision_fraction", *argv, capsys=capsys, monkeypatch=monkeypatch)
    seeds = [line.split() for line in out.splitlines() if line.strip().startswith("seed ")]
    assert [s[1] for s in seeds] == ["0,", "1,"]
    assert all(s[3] == f"{collisions}:" and s[5:7] == ["of", "500"] for s in seeds)
    assert all(0.0 <= float(s[8]) <= 1.0 for s in seeds)
    if collisions == "self":
        assert all(s[4] == "0" for s in seeds)
    assert "self-colliding fraction: mean" in out and "'never'" in out


def test_collision_workspace_table_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """scripts/collision_workspace.py table (docs/collisions.md) on one short run: no sample inside the
    table, no saved posture in collision."""
    monkeypatch.setenv("GBDS_CACHE_DIR", str(tmp_path))
    argv = ("table", "--samples", "300", "--seeds", "0", "--truth", "20000")
    out = _script("collision_workspace", *argv, capsys=capsys, monkeypatch=monkeypatch)
    assert "seed 0: 0 of 300 samples inside the table, 0 postures in collision" in out


def test_orientation_script_runs_goal_babbling_on_poses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """scripts/orientation.py (docs/orientation.md) on one short panda run: the learning curve's rows up to
    the budget, position and angle errors that shrink as it learns."""
    path = tmp_path / "orientation.json"
    out = _script(
        "orientation", "panda", "--seeds", "0", "--samples", "3000", "--json", str(path),
        capsys=capsys, monkeypatch=monkeypatch,
    )  # fmt: skip
    assert "panda pose on poses81" in out
    [result] = json.loads(path.read_text())
    rows = result["rows"]["None"]
    assert list(rows) == ["1000", "3000"]
    first, last = rows["1000"], rows["3000"]
    assert 0 < last["mean_error_mm"][0] < first["mean_error_mm"][0]
    assert 0 < last["mean_angle_error_deg"][0] < first["mean_angle_error_deg"][0]


def test_pose_bound_runs_and_every_grid_finds_the_same_neighbours(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """scripts/pose_bound.py (docs/orientation.md) on short COMAN runs: a row per task space, the ceilings,
    and grids of every shape finding the same prototypes within the cutoff as the shipped one."""
    argv = ("--samples", "3000", "--rounds", "1", "--methods", "ds")
    out = _script("pose_bound", *argv, capsys=capsys, monkeypatch=monkeypatch)
    table = [line.split() for line in out.splitlines()]
    rows = {tuple(row[:2]): row for row in table if row[:1] == ["ds"] and row[1] in ("xyz", "pose")}
    assert set(rows) == {("ds", "xyz"), ("ds", "pose")}
    # loop, map, oracle, traffic [us] (the rest, loop - map, may fall below 0 in so short a run)
    assert all(float(row[c]) > 0 for row in rows.values() for c in (2, 3, 5, 6))
    assert "ds: pose / xyz measured" in out and "with a free neighbour search at most" in out
    grids = [line.replace(":", "").split() for line in out.splitlines() if line.strip().startswith("g=")]
    shapes = [["g=3", "div=1"], ["g=3", "div=2"], ["g=4", "div=1"], ["g=5", "div=1"], ["g=6", "div=1"]]
    assert [g[:2] for g in grids] == shapes
    assert len({g[-2] for g in grids}) == 1 and float(grids[0][-2]) > 0  # the same neighbours, some


@pytest.mark.parametrize("method", ["gb", "ds"])
def test_reach_mask_finds_the_samples_that_commanded_g(method: str) -> None:
    """scripts/bench_breakdown.reach_mask (the replays of bench_breakdown and pose_bound) against the
    explorers' own proposals: a sample commands g(x*) exactly when its proposal says REACH."""
    from gbds.exploration import REACH, DirectionSampling, Explorer, GoalBabbling

    rng = np.random.default_rng(0)
    home = np.array([0.3, 0.0, 0.5])
    explorer: Explorer
    if method == "gb":
        explorer = GoalBabbling(home + rng.uniform(-0.2, 0.2, (5, 3)), steps=6, p_home=0.3)
    else:
        explorer = DirectionSampling()
    explorer.start(home, rng)
    proposals = []
    for _ in range(600):
        proposals.append(explorer.propose())
        explorer.observe(proposals[-1].x_star + rng.normal(0, 0.01, 3))
    events = np.array([p.event for p in proposals], dtype=np.uint8)
    reach = np.array([p.home == REACH for p in proposals])
    assert (~reach).sum() >= 5  # some returns home
    np.testing.assert_array_equal(_module("bench_breakdown").reach_mask(events, method), reach)


def test_collision_bound_holds_the_geometric_backend_to_coal_in_a_scene(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """scripts/collision_bound.py --backend geometric (docs/collisions.md) on short COMAN runs in mode all
    (the table scene): per seed, no saved posture in collision by coal, the cut fractions of both backends;
    no executed segment with a contact under coal's fine sweep; the refusals of uniform postures."""
    scene = Path(__file__).resolve().parents[1] / "docs" / "data" / "coman_table.json"
    argv = ("--backend", "geometric", "--robots", "coman", "--samples", "300", "--seeds", "0,1")
    out = _script(
        "collision_bound",
        *argv,
        "--segments",
        "40",
        "--obstacles",
        str(scene),
        capsys=capsys,
        monkeypatch=monkeypatch,
    )
    assert out.startswith("coman, collisions all, geometric backend")
    seeds = [line.strip() for line in out.splitlines() if line.strip().startswith("seed ")]
    assert [s.split(":")[0] for s in seeds] == ["seed 0", "seed 1"]
    assert all(s.split(":")[1].startswith(" 0 of 300 saved postures collide by coal") for s in seeds)
    assert all("(coal's backend: " in s for s in seeds)
    assert "40 executed segments: 0 where coal's 0.002 rad sweep finds a contact" in out
    assert "and passes 0 that coal finds in collision" in out


def test_collision_bound_measures_both_backends_coverage_of_both_truths(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """scripts/collision_bound.py --coverage (docs/collisions.md) on short COMAN runs: each backend's runs
    cover part of either ground truth, and the medians and their ratio are printed."""
    monkeypatch.setenv("GBDS_CACHE_DIR", str(tmp_path))
    argv = ("--backend", "geometric", "--robots", "coman", "--coverage", "400", "--seeds", "0,1,2")
    out = _script("collision_bound", *argv, "--truth", "5000", capsys=capsys, monkeypatch=monkeypatch)
    runs = [line.split() for line in out.splitlines() if " backend, seed " in line]
    assert [(r[0], r[3]) for r in runs] == [("coal", "0:"), ("coal", "1:"), ("coal", "2:")] + [
        ("geometric", "0:"),
        ("geometric", "1:"),
        ("geometric", "2:"),
    ]
    covered = [float(r[i].rstrip(";,")) for r in runs for i in (9, 14)]
    assert all(0.0 < c <= 1.0 for c in covered)
    assert "geometric backend, median: coverage of the coal truth" in out
    assert "geometric / coal: " in out


def test_the_panda_scene_of_the_measurements_leaves_home_free() -> None:
    """tests/data/panda_table_boxes.json (docs/collisions.md, the measurements in a scene): a table and three
    boxes, panda's home posture free of them under both backends."""
    scene = load_obstacles(Path(__file__).resolve().parent / "data" / "panda_table_boxes.json")
    assert [o.name for o in scene.items] == ["table", "box1", "box2", "box3"]
    robot = load_robot("panda")
    coal = CoalBackend(robot, "all", scene)
    geometric = GeometricBackend(robot, "all", scene, coal.matrix)
    assert not coal.in_collision(robot.home) and not geometric.in_collision(robot.home)
    Q = robot.sample(500, rng=0)
    assert coal.in_collision_batch(Q).mean() > 0.2  # the scene is in the way
