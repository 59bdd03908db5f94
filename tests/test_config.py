"""RunConfig as users type it: every field checked by name, robot specs as strings or objects (a typo
named with the closest key), config.json of wrong types named, and the default evaluation set."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from gbds.exceptions import CorruptRun, GbdsWarning, InvalidInput
from gbds.robot.model import Robot
from gbds.runs.config import RunConfig, build_explorer, build_learner, eval_target_names
from gbds.runs.run import explore
from tests.conftest import DATA


@pytest.mark.parametrize(
    ("options", "named"),
    [
        ({"samples": 1.5}, "samples must be an integer >= 1, got 1.5"),
        ({"samples": True}, "samples must be an integer"),
        ({"samples": "lots"}, "samples must be an integer"),
        ({"samples": 0}, "samples must be an integer >= 1"),
        ({"seed": -1}, "seed must be an integer >= 0, got -1"),
        ({"eval_every": 2.0}, "eval_every must be an integer"),
        ({"method": "gb", "steps": 1.5}, "steps must be an integer"),
        ({"radius": "0.1"}, "radius must be a number"),
        ({"sigma": float("nan")}, "sigma must be a finite number"),
        ({"method": "gb", "p_home": True}, "p_home must be a number"),
        ({"method": "dss"}, "unknown explorer 'dss'; valid: active, ds, gb, progress"),
        ({"learner": "lmm"}, "unknown learner 'lmm'; valid: llm"),
        ({"method": "gb", "targets": 3}, "targets must be a non-empty string"),
        (
            {"explorer": {"method": "ds", "steps": 4}},
            "explorer 'ds' has no parameter 'steps'; valid: step_width",
        ),
        ({"explorer": 5}, "explorer must be a method name or an object of its parameters"),
        ({"explorer": {"step_width": 0.1}, "step_width": 0.2}, "step_width is given twice"),
        ({"explorer": "gb", "method": "ds"}, "method is given twice"),
        ({"stepwidth": 0.1}, "unknown run option 'stepwidth'; did you mean 'step_width'"),
        ({"collisions": "some"}, "collisions must be one of none, self, all"),
        ({"collisions": {"backend": "fcl"}}, "unknown collision backend 'fcl'; valid: coal"),
        ({"collisions": {"mode": "self", "floor": 0}}, "collisions has no entry 'floor'"),
        ({"collisions": "self", "obstacles": "wall.json"}, "obstacles must be given with collisions 'all'"),
        ({"keep": [5000]}, "keep count 5000 must be an integer from 1 to 3000"),
        ({"keep": "1000"}, "keep must be a list of sample counts"),
        ({"noise_weights": [1.0, -1.0]}, r"noise_weights\[1\] must be >= 0"),
        ({"noise_weights": ["a"]}, r"noise_weights\[0\] must be a number"),
        ({"noise_weights": 1.0}, "noise_weights must be a list"),
        ({"eval_targets": [1]}, "each of eval_targets must be a non-empty string"),
        ({"eval_targets": 5}, "eval_targets must be a list"),
        (
            {"robot": {"spec": "ur10", "endeffector": "tool0"}},
            "no option 'endeffector'; did you mean 'end_effector'",
        ),
        ({"robot": 5}, "robot must be a robot name or file"),
        ({"robot": {"spec": 5}}, "robot spec must be a robot name or file"),
    ],
)
def test_a_wrong_field_is_refused_by_name(options: dict[str, object], named: str) -> None:
    with pytest.raises(InvalidInput, match=named):
        RunConfig(**{"samples": 3000, **options})  # type: ignore[arg-type]


def test_what_users_type_is_taken_in_its_canonical_type() -> None:
    config = RunConfig(
        robot="ur10",  # type: ignore[arg-type]
        samples=np.int64(3000),  # type: ignore[arg-type]
        seed=np.uint8(4),  # type: ignore[arg-type]
        method="gb",
        radius=np.float32(0.25),
        steps=np.int16(4),
        keep=(1000, np.int32(2000)),  # type: ignore[arg-type]
        noise_weights=np.array([1, 0.5]),  # type: ignore[arg-type]
        eval_targets="grid45",  # type: ignore[arg-type]
        targets=Path("t.csv"),
    )
    assert config.robot == {"spec": "ur10"}
    assert type(config.samples) is int and type(config.seed) is int and config.keep == [1000, 2000]
    assert type(config.learner["radius"]) is float and config.noise_weights == [1.0, 0.5]
    assert type(config.explorer["steps"]) is int
    assert config.eval_targets == ["grid45"] and config.explorer["targets"] == "t.csv"
    assert RunConfig.from_json(config.to_json()) == config


def test_all_zero_noise_weights_warn() -> None:
    with pytest.warns(GbdsWarning, match="never leave its home posture"):
        RunConfig(noise_weights=[0.0, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        data = RunConfig(noise_weights=[0.0, 1.0]).to_json()
        RunConfig.from_json({**data, "noise_weights": [0, 0]})  # said once, when the run was made


@pytest.mark.parametrize(
    ("data", "named"),
    [
        ({"samples": "lots"}, r"config\.json: samples must be an integer"),
        ({"robot": {"endeffector": "hand"}}, r"config\.json: robot has no option 'endeffector'"),
        ({"eval_targets": "grid45", "keep": [1, "2"]}, r"config\.json: keep count '2'"),
        ({"colour": "red"}, r"config\.json has unknown keys \['colour'\]"),
    ],
)
def test_config_json_of_wrong_types_is_named(data: dict[str, object], named: str) -> None:
    with pytest.raises(CorruptRun, match=named):
        RunConfig.from_json(data)
    with pytest.raises(CorruptRun, match="must hold a JSON object"):
        RunConfig.from_json([1, 2])  # type: ignore[arg-type]
    assert RunConfig.from_json({"run_id": "abc", "resolved": {}}) == RunConfig()


def test_the_default_evaluation_set_fits_the_method_and_the_robot(planar20: Robot, coman: Robot) -> None:
    assert RunConfig().eval_targets is None
    assert eval_target_names(RunConfig(method="gb", targets="cube27"), coman) == (["cube27"], None)
    assert eval_target_names(RunConfig(method="ds"), coman) == (["grid45"], None)
    names, note = eval_target_names(RunConfig(method="active"), planar20)
    assert names == [] and note is not None and "2-D (xy)" in note and "grid45 is 3-D" in note
    assert eval_target_names(RunConfig(eval_targets=[]), coman) == (
        [],
        "no evaluation set was given (eval_targets is empty)",
    )


def test_the_summary_names_the_evaluation_set(tmp_path: Path) -> None:
    targets = tmp_path / "targets.csv"
    np.savetxt(targets, [[0.5, 0.0], [0.6, 0.2]], delimiter=",")
    robot = {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy", "home": [0.12] * 20}
    gb = explore(RunConfig(robot=robot, method="gb", targets=str(targets), samples=500, eval_every=500))
    summary = gb.summary()
    assert summary["eval_set"] == str(targets) and summary["eval_note"] is None and "mean_error_m" in summary
    ds = explore(RunConfig(robot=robot, method="ds", samples=500)).summary()  # a 2-D arm: no grid45
    assert ds["eval_set"] is None and "2-D" in ds["eval_note"] and "mean_error_m" not in ds


def test_sections_hold_every_parameter_of_their_components() -> None:
    config = RunConfig(method="active", samples=3000)
    assert config.explorer == {
        "method": "active",
        "step_width": 0.05,
        "home_period": 100,
        "cell": 0.1,
        "p_random": 0.05,
        "spread": 0.2,
        "max_tries": 2,
        "choices": 1,
        "transit_step": 0.4,
    }
    assert config.learner == {
        "kind": "llm",
        "radius": 0.03,
        "learning_rate": 1.0,
        "cutoff": 3.0,
        "initial_capacity": 1024,
    }
    assert config.collisions == {"backend": "geometric", "parameters": {}, "mode": "none", "obstacles": None}
    pose = RunConfig(robot={"spec": "panda", "task_axes": "pose"}, method="gb")
    assert pose.explorer == {"method": "gb", "targets": "grid45", "steps": 5, "p_home": 0.1}
    assert (pose.learner["radius"], pose.learner["cutoff"]) == (0.05, 1.7)  # the map's pose defaults
    assert None not in config.to_json()["learner"].values()


def test_the_flat_spelling_maps_onto_the_sections() -> None:
    flat = RunConfig(method="gb", steps=4, radius=0.04, collisions="self", samples=3000)
    sections = RunConfig(
        explorer={"method": "gb", "steps": 4},
        learner={"kind": "llm", "radius": 0.04},
        collisions={"mode": "self"},
        samples=3000,
    )
    assert (
        flat
        == sections
        == RunConfig(explorer="gb", learner="llm", steps=4, radius=0.04, collisions="self", samples=3000)
    )
    assert RunConfig(**flat.flat()) == flat  # the flat spelling of a config makes it again
    assert flat.flat()["method"] == "gb" and flat.flat()["steps"] == 4 and flat.flat()["collisions"] == "self"
    # a parameter of another method than the config's is left out, as it was always unused, and said so
    with pytest.warns(GbdsWarning) as said:
        assert RunConfig(method="ds", steps=4, targets="cube27") == RunConfig(method="ds")
    assert [str(w.message).split(" is ignored")[0] for w in said] == ["steps=4", "targets='cube27'"]
    assert "only the explorer gb takes it, and the run has the explorer ds" in str(said[0].message)
    assert "give them as eval_targets" in str(said[1].message)
    wall = str(DATA / "obstacles_wall.json")
    assert RunConfig(collisions="all", obstacles=wall).collisions == {
        "backend": "geometric",
        "parameters": {},
        "mode": "all",
        "obstacles": wall,
    }


def test_a_parameters_range_is_checked_by_its_component(coman: Robot) -> None:
    config = RunConfig(method="gb", steps=0)  # an integer: its range is Goal Babbling's to check
    with pytest.raises(InvalidInput, match="steps must be an integer >= 1, got 0"):
        build_explorer(config, coman)
    with pytest.raises(InvalidInput, match="radius must be"):
        build_learner(RunConfig(radius=-1.0), coman)
