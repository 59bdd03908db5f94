"""Self-contained run folders: the robot rebuilt from the run's URDF copy is the run's robot bit for bit;
a run folder moved elsewhere, its original URDF and targets deleted, evaluates, plots and resumes as
before; a changed original is warned about, a changed copy refused."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path
from typing import Any

import matplotlib.image
import numpy as np
import pytest

from gbds.analysis.plots import plot_run
from gbds.analysis.report import evaluate_run
from gbds.exceptions import CorruptRun, GbdsWarning
from gbds.robot.loading import load_robot
from gbds.robot.spec import load_robot_spec
from gbds.runs.config import RunConfig
from gbds.runs.copies import load_run_robot, load_run_targets, training_targets
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore, resume
from tests.conftest import DATA


@pytest.mark.parametrize(
    "spec",
    [
        {"spec": "coman"},
        {"spec": "panda"},
        {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy", "planar_base": [[-1.0, 1.0], [-0.5, 0.5]]},
    ],
    ids=["coman", "panda", "planar-base"],
)
def test_the_robot_from_the_copy_is_the_runs_robot(tmp_path: Path, spec: dict[str, Any]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GbdsWarning)  # a singular default home, said by load_robot
        original = load_robot_spec(spec)
        explore(RunConfig(robot=spec, samples=10, eval_targets=[]), out=tmp_path / "r")
    run = RunFolder.open(tmp_path / "r")
    assert (tmp_path / "r" / "robot.urdf").read_text() == original.description.urdf
    copy = load_run_robot(run)
    Q = original.sample(1000, rng=0)
    assert np.array_equal(copy.fk_batch(Q), original.fk_batch(Q))
    assert copy.joint_names == original.joint_names and copy.end_effector == original.end_effector
    assert np.array_equal(copy.home, original.home) and copy.name == original.name
    assert np.array_equal(copy.reference_configuration, original.reference_configuration)


@pytest.fixture
def arm(tmp_path: Path) -> dict[str, Path]:
    """An "original" URDF and targets file of the user's, outside any run folder."""
    folder = tmp_path / "mine"
    folder.mkdir()
    shutil.copy(DATA / "planar20.urdf", folder / "arm.urdf")
    xs, ys = np.meshgrid(np.linspace(0.4, 0.7, 3), np.linspace(-0.2, 0.2, 3))
    np.savetxt(folder / "goals.csv", np.stack([xs.ravel(), ys.ravel()], 1), delimiter=",")
    return {"urdf": folder / "arm.urdf", "targets": folder / "goals.csv"}


def arm_config(arm: dict[str, Path], samples: int) -> RunConfig:
    robot = {"spec": str(arm["urdf"]), "task_axes": "xy", "home": [0.12] * 20}
    return RunConfig(
        robot=robot,
        method="gb",
        targets=str(arm["targets"]),
        samples=samples,
        checkpoint_every=1000,
        eval_every=500,
    )


def answers(run_dir: Path, plots: Path) -> tuple[dict[str, Any], list[np.ndarray]]:
    report = evaluate_run(run_dir)
    report.pop("run_dir")
    images = [np.asarray(matplotlib.image.imread(p)) for p in plot_run(run_dir, plots)]
    return report, images


def test_a_moved_run_folder_without_its_originals_gives_the_same_answers(
    tmp_path: Path, arm: dict[str, Path]
) -> None:
    explore(arm_config(arm, 3000), out=tmp_path / "reference")
    explore(arm_config(arm, 2000), out=tmp_path / "here" / "run")
    before = answers(tmp_path / "here" / "run", tmp_path / "plots-before")
    shutil.copytree(tmp_path / "here" / "run", tmp_path / "elsewhere" / "run")
    arm["urdf"].unlink()
    arm["targets"].unlink()
    moved = tmp_path / "elsewhere" / "run"
    after = answers(moved, tmp_path / "plots-after")
    assert json.dumps(after[0], sort_keys=True) == json.dumps(before[0], sort_keys=True)
    assert len(after[1]) == len(before[1]) == 2
    for a, b in zip(after[1], before[1], strict=True):
        assert np.array_equal(a, b)
    # and it resumes, extended, to the run made with 3000 samples from the start
    resume(moved, samples=3000)
    ref, ext = RunFolder.open(tmp_path / "reference"), RunFolder.open(moved)
    for key, value in ref.samples().items():
        assert np.array_equal(ext.samples()[key], value), key
    for key, value in ref.checkpoint().items():
        assert np.array_equal(ext.checkpoint()[key], value), key
    assert ext.metrics()["evaluations"] == ref.metrics()["evaluations"]


