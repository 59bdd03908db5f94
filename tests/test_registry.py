"""Registries: components by name with their parameters read from the signature and the docstring, clear
refusals, and an installed package's entry points loaded at the first lookup of their name, up to
``gbds explore --method theirs`` in a process of its own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from gbds._registry import Parameter, Registry
from gbds.exceptions import InvalidInput


class Walker:
    """A component for the tests.

    Args:
        step: the step [m] of a walk, as long as
            it is positive.
        turns: turns per walk (:func:`~gbds.voxels.coverage` is not involved).
    """

    def __init__(self, task_space: object, step: float = 0.1, turns: int = 2, *args: int, **kw: int) -> None:
        self.step, self.turns = step, turns


class Stander:
    def __init__(self, height: float) -> None:
        self.height = height


def _registry() -> Registry[object]:
    registry: Registry[object] = Registry("walker")
    registry.register("walk", Walker)
    registry.register("stand", Stander)
    return registry


def test_components_are_found_by_name_with_their_parameters() -> None:
    registry = _registry()
    assert registry["walk"] is Walker and "walk" in registry and "run" not in registry
    assert registry.names() == ["stand", "walk"] == list(registry) and len(registry) == 2
    assert registry.name_of(Walker) == "walk" and registry.name_of(int) is None
    parameters = registry.parameters("walk")
    assert list(parameters) == ["task_space", "step", "turns"]  # *args and **kwargs left out
    assert parameters["step"] == Parameter(
        "step", 0.1, "float", "the step [m] of a walk, as long as it is positive."
    )
    assert parameters["turns"].doc == "turns per walk (coverage is not involved)."
    assert parameters["task_space"].required and not parameters["turns"].required
    assert registry.default("walk", "turns") == 2
    assert registry.parameters("stand")["height"].doc == ""
    assert registry.register("walk", Walker) is Walker  # the same class again is no change
    registry.unregister("stand")
    assert registry.names() == ["walk"] and registry.register("stand", Stander) is Stander


@pytest.mark.parametrize(
    ("call", "named"),
    [
        (lambda r: r["run"], "unknown walker 'run'; valid: stand, walk"),
        (lambda r: r[["walk"]], "unknown walker \\['walk'\\]"),
        (lambda r: r.default("walk", "speed"), "walker 'walk' has no parameter 'speed'"),
        (lambda r: r.register("walk", Stander), "walker 'walk' is registered already \\(Walker\\)"),
        (lambda r: r.register("a b", Walker), "a walker name must be letters, digits"),
        (lambda r: r.register("", Walker), "a walker name must be letters, digits"),
        (lambda r: r.register("fn", len), "a walker must be a class, got <built-in function len>"),
        (lambda r: r.unregister("run"), "unknown walker 'run'; valid: stand, walk"),
    ],
)
def test_refusals_name_the_problem(call: object, named: str) -> None:
    with pytest.raises(InvalidInput, match=named):
        call(_registry())  # type: ignore[operator]


def _package(site: Path, group: str, entries: dict[str, str], modules: dict[str, str]) -> None:
    """An installed distribution ``theirlab`` in ``site``: its modules and its entry points."""
    for name, text in modules.items():
        (site / "theirlab").mkdir(parents=True, exist_ok=True)
        (site / "theirlab" / f"{name}.py").write_text(textwrap.dedent(text))
    (site / "theirlab" / "__init__.py").touch()
    info = site / "theirlab-1.0.dist-info"
    info.mkdir(exist_ok=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: theirlab\nVersion: 1.0\n")
    lines = [f"{name} = {target}" for name, target in entries.items()]
    with (info / "entry_points.txt").open("a") as f:
        f.write(f"[{group}]\n" + "\n".join(lines) + "\n\n")


def test_entry_points_are_loaded_at_the_first_lookup_of_their_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    module = """
        class Hopper:
            def __init__(self, height: float = 0.2) -> None:
                self.height = height
    """
    entries = {"hop": "theirlab.hopper:Hopper", "broken": "theirlab.missing:Nothing"}
    _package(tmp_path, "gbds.test_walkers", entries, {"hopper": module})
    monkeypatch.syspath_prepend(str(tmp_path))
    registry: Registry[object] = Registry("walker", group="gbds.test_walkers")
    registry.register("walk", Walker)
    assert registry.names() == ["broken", "hop", "walk"] and "hop" in registry
    assert "theirlab.hopper" not in sys.modules  # listed, not loaded
    assert registry.parameters("hop")["height"].default == 0.2
    assert registry.name_of(registry["hop"]) == "hop" and "theirlab.hopper" in sys.modules
    with pytest.raises(InvalidInput, match="walker 'broken' .*theirlab.missing:Nothing.* cannot be loaded"):
        registry["broken"]
    with pytest.raises(InvalidInput, match="unknown walker 'jump'; valid: broken, hop, walk"):
        registry["jump"]


EXPLORER = """
    import numpy as np

    from gbds.exploration.direction_sampling import DirectionSampling


    class Spiral(DirectionSampling):
        '''Direction Sampling whose new directions turn away from the last one.

        Args:
            step_width: eps [m].
            home_period: samples between returns home.
            twist: how far each new direction turns from the last one.
        '''

        name = "spiral"

        def __init__(self, step_width: float = 0.05, home_period: int = 100, twist: float = 0.5) -> None:
            super().__init__(step_width, home_period)
            self.twist = twist

        def new_direction(self, x):
            turned = super().new_direction(x) + self.twist * self._direction
            return turned / np.linalg.norm(turned)

        def config(self):
            return {**super().config(), "twist": self.twist}
