"""Config sections: each names its component and holds every parameter the run does not supply, completed
with the component's defaults (those left to the task dimension resolved); the flat keywords of the
release before sections map onto them; the explorer's record is found in both layouts of config.json."""

from __future__ import annotations

import pytest

from gbds.exceptions import CorruptRun, GbdsWarning, InvalidInput
from gbds.runs.sections import (
    EXPLORER,
    LEARNER,
    complete,
    configured,
    flat_values,
    is_flat,
    own_targets,
    parameter_names,
    recorded_explorer,
    resolved_defaults,
    sections,
)


def test_a_section_is_completed_with_its_components_defaults() -> None:
    assert complete(EXPLORER, {}, "xyz") == {"method": "ds", "step_width": 0.05, "home_period": 100}
    assert complete(EXPLORER, {"method": "gb", "steps": 4}, "xyz") == {
        "method": "gb",
        "targets": "grid45",  # a target set's name: the run resolves it to the targets
        "steps": 4,
        "p_home": 0.1,
    }
    learner = complete(LEARNER, {"radius": None}, "xz")  # None: the map's default for k = 2
    assert learner == {
        "kind": "llm",
        "radius": 0.03,
        "learning_rate": 1.0,
        "cutoff": 3.0,
        "initial_capacity": 1024,
    }
    assert complete(LEARNER, {"cutoff": 2.0}, "pose")["cutoff"] == 2.0
    assert resolved_defaults(LEARNER.registry["llm"], "pose") == {"radius": 0.05, "cutoff": 1.7}
    # what the run supplies from its robot is no parameter of the section
    assert "task_space" not in configured(EXPLORER, "gb") and "q_home" not in configured(LEARNER, "llm")
    assert {"steps", "step_width", "radius", "transit_step", "goal_margin"} <= parameter_names()


def test_flat_keywords_go_to_the_section_of_the_component_that_takes_them() -> None:
    with pytest.warns(GbdsWarning, match=r"step_width=1.0 is ignored: only the explorers .*ds.* take it"):
        out = sections(
            None, None, None, {"method": "gb", "steps": 3, "radius": 0.04, "step_width": 1.0}, "xyz"
        )
    assert out["explorer"]["steps"] == 3 and "step_width" not in out["explorer"]  # ds's: left out
    assert out["learner"]["radius"] == 0.04
    assert out["collisions"] == {"backend": "geometric", "parameters": {}, "mode": "none", "obstacles": None}
    flat = flat_values(out)
    assert (flat["method"], flat["learner"], flat["collisions"], flat["steps"]) == ("gb", "llm", "none", 3)
    assert own_targets(out["explorer"]) == "grid45" and own_targets(complete(EXPLORER, {}, "xyz")) is None
    with pytest.raises(InvalidInput, match="unknown run option 'steppes'; did you mean 'steps'"):
        sections(None, None, None, {"steppes": 3}, "xyz")


def test_the_explorers_record_is_found_in_both_layouts() -> None:
    record = {"method": "ds", "step_width": 0.05, "home_period": 100}
    flat = {"method": "ds", "step_width": 0.05, "explorer": record}  # the release before sections
    assert is_flat(flat) and recorded_explorer(flat) == record
    layered = {"explorer": {"method": "ds"}, "resolved": {"explorer": record}}
    assert not is_flat(layered) and recorded_explorer(layered) == record
    assert recorded_explorer({"explorer": {"method": "ds"}}) is None  # a gbds before the record
    with pytest.raises(CorruptRun, match="explorer record is not an object"):
        recorded_explorer({"resolved": {"explorer": [1]}})
