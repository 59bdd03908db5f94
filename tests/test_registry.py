"""Registries: components by name with their parameters read from the signature and the docstring, clear
refusals, and an installed package's entry points loaded at the first lookup of their name."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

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
