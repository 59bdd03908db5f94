"""Run folders, configs and a model file made by the release (gbds 0.1.0, ``tests/data/release-0``): they
open, resolve to the same components, evaluate to the numbers that release computed, resume and extend bit
for bit, and the model file solves to the release's answers."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import gbds
from gbds.analysis.report import learner_at
from gbds.ik.solver import LearnedIK
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.robot.collision_backends import UNNAMED_BACKEND
from gbds.robot.loading import load_robot
from gbds.runs.config import RunConfig, build_explorer, eval_target_names
from gbds.runs.copies import load_run_robot, load_run_targets, run_components
from gbds.runs.folder import RunFolder
from gbds.runs.run import check_explorer, explore, open_run, resume
from tests.conftest import DATA
from tests.test_run import assert_identical

RELEASE = DATA / "release-0"
#: What the release computed (tests/data/release-0/README.md): mean and max reaching error [m] of each run's
#: learner on its first evaluation set, and its prototypes, at each checkpoint.
NUMBERS = {
    ("coman-gb", 500): (0.043523501296758534, 0.10347671142192516, 196),
    ("arm-ds", 500): (0.0637510287819432, 0.10815128048464873, 172),
    ("arm-ds", 1000): (0.06254483521249359, 0.10639001997523542, 274),
    ("arm-self", 1000): (0.06692031798652878, 0.109270656783842, 376),
    ("panda-pose-gb", 500): (0.0525448244861286, 0.1088242737065951, 124),
}
RUNS = sorted({name for name, _ in NUMBERS})
#: The keys a run folder adds to the config's own in config.json.
ADDED = ("gbds_version", "explorer", "resolved", "run_id")


def _data(path: Path) -> dict[str, Any]:
    return dict(json.loads(path.read_text()))


def _flat(data: dict[str, Any], **changes: Any) -> RunConfig:
    """The config as the release's users wrote it: RunConfig's flat keywords, with the collision backend
    they had (coal, then the only one: what a config that names none still means when it is read)."""
    given = {k: v for k, v in data.items() if k not in ADDED}
    if given.get("collisions", "none") != "none":
        given["collision_backend"] = UNNAMED_BACKEND
    return RunConfig(**{**given, **changes})


def _copy(name: str, tmp_path: Path) -> Path:
    return Path(shutil.copytree(RELEASE / name, tmp_path / name))


@pytest.mark.parametrize(("name", "n"), sorted(NUMBERS))
def test_a_release_folder_evaluates_to_the_release_numbers(name: str, n: int) -> None:
    config, run = open_run(RELEASE / name)
    robot = load_run_robot(run)
    names, _ = eval_target_names(config, robot)
    learner = learner_at(run, n)
    assert isinstance(learner, LocalLinearMap)  # the release's runs record no learner kind
    errors = gbds.reaching_errors(robot, learner, load_run_targets(run, names[0], robot))
    assert (float(errors.mean()), float(errors.max()), learner.n_prototypes) == NUMBERS[(name, n)]
    state, rebuilt = learner.state(), LearnedIK.from_run(RELEASE / name, at=n).learner.state()
    assert state.keys() == rebuilt.keys() and all(np.array_equal(state[k], rebuilt[k]) for k in state)


@pytest.mark.parametrize("name", RUNS)
def test_a_release_config_is_its_flat_spelling_and_rebuilds_its_explorer(name: str) -> None:
    data = _data(RELEASE / name / "config.json")
    config, run = open_run(RELEASE / name)
    assert config == _flat(data) == RunConfig.from_json(config.to_json())
    built = run_components(run, config)
    check_explorer(run, built.explorer)  # the explorer the release recorded is the one rebuilt
    assert json.loads(json.dumps(built.explorer.config())) == data["explorer"]


@pytest.mark.parametrize("name", ["arm-active", "arm-progress", "arm-all"])
def test_release_configs_of_every_method_rebuild_their_explorers(name: str) -> None:
    data = _data(RELEASE / "configs" / f"{name}.json")
    config = RunConfig.from_json(data)
    assert config == _flat(data)
    robot = load_robot(DATA / "two_link_arm.urdf", home=data["robot"]["home"])
    assert json.loads(json.dumps(build_explorer(config, robot).config())) == data["explorer"]


@pytest.mark.parametrize("name", RUNS)
def test_a_fresh_run_of_the_flat_config_makes_the_release_bits(name: str, tmp_path: Path) -> None:
    data = _data(RELEASE / name / "config.json")
    run = RunFolder.open(RELEASE / name)
    explore(_flat(data), out=tmp_path / "fresh", robot=load_run_robot(run))
    assert_identical(RELEASE / name, tmp_path / "fresh")


def test_a_release_folder_resumes_from_its_checkpoint_to_the_release_bits(tmp_path: Path) -> None:
    folder = _copy("arm-ds", tmp_path)
    # as if killed after the checkpoint at 500: what came after is discarded and made anew
    progress = _data(folder / "progress.json")
    progress.update(samples=500, chunks=progress["chunks"][:1], checkpoints=[500])
    (folder / "progress.json").write_text(json.dumps(progress))
    resume(folder)
    assert_identical(RELEASE / "arm-ds", folder)
    assert (
        RunFolder.open(folder).metrics()["evaluations"]
        == RunFolder.open(RELEASE / "arm-ds").metrics()["evaluations"]
    )


@pytest.mark.parametrize("name", RUNS)
def test_a_release_folder_extends_as_a_fresh_run_made_that_long(name: str, tmp_path: Path) -> None:
    data = _data(RELEASE / name / "config.json")
    folder = _copy(name, tmp_path)
    total = data["samples"] + 500
    resume(folder, samples=total)
    explore(_flat(data, samples=total), out=tmp_path / "fresh", robot=load_run_robot(RunFolder.open(folder)))
    assert_identical(tmp_path / "fresh", folder)
    assert RunConfig.from_json(_data(folder / "config.json")) == _flat(data, samples=total)


def test_the_cli_extends_a_release_folder(tmp_path: Path) -> None:
    folder = _copy("coman-gb", tmp_path)
    done = subprocess.run(
        [sys.executable, "-m", "gbds.cli", "explore", "--out", str(folder), "--resume", "--samples", "700"]
        + ["--method", "gb", "--json", "--quiet"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["samples"] == 700 and RunFolder.open(folder).n_samples == 700


def test_the_release_model_file_solves_to_the_release_answers() -> None:
    """The map's own answers are the release's bit for bit; the refinements have changed since (more
    starts, feedback's re-probing: docs/ik.md), so theirs must reach every target the release's reached,
    and end about as close to the others (most of them out of the arm's reach: 5-10 cm off either way)."""
    ik = LearnedIK.from_file(RELEASE / "arm-ds-model.npz")
    assert ik.checker is None and ik.trust is None  # a file of a gbds before collision checks and trust
    with np.load(RELEASE / "arm-ds-answers.npz") as answers:
        X = answers["X"]
        solution = ik.solve(X, refine="none")
        assert np.array_equal(solution.q, answers["none.q"])
        assert np.array_equal(solution.error, answers["none.error"])
        for refine in ("feedback", "jacobian"):
            solution, then = ik.solve(X, refine=refine), answers[f"{refine}.error"]
            assert (solution.reached | (then > 1e-4)).all(), refine  # 1e-4 m: solve's default tol
            assert (solution.error <= np.maximum(then, 1e-4) + 1e-3).all(), refine  # measured: 0.4 mm
    run_ik = LearnedIK.from_run(RELEASE / "arm-ds")
    assert np.array_equal(run_ik.solve(X).q, ik.solve(X).q)
