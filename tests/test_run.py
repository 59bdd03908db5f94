"""Runs on disk: the same seed gives the same bits, a killed run resumes to the same end, corrupt
folders are refused by name, and the learning works on COMAN, a planar arm and panda."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gbds import CorruptRun, GbdsError, RunError
from gbds.exploration.explorer import EVENT_HOME
from gbds.runs.config import RunConfig
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore, resume
from tests.conftest import DATA, as_written_by_an_older_gbds, warm


def all_bits(run_dir: Path) -> dict[str, np.ndarray]:
    run = RunFolder.open(run_dir)
    out = {f"sample.{k}": v for k, v in run.samples().items()}
    out.update({f"final.{k}": v for k, v in run.checkpoint().items()})
    return out


def assert_identical(a: Path, b: Path) -> None:
    bits_a, bits_b = all_bits(a), all_bits(b)
    assert bits_a.keys() == bits_b.keys()
    for key in bits_a:
        assert np.array_equal(bits_a[key], bits_b[key]), key


def small(method: str = "ds", **kw: object) -> RunConfig:
    opts: dict[str, object] = {"samples": 3000, "checkpoint_every": 1000, "eval_every": 1000}
    opts.update(kw)
    return RunConfig(method=method, **opts)  # type: ignore[arg-type]


@pytest.mark.parametrize("method", ["gb", "ds", "active"])
def test_same_seed_same_bits(tmp_path: Path, method: str) -> None:
    explore(small(method, seed=4), out=tmp_path / "a")
    explore(small(method, seed=4), out=tmp_path / "b")
    assert_identical(tmp_path / "a", tmp_path / "b")
    explore(small(method, seed=5), out=tmp_path / "c")
    assert not np.array_equal(all_bits(tmp_path / "a")["sample.q"], all_bits(tmp_path / "c")["sample.q"])


def test_run_folder_contents(tmp_path: Path) -> None:
    result = explore(small("gb", keep=[2000]), out=tmp_path / "r")
    run = RunFolder.open(tmp_path / "r")
    config = json.loads((tmp_path / "r" / "config.json").read_text())
    assert config["explorer"] == {"method": "gb", "targets": "grid45", "steps": 5, "p_home": 0.1}
    assert config["learner"]["kind"] == "llm" and config["collisions"]["backend"] == "geometric"
    assert config["robot"] == {"spec": "coman"} and config["resolved"]["explorer"]["method"] == "gb"
    assert config["resolved"]["joints"][0] == "base_x"
    assert run.n_samples == 3000
    assert run.checkpoints == [2000, 3000]  # resume points that are not kept are dropped
    s = run.samples()
    assert s["q"].shape == (3000, 9) and s["x"].shape == (3000, 3) and s["weight"].shape == (3000,)
    assert (s["weight"] >= 0).all() and (s["weight"] <= 1).all() and s["weight"].max() > 0
    evals = run.metrics()["evaluations"]
    assert [e["samples"] for e in evals] == [1000, 2000, 3000]
    assert result.summary()["mean_error_m"] == evals[-1]["mean_error_m"]
    # the samples' x are the FK of their q (float32 storage)
    from gbds import load_robot

    robot = load_robot("coman")
    assert np.abs(robot.fk_batch(s["q"].astype(np.float64)) - s["x"]).max() < 1e-5
    assert not list((tmp_path / "r").rglob("*.tmp"))


@pytest.mark.parametrize("method", ["ds", "active"])
def test_resume_in_process_equals_uninterrupted(tmp_path: Path, method: str) -> None:
    explore(small(method, samples=4000), out=tmp_path / "full")
    explore(small(method, samples=2000), out=tmp_path / "part")
    resume(tmp_path / "part", samples=4000)  # extended: the run made with 4000 from the start
    assert_identical(tmp_path / "full", tmp_path / "part")


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "gbds.cli", *args]


@warm
def test_killed_run_resumes_to_the_same_end(tmp_path: Path) -> None:
    args = [
        "explore",
        "coman",
        "--method",
        "ds",
        "--samples",
        "40000",
        "--checkpoint-every",
        "4000",
        "--quiet",
    ]
    subprocess.run(_cli(*args, "--out", str(tmp_path / "full")), check=True, capture_output=True, timeout=300)
    proc = subprocess.Popen(_cli(*args, "--out", str(tmp_path / "killed")), stderr=subprocess.PIPE)
    progress = tmp_path / "killed" / "progress.json"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            if json.loads(progress.read_text())["samples"] >= 8000:
                break
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            pass
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    interrupted = RunFolder.open(tmp_path / "killed")
    assert 8000 <= interrupted.n_samples < 40000
    res = subprocess.run(
        _cli("explore", "coman", "--resume", "--out", str(tmp_path / "killed"), "--json", "--quiet"),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["samples"] == 40000
    assert_identical(tmp_path / "full", tmp_path / "killed")
    evals = RunFolder.open(tmp_path / "killed").metrics()["evaluations"]
    assert [e["samples"] for e in evals] == list(range(10000, 40001, 10000))


def test_resume_discards_what_came_after_the_checkpoint(tmp_path: Path) -> None:
    config = small("ds", samples=4000, keep=[2000])
    explore(config, out=tmp_path / "full")
    explore(config, out=tmp_path / "r")
    # as if killed after writing samples and a checkpoint beyond 2000 but before recording them
    progress = json.loads((tmp_path / "r" / "progress.json").read_text())
    progress.update(samples=2000, chunks=progress["chunks"][:2], checkpoints=[2000])
    (tmp_path / "r" / "progress.json").write_text(json.dumps(progress))
    (tmp_path / "r" / "samples" / "0000002000-0000003000.npz.tmp").write_bytes(b"partial")
    stale = RunFolder.open(tmp_path / "r").checkpoint_path(4000)
    assert stale.exists()
    resume(tmp_path / "r")
    assert_identical(tmp_path / "full", tmp_path / "r")
    assert not list((tmp_path / "r").rglob("*.tmp"))


def test_a_checkpoint_that_does_not_match_its_name_is_refused(tmp_path: Path) -> None:
    config = small("ds", samples=4000, keep=[2000])
    explore(config, out=tmp_path / "r")
    run = RunFolder.open(tmp_path / "r")
    progress = json.loads((tmp_path / "r" / "progress.json").read_text())
    progress.update(samples=2000, chunks=progress["chunks"][:2], checkpoints=[2000])
    (tmp_path / "r" / "progress.json").write_text(json.dumps(progress))
    run.checkpoint_path(2000).write_bytes(run.checkpoint_path(4000).read_bytes())
    with pytest.raises(CorruptRun, match="checkpoint 2000 holds the state after 4000"):
        resume(tmp_path / "r")


def test_corrupt_folders_are_refused_by_name(tmp_path: Path) -> None:
    explore(small("ds", samples=2000), out=tmp_path / "r")
    with pytest.raises(RunError, match="already holds a run"):
        explore(small("ds", samples=2000), out=tmp_path / "r")
    run = RunFolder.open(tmp_path / "r")
    chunk = run.chunk_path(1000, 2000)
    chunk.rename(chunk.with_suffix(".bak"))
    with pytest.raises(CorruptRun, match=chunk.name):
        RunFolder.open(tmp_path / "r")
    chunk.with_suffix(".bak").rename(chunk)
    cp = run.checkpoint_path(2000)
    cp.write_bytes(cp.read_bytes()[:100])  # truncated
    with pytest.raises(CorruptRun, match="corrupt"):
        RunFolder.open(tmp_path / "r").checkpoint()
    (tmp_path / "r" / "progress.json").write_text("{not json")
    with pytest.raises(CorruptRun, match="progress.json"):
        RunFolder.open(tmp_path / "r")
    with pytest.raises(RunError, match="no run folder"):
        RunFolder.open(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(CorruptRun, match="config.json is missing"):
        RunFolder.open(tmp_path / "empty")
    assert issubclass(CorruptRun, GbdsError)


def test_a_run_with_other_explorer_parameters_is_not_continued(tmp_path: Path) -> None:
    explore(small("active", samples=3000), out=tmp_path / "r")
    data = json.loads((tmp_path / "r" / "config.json").read_text())
    # as written by a gbds whose active explorer had no transit step
    del data["explorer"]["transit_step"], data["resolved"]["explorer"]["transit_step"]
    as_written_by_an_older_gbds(tmp_path / "r", data)
    with pytest.raises(RunError, match=r"other explorer parameters .*\(transit_step\)"):
        resume(tmp_path / "r", samples=4000)
    as_written_by_an_older_gbds(
        tmp_path / "r", {**data, "resolved": {**data["resolved"], "explorer": [1, 2]}}
    )
    with pytest.raises(CorruptRun, match="explorer record is not an object"):
        resume(tmp_path / "r", samples=4000)
    data["resolved"]["explorer"]["transit_step"], data["samples"] = 0.4, 4000  # as it was, and longer
    as_written_by_an_older_gbds(tmp_path / "r", data)
    assert resume(tmp_path / "r").samples == 4000
    # the resumed folder records its files now: an edit is refused, naming the file
    data["sigma"] = 0.5
    (tmp_path / "r" / "config.json").write_text(json.dumps(data))
    with pytest.raises(CorruptRun, match=r"config\.json has changed since the run wrote it"):
        RunFolder.open(tmp_path / "r")


def test_goal_babbling_learns_coman_grid45() -> None:
    result = explore(RunConfig(method="gb", samples=8000, eval_every=2000, checkpoint_every=8000, seed=1))
    errors = [e["mean_error_m"] for e in result.evaluations]
    assert errors[-1] < 0.01  # 2e4 samples reach about 2 mm (docs/results.md); 8e3 well under 1 cm
    assert errors[-1] < errors[0]


def test_planar_arm_of_20_joints(tmp_path: Path) -> None:
    targets = tmp_path / "targets.csv"
    xs, ys = np.meshgrid(np.linspace(0.4, 0.7, 4), np.linspace(-0.2, 0.2, 4))
    np.savetxt(targets, np.stack([xs.ravel(), ys.ravel()], 1), delimiter=",")
    robot = {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy", "home": [0.12] * 20}
    config = RunConfig(
        robot=robot, method="gb", targets=str(targets), eval_targets=[str(targets)], samples=10000, seed=0
    )
    result = explore(config)
    assert result.evaluations[-1]["mean_error_m"] < 0.01  # 1% of the arm's 1 m


def test_active_on_a_planar_arm_with_noise_weights(tmp_path: Path) -> None:
    robot = {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy", "home": [0.12] * 20}
    targets = tmp_path / "targets.csv"
    np.savetxt(targets, [[0.5, 0.0], [0.6, 0.2]], delimiter=",")
    weights = [1.0] * 10 + [0.2] * 10
    config = RunConfig(
        robot=robot, method="active", noise_weights=weights, eval_targets=[str(targets)], samples=6000
    )
    explore(config, out=tmp_path / "r")
    samples = RunFolder.open(tmp_path / "r").samples()
    x_star, x, event = samples["x_star"], samples["x"], samples["event"]
    assert x.shape == (6000, 2) and np.isfinite(x).all()
    # target steps: eps, or the transit step through visited cells, and both occur
    within = (event[1:] == 0) & (event[:-1] & EVENT_HOME == 0)
    steps = np.linalg.norm(np.diff(x_star.astype(np.float64), axis=0), axis=1)[within]
    eps, transit = np.isclose(steps, 0.05, atol=1e-5), np.isclose(steps, 0.4, atol=1e-5)  # float32 rows
    assert (eps | transit).all() and eps.any() and transit.any()
    # the 2-D workspace of the 1 m arm: it spreads well beyond the few cells around home
    assert len(np.unique(np.floor(x / 0.1), axis=0)) > 60


def test_panda_cube(tmp_path: Path) -> None:
    config = RunConfig(
        robot={"spec": "panda"}, method="gb", targets="cube27", eval_targets=["cube27"], samples=8000
    )
    assert explore(config).evaluations[-1]["mean_error_m"] < 0.01


@pytest.mark.parametrize("eval_every", [1000, 1500])
def test_an_extended_run_equals_one_made_that_long(tmp_path: Path, eval_every: int) -> None:
    explore(small("active", eval_every=eval_every, keep=[1000]), out=tmp_path / "full")
    explore(small("active", samples=2000, eval_every=eval_every, keep=[1000]), out=tmp_path / "ext")
    result = resume(tmp_path / "ext", samples=3000)
    assert (
        result.samples == 3000
        and json.loads((tmp_path / "ext" / "config.json").read_text())["samples"] == 3000
    )
    assert_identical(tmp_path / "full", tmp_path / "ext")
    full, ext = RunFolder.open(tmp_path / "full"), RunFolder.open(tmp_path / "ext")
    assert ext.checkpoints == full.checkpoints == [1000, 3000]  # the old final checkpoint is not kept
    # with eval_every 1500 the entry at 2000 was made only because the shorter run ended there
    assert ext.metrics()["evaluations"] == full.metrics()["evaluations"] == result.evaluations


def test_resume_refuses_what_it_cannot_do(tmp_path: Path) -> None:
    explore(small("ds", samples=2000), out=tmp_path / "r")
    with pytest.raises(RunError, match="already has all its 2000 samples"):
        resume(tmp_path / "r")
    with pytest.raises(RunError, match="cannot be shortened to 1000"):
        resume(tmp_path / "r", samples=1000)
    with pytest.raises(GbdsError, match="samples must be an integer"):
        resume(tmp_path / "r", samples=2500.5)  # type: ignore[arg-type]
    assert RunFolder.open(tmp_path / "r").n_samples == 2000


def test_config_differences_name_what_disagrees(tmp_path: Path) -> None:
    from gbds.runs.run import config_differences

    config = RunConfig(
        robot={"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}, method="gb", samples=3000
    )
    same = {"robot": {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy", "joints": None}, "method": "gb"}
    assert config_differences(config, {**same, "samples": 5000, "seed": 0}) == []
    relative = Path(os.path.relpath(DATA / "planar20.urdf"))
    assert config_differences(config, {"robot": {"spec": str(relative), "task_axes": "xy"}}) == []
    differ = config_differences(
        config, {"robot": {"spec": "panda"}, "method": "ds", "samples": 1000, "targets": "cube27"}
    )
    assert differ == [
        f"robot.spec: run has {str(DATA / 'planar20.urdf')!r}, given 'panda'",
        "robot.task_axes: run has 'xy', given 'xyz'",
        "method: run has 'gb', given 'ds'",
        "samples: run has 3000, given 1000 (a run cannot be shortened)",
        "targets: run has 'grid45', given 'cube27'",
    ]
    with pytest.raises(GbdsError, match="unknown run option 'colour'"):
        config_differences(config, {"colour": "red"})
