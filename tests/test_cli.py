"""The command line in a real subprocess (and, where the entry point is not what is tested, ``main`` in this
process): JSON output, and errors as one line without a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from gbds.cli.main import main
from gbds.cli.summary import Progress, announce_compile, duration, size
from gbds.runs.config import RunConfig
from gbds.runs.warmup import (
    COLD_SECONDS,
    COLLISION_SECONDS,
    compiled_before,
    compiled_for,
    compiles_collisions,
)
from tests.conftest import DATA, warm


def gbds(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gbds.cli", *args], capture_output=True, text=True, timeout=120, check=False
    )


def test_durations_and_sizes_keep_two_significant_digits() -> None:
    """A run of 34 ms reads "0.034 s", not "0.0 s"; longer ones keep a tenth of a second."""
    durations = [duration(t) for t in (0.034, 0.5, 0.96, 12.34, 0.0)]
    assert durations == ["0.034 s", "0.5 s", "1.0 s", "12.3 s", "0 s"]
    assert [size(n) for n in (999.0, 310e6, 4.24e9)] == ["999 B", "310 MB", "4.24 GB"]


def test_info_json() -> None:
    res = gbds("info", "coman", "--json")
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert [j["name"] for j in info["joints"]][:2] == ["base_x", "base_y"]
    assert {"name", "type", "lower", "upper"} <= set(info["joints"][0])
    assert info["end_effector"] == "hand"
    assert len(info["home"]) == 9
    assert info["home_position"][2] == pytest.approx(0.5265, abs=1e-3)


def test_info_text_and_options() -> None:
    res = gbds("info", "coman", "--end-effector", "wrist", "--joints", "RShSag,RElbj")
    assert res.returncode == 0, res.stderr
    assert "end-effector: wrist" in res.stdout
    learned, locked = res.stdout.split("\nlocked (")
    assert "RElbj" in learned and "WaistLat" not in learned
    assert "WaistLat=0" in locked  # the joints not learned, with the values they are held at


def test_robots_lists_builtin_and_example_robot_data() -> None:
    res = gbds("robots", "--json")
    assert res.returncode == 0, res.stderr
    listed = json.loads(res.stdout)
    assert listed["builtin"] == ["coman"]
    assert {"panda", "ur5"} <= set(listed["example_robot_data"])


_ERRORS = [
    (("info", "coman", "--end-effector", "hnd"), "unknown frame 'hnd'"),
    (("info", "coman", "--joints", "RElbow"), "unknown joint 'RElbow'"),
    (("info", "no_such_robot"), "unknown robot"),
    (("info", str(DATA / "malformed.urdf")), "malformed URDF"),
    (("info", str(DATA / "broken.urdf.xacro")), "xacro failed"),
    (("info", str(DATA / "nothing_here.urdf")), "not found"),
    (("info", "coman", "--planar-base", "1,2"), "four numbers"),
    (("explore", "coman", "--samples", "1.5"), "--samples must be a whole number >= 1, got 1.5"),
    (("explore", "coman", "--seed", "-1"), "--seed must be a whole number >= 0, got -1"),
    (
        ("explore", "coman", "--samples", "10", "--noise-weights", "-1,1,1,1,1,1,1,1,1"),
        "--noise-weights: value 1 must be >= 0",
    ),
]


def test_an_error_is_one_line_without_traceback_from_the_console_entry() -> None:
    """The real entry point, once: the other cases run ``main`` in this process (the same code after
    ``sys.argv``), which saves a subprocess's start of gbds per case."""
    args, message = _ERRORS[0]
    res = gbds(*args)
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert message in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(("args", "message"), _ERRORS)
def test_errors_are_one_line_without_traceback(
    capsys: pytest.CaptureFixture[str], args: tuple[str, ...], message: str
) -> None:
    code = main(list(args))
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    assert err.startswith("gbds: error: ") and message in err
    assert len(err.strip().splitlines()) == 1