def test_a_changed_original_is_warned_about_and_a_changed_copy_refused(
    tmp_path: Path, arm: dict[str, Path]
) -> None:
    explore(arm_config(arm, 500), out=tmp_path / "r")
    run = RunFolder.open(tmp_path / "r")
    original = load_run_robot(run)
    arm["urdf"].write_text(arm["urdf"].read_text().replace('xyz="0.05 0 0"', 'xyz="0.07 0 0"'))
    with pytest.warns(GbdsWarning, match=r"arm\.urdf has changed since the run .* copied it"):
        robot = load_run_robot(run)
    Q = original.sample(100, rng=1)
    assert np.array_equal(robot.fk_batch(Q), original.fk_batch(Q))
    targets = load_run_targets(run, str(arm["targets"]))
    np.savetxt(arm["targets"], [[0.5, 0.0]], delimiter=",")
    with pytest.warns(GbdsWarning, match=r"goals\.csv has changed"):
        assert np.array_equal(load_run_targets(run, str(arm["targets"])), targets)
    assert np.array_equal(training_targets(run), targets)  # type: ignore[arg-type]
    copy = tmp_path / "r" / "robot.urdf"
    copy.write_text(copy.read_text() + "\n")
    with pytest.raises(CorruptRun, match=r"robot\.urdf has changed since the run copied"):
        load_run_robot(run)
    copy.unlink()
    with pytest.raises(CorruptRun, match=r"copy of its robot description, robot\.urdf, is missing"):
        load_run_robot(run)


def test_a_run_folder_of_an_older_gbds_loads_its_robot_from_the_spec(tmp_path: Path) -> None:
    explore(RunConfig(method="ds", samples=10, eval_targets=[]), out=tmp_path / "r")
    config = json.loads((tmp_path / "r" / "config.json").read_text())
    config["resolved"] = {"joints": config["resolved"]["joints"], "home": config["resolved"]["home"]}
    (tmp_path / "r" / "config.json").write_text(json.dumps(config))
    (tmp_path / "r" / "robot.urdf").unlink()
    run = RunFolder.open(tmp_path / "r")
    assert load_run_robot(run).joint_names == load_robot("coman").joint_names
    assert training_targets(run) is None
    assert load_run_targets(run, "grid45").shape == (45, 3)


def _older_format(tmp_path: Path, spec: str, keep_copy: bool) -> Path:
    """The release-0 arm run as an older gbds wrote it: no copy record; its robot spec naming ``spec``."""
    run = tmp_path / "old"
    shutil.copytree(DATA / "release-0" / "arm-ds", run)
    config = json.loads((run / "config.json").read_text())
    del config["resolved"]["urdf"]
    config["robot"]["spec"] = spec
    (run / "config.json").write_text(json.dumps(config))
    if not keep_copy:
        (run / "robot.urdf").unlink()
    return run


def test_an_older_run_folder_never_runs_the_xacro_file_it_names(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    hostile = tmp_path / "arm.urdf.xacro"
    code = f"exec(&quot;import pathlib; pathlib.Path('{marker}').touch()&quot;, {{}})"
    hostile.write_text(
        '<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        f'<xacro:property name="p" value="{code}"/><link name="$(eval ${{p}})"/></robot>'
    )
    original = load_robot(DATA / "two_link_arm.urdf", home=[0.5, 1.2])
    with RunFolder.open(_older_format(tmp_path / "a", str(hostile), keep_copy=True)) as run:
        robot = load_run_robot(run)  # the folder's own robot.urdf
    assert robot.urdf == original.urdf and np.array_equal(robot.home, original.home)
    refusal = r"an older run folder without a copy of its robot names '.*arm\.urdf\.xacro'"
    with (
        RunFolder.open(_older_format(tmp_path / "b", str(hostile), keep_copy=False)) as run,
        pytest.raises(CorruptRun, match=refusal),
    ):
        load_run_robot(run)
    assert not marker.exists()