"""
LEARNER = """
    from gbds.learning.local_linear_map import LocalLinearMap


    class CoarseMap(LocalLinearMap):
        '''A local linear map of twice the radius.'''

        def __init__(self, q_home, n_task, radius: float = 0.06, learning_rate: float = 1.0, cutoff=None):
            super().__init__(q_home, n_task, radius=radius, learning_rate=learning_rate, cutoff=cutoff)
"""


def test_a_labs_package_adds_an_explorer_and_a_learner_to_gbds(tmp_path: Path) -> None:
    site = tmp_path / "site"
    _package(site, "gbds.explorers", {"spiral": "theirlab.spiral:Spiral"}, {"spiral": EXPLORER})
    _package(site, "gbds.learners", {"coarse": "theirlab.coarse:CoarseMap"}, {"coarse": LEARNER})
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}

    def gbds(*args: str) -> subprocess.CompletedProcess[str]:
        command = [sys.executable, "-m", "gbds.cli", *args]
        return subprocess.run(command, capture_output=True, text=True, env=env, check=False)

    helped = gbds("explore", "--help")
    assert "spiral (Spiral)" in helped.stdout and "coarse (CoarseMap)" in helped.stdout
    assert "spiral: how far each new direction turns from the last one (0.5)" in " ".join(
        helped.stdout.split()
    )
    run = tmp_path / "run"
    explored = gbds(
        "explore", "coman", "--method", "spiral", "--twist", "0.25", "--learner", "coarse",
        "--radius", "0.05", "--samples", "600", "--eval-every", "300", "--out", str(run), "--json", "--quiet",
    )  # fmt: skip
    assert explored.returncode == 0, explored.stderr
    config = json.loads((run / "config.json").read_text())
    assert config["explorer"] == {"method": "spiral", "step_width": 0.05, "home_period": 100, "twist": 0.25}
    assert config["learner"]["kind"] == "coarse" and config["learner"]["radius"] == 0.05
    assert config["resolved"]["explorer"]["twist"] == 0.25
    resumed = gbds("explore", "--out", str(run), "--resume", "--samples", "900", "--json", "--quiet")
    assert resumed.returncode == 0, resumed.stderr
    # the learner is rebuilt through the registry: by the report, the model file and the learned IK
    evaluated = gbds("evaluate", str(run), "--json", "--truth-samples", "2000")
    assert evaluated.returncode == 0, evaluated.stderr
    assert json.loads(evaluated.stdout)["samples"] == 900
    assert gbds("export", str(run), str(tmp_path / "model.npz")).returncode == 0
    with np.load(tmp_path / "model.npz") as model:
        assert str(model["learner_kind"]) == "coarse"
    solved = gbds("ik", str(tmp_path / "model.npz"), "--target", "0.3,-0.2,0.5", "--json")
    assert solved.returncode == 0, solved.stderr
    unknown = gbds("explore", "coman", "--method", "spiral2", "--samples", "10", "--quiet")
    assert unknown.returncode == 2 and "invalid choice: 'spiral2'" in unknown.stderr