@warm
def test_explore_active_with_its_options(tmp_path: Path) -> None:
    out = str(tmp_path / "run")
    res = gbds(
        "explore", "coman", "--method", "active", "--samples", "1500", "--max-tries", "3", "--cell", "0.2",
        "--transit-step", "0.3", "--out", out, "--json", "--quiet",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    config = json.loads((tmp_path / "run" / "config.json").read_text())
    assert config["explorer"]["max_tries"] == 3 and config["explorer"]["cell"] == 0.2
    assert config["explorer"]["transit_step"] == 0.3
    assert json.loads(res.stdout)["samples"] == 1500
    bad = gbds("explore", "coman", "--method", "active", "--max-tries", "0", "--samples", "10", "--quiet")
    assert bad.returncode == 2 and "--max-tries must be a whole number >= 1, got 0" in bad.stderr


@warm
def test_resume_of_a_finished_run_exits_0(tmp_path: Path) -> None:
    out = str(tmp_path / "run")
    made = gbds("explore", "coman", "--samples", "200", "--eval-every", "100", "--out", out, "--quiet")
    assert made.returncode == 0, made.stderr
    again = gbds("explore", "--out", out, "--resume", "--quiet")
    assert again.returncode == 0 and "Traceback" not in again.stderr
    assert "already has all its 200 samples; nothing to do (give --samples to extend it)" in again.stdout


def test_warmup_compiles_what_a_run_loads_and_a_fresh_cache_says_so(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert main(["warmup", "--method", "ds"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("ds: ready in ") and "compiling the exploration kernels of ds" in err
    assert compiled_before("ds")
    assert not compiled_before("ds", n_task=6)  # a pose run's block has the 6-axis map: not compiled yet
    assert announce_compile(RunConfig(method="ds"), quiet=False) is None
    assert capsys.readouterr().err == ""
    pose = RunConfig(robot={"spec": "coman", "task_axes": "pose"}, method="ds")
    assert announce_compile(pose, quiet=True) is not None
    monkeypatch.setenv("GBDS_CACHE_DIR", str(tmp_path))  # another cache: the kernels' binding is new there
    assert not compiled_before("ds")
    note = announce_compile(RunConfig(method="ds"), quiet=False)
    err = capsys.readouterr().err
    assert note is not None and note.startswith("compiling")
    assert err.startswith("gbds: compiling the exploration kernels (first run on this machine, about ")
    assert len(err.splitlines()) == 1
    assert announce_compile(RunConfig(method="ds"), quiet=True) is not None and capsys.readouterr().err == ""


def test_a_first_run_with_collision_checks_says_it_compiles_the_backends_kernels(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("GBDS_CACHE_DIR", str(tmp_path))  # a cache without any block bound
    checked = RunConfig(collisions="self")  # the default backend: its cut kernel in the block
    assert compiles_collisions(checked) and not compiled_for(checked)
    assert announce_compile(checked, quiet=False) == f"compiling (about {COLD_SECONDS + COLLISION_SECONDS} s)"
    err = capsys.readouterr().err
    assert "about 100 s, with the geometric collision checks; 'gbds warmup --collisions self' does it" in err
    coal = RunConfig(collisions={"mode": "self", "backend": "coal"})  # the generic loop: no block
    assert not compiles_collisions(coal) and compiled_for(coal)
    assert announce_compile(coal, quiet=False) is None and capsys.readouterr().err == ""
    assert not compiles_collisions(RunConfig()) and not compiled_for(RunConfig())


def test_the_progress_bar_is_drawn_before_the_first_block(capsys: pytest.CaptureFixture[str]) -> None:
    progress = Progress(True, 1000, "compiling (about 40 s)")
    first = capsys.readouterr().err
    assert "compiling (about 40 s)" in first and "0/1" in first
    progress(500, 1000)
    progress.close()
    rest = capsys.readouterr().err
    assert "500/1" in rest and "compiling" not in rest.split("\r")[-1]
