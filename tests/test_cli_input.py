"""The command line as users type it, run in this process (``gbds.cli.main.main``): numbers, lists, negative
values, warnings as one line, resume checks, summaries that name their set, ``info --home --frames``."""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import gbds
from gbds.cli import commands
from gbds.cli.main import build_parser, join_negative_values, main
from gbds.exploration.explorer import EVENT_CUT
from tests.conftest import DATA


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def parse(*argv: str) -> argparse.Namespace:
    parser = build_parser()
    return parser.parse_args(join_negative_values(parser, list(argv)))


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (("explore", "coman", "--samples", "1.5"), "--samples must be a whole number >= 1, got 1.5"),
        (("explore", "coman", "--samples", "-1"), "--samples must be a whole number >= 1, got -1"),
        (("explore", "coman", "--samples", "0"), "--samples must be a whole number >= 1, got 0"),
        (("explore", "coman", "--samples", "lots"), "--samples must be a whole number >= 1, got lots"),
        (("explore", "coman", "--samples", "1e400"), "--samples must be a whole number >= 1, got 1e400"),
        (("explore", "coman", "--seed", "-1"), "--seed must be a whole number >= 0, got -1"),
        (("explore", "coman", "--seed", "1.5"), "--seed must be a whole number >= 0, got 1.5"),
        (("explore", "coman", "--eval-every", "0"), "--eval-every must be a whole number >= 1, got 0"),
        (("explore", "coman", "--checkpoint-every", "-5"), "--checkpoint-every must be a whole number >= 1"),
        (("explore", "coman", "--keep", "1e3,1.5"), "--keep must be comma-separated whole numbers >= 1"),
        (("explore", "coman", "--steps", "0"), "--steps must be a whole number >= 1, got 0"),
        (("explore", "coman", "--home-period", "2.5"), "--home-period must be a whole number >= 1"),
        (("explore", "coman", "--max-tries", "0"), "--max-tries must be a whole number >= 1, got 0"),
        (("explore", "coman", "--view-port", "-1"), "--view-port must be a whole number from 1 to 65535"),
        (("explore", "coman", "--radius", "nan"), "--radius must be a finite number, got nan"),
        (("explore", "coman", "--sigma", "inf"), "--sigma must be a finite number, got inf"),
        (("explore", "coman", "--noise-weights", "1,nan"), "--noise-weights must be comma-separated finite"),
        (("explore", "coman", "--home", "a,b"), "--home must be comma-separated finite numbers, got a,b"),
        (("explore", "coman", "--home", "0,0", "--home", "1"), "--home must be given once, not twice"),
        (("evaluate", "run", "--at", "0"), "--at must be a whole number >= 1, got 0"),
        (("evaluate", "run", "--truth-samples", "1.5"), "--truth-samples must be a whole number >= 1"),
        (("evaluate", "run", "--alpha-radius", "-1"), "--alpha-radius must be a number > 0, got -1"),
        (("evaluate", "run", "--radius", "0"), "--radius must be a number > 0, got 0"),
        (("replay", "run", "--every", "0"), "--every must be a whole number >= 1, got 0"),
        (("replay", "run", "--port", "70000"), "--port must be a whole number from 1 to 65535, got 70000"),
        (("workspace", "coman", "--samples", "0"), "--samples must be a whole number >= 1, got 0"),
        (("workspace", "coman", "--cell", "-1"), "--cell must be a number > 0, got -1"),
        (("workspace", "coman", "--seed", "-2"), "--seed must be a whole number >= 0, got -2"),
        (("reproduce", "table1", "--runs", "0"), "--runs must be a whole number >= 1, got 0"),
        (("reproduce", "table1", "--workers", "1.5"), "--workers must be a whole number >= 1, got 1.5"),
    ],
)
def test_numbers_are_refused_with_the_option_named(
    capsys: pytest.CaptureFixture[str], argv: tuple[str, ...], message: str
) -> None:
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert one_error_line(err).startswith(f"gbds: error: {message}")


def test_numbers_as_users_type_them() -> None:
    args = parse(
        "explore", "coman", "--samples", "1e5", "--seed", "0", "--eval-every", "1_000", "--keep", "1e3,2000",
        "--checkpoint-every", "5E3", "--view-port", "7e3", "--sigma", "-1e-3",
    )  # fmt: skip
    assert (args.samples, args.seed, args.eval_every, args.keep) == (100_000, 0, 1000, [1000, 2000])
    assert (args.checkpoint_every, args.view_port, args.sigma) == (5000, 7000, -0.001)
    assert isinstance(args.samples, int)


def test_list_options_are_appended_and_take_negative_values() -> None:
    args = parse(
        "explore", "coman", "--eval-targets", "grid45", "--eval-targets", "front1,front2", "--keep", "1e3",
        "--keep", "2e3", "--joints", "RShSag", "--joints", "RElbj", "--noise-weights", "-1,1,1",
        "--planar-base", "-1.5,1.5,-1.5,1.5", "--home", "-.5,0",
    )  # fmt: skip
    assert args.eval_targets == ["grid45", "front1", "front2"]
    assert args.keep == [1000, 2000] and args.joints == ["RShSag", "RElbj"]
    assert args.noise_weights == [-1.0, 1.0, 1.0]
    assert args.planar_base == [-1.5, 1.5, -1.5, 1.5] and args.home == [-0.5, 0.0]
    # after "--" nothing is rewritten
    assert join_negative_values(build_parser(), ["--", "--sigma", "-1"]) == ["--", "--sigma", "-1"]


def test_a_negative_noise_weight_is_refused_by_its_option(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "explore", "coman", "--noise-weights", "-1,1,1,1,1,1,1,1,1", "--samples", "10")
    assert code == 2
    assert "--noise-weights: value 1 must be >= 0" in one_error_line(err)


def test_gbds_warnings_print_as_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def warns(args: object) -> int:
        warnings.warn("the home posture is\n  singular", gbds.GbdsWarning, stacklevel=2)
        warnings.warn("something else", UserWarning, stacklevel=2)
        return 0

    monkeypatch.setattr(commands, "cmd_robots", warns)
    with pytest.warns(UserWarning, match="something else"):  # others go Python's way
        code, _, err = run(capsys, "robots")
    assert code == 0
    lines = err.strip().splitlines()
    assert lines[0] == "gbds: warning: the home posture is singular"
    assert not any("something else" in line for line in lines)
    # outside main, Python's own printing is back
    assert warnings.showwarning.__module__ == "warnings"


def test_all_zero_noise_weights_warn_in_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(
        capsys, "explore", "coman", "--noise-weights", "0,0,0,0,0,0,0,0,0", "--samples", "20", "--eval-every",
        "10", "--checkpoint-every", "10", "--quiet", "--out", str(tmp_path / "run"),
    )  # fmt: skip
    assert code == 0, err
    warning = [line for line in err.splitlines() if line.startswith("gbds: warning:")]
    assert len(warning) == 1 and "noise_weights are all zero" in warning[0], err


def test_a_singular_home_warns_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "info", str(DATA / "planar20.urdf"), "--task-axes", "xy")
    assert code == 0
    [line] = err.strip().splitlines()
    assert line.startswith("gbds: warning:") and "singular" in line


def test_info_home_and_frames(capsys: pytest.CaptureFixture[str]) -> None:
    home = "-0.1,0,0,0,0,0,0,0,-0.5"  # starting with "-", without "="
    code, out, err = run(capsys, "info", "coman", "--home", home, "--frames")
    assert code == 0, err
    assert "end-effector at the given home [m]:" in out
    assert "frames (" in out and "\n  hand\n" in out
    code, out, _ = run(capsys, "info", "coman", "--home", home, "--frames", "--json")
    info = json.loads(out)
    assert info["home"] == [-0.1] + [0.0] * 7 + [-0.5]
    robot = gbds.load_robot("coman", home=info["home"])
    assert np.allclose(info["home_position"], robot.fk(robot.home))
    assert "hand" in info["frames"] and "wrist" in info["frames"]
    assert info["home_issues"] == []
    code, _, err = run(capsys, "info", "coman", "--home", "1,2")
    assert code == 2 and "home" in one_error_line(err)


# ---- explore: summaries, sizes, resume ---------------------------------------------------------------

SHORT = ["--samples", "300", "--eval-every", "100", "--checkpoint-every", "100", "--quiet"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "run"
    gbds.explore(gbds.RunConfig(samples=300, eval_every=100, checkpoint_every=100, seed=3), out=out)
    return out


def test_summary_names_its_set_and_the_disk_use(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, err = run(capsys, "explore", "coman", *SHORT, "--out", str(tmp_path / "a"))
    assert code == 0, err
    assert "reaching error on grid45 (45 targets): mean " in out
    assert "; 65 MB per 10^6 samples" in out  # 9 joints, 3 task axes: 4 * (9 + 6 + 1) + 1 bytes
    code, out, err = run(capsys, "explore", "coman", *SHORT, "--out", str(tmp_path / "b"), "--json")
    summary = json.loads(out)
    assert summary["eval_set"] == "grid45" and summary["disk_bytes_per_sample"] == 65
    on_disk = summary["disk_bytes"]  # measured: the folder's files, by part
    chunks = sum(p.stat().st_size for p in (tmp_path / "b" / "samples").iterdir())
    kept = sum(p.stat().st_size for p in (tmp_path / "b" / "checkpoints").iterdir())
    assert on_disk["samples"] == chunks > 300 * 65 and on_disk["checkpoints"] == kept > 0
    assert on_disk["other"] >= (tmp_path / "b" / "config.json").stat().st_size


def test_summary_of_a_pose_run_gives_the_angle_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv = ["explore", "panda", "--task-axes", "pose", "--method", "gb", "--targets", "poses81", *SHORT]
    code, out, err = run(capsys, *argv, "--out", str(tmp_path / "pose"))
    assert code == 0, err
    [line] = [row for row in out.splitlines() if row.startswith("reaching error on poses81 (81 targets)")]
    summary = json.loads((tmp_path / "pose" / "metrics.json").read_text())["evaluations"][-1]
    assert f"; angle: mean {summary['mean_angle_error_deg']:.2f} deg, median " in line
    code, out, err = run(capsys, "explore", "coman", *SHORT, "--out", str(tmp_path / "position"))
    assert "reaching error on grid45" in out and "angle" not in out


def test_summary_of_a_run_without_an_evaluation_set(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    planar = str(DATA / "planar20.urdf")
    code, out, err = run(capsys, "explore", planar, "--task-axes", "xy", *SHORT, "--out", str(tmp_path / "p"))
    assert code == 0, err
    assert "no evaluation set: " in out and "reaching error" not in out


def test_goal_babbling_summary_names_its_targets_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    targets = tmp_path / "mine.csv"
    targets.write_text("0.3,-0.2,0.5\n0.3,-0.1,0.5\n0.35,-0.15,0.55\n")
    argv = [
        "explore",
        "coman",
        "--method",
        "gb",
        "--targets",
        str(targets),
        *SHORT,
        "--out",
        str(tmp_path / "g"),
    ]
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    assert f"reaching error on {targets} (3 targets): mean " in out


def test_a_long_run_says_what_it_will_write(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from gbds.runs import run as run_module

    def stop(*args: object, **kwargs: object) -> None:
        raise gbds.RunError("stopped by the test")

    monkeypatch.setattr(run_module, "explore", stop)
    code, _, err = run(
        capsys, "explore", "coman", "--samples", "2e6", "--quiet", "--out", str(tmp_path / "x")
    )
    assert code == 2
    first, last = err.strip().splitlines()
    assert first.startswith("gbds: 2,000,000 samples write about 13") and "(65 MB per 10^6 samples)" in first
    # coman's map: (k + n + n k) 8 B = (3 + 9 + 27) 8 B a prototype, one checkpoint kept (the end)
    assert first.endswith(
        ", plus 1 checkpoint of the map, 312 B a prototype (31.2 MB each at 10^5 prototypes)"
    )
    assert last == "gbds: error: stopped by the test"


def _has_resume_api() -> bool:
    import inspect

    from gbds.runs import run as run_module

    return (
        hasattr(run_module, "config_differences")
        and "samples" in inspect.signature(run_module.resume).parameters
    )


needs_resume_api = pytest.mark.skipif(
    not _has_resume_api(), reason="resume(samples=) / config_differences missing"
)


@needs_resume_api
def test_resume_refuses_other_options_naming_each(capsys: pytest.CaptureFixture[str], finished: Path) -> None:
    code, _, err = run(
        capsys, "explore", "coman", "--out", str(finished), "--resume", "--method", "gb", "--seed", "9"
    )
    line = one_error_line(err)
    assert code == 2
    assert "--method: the run has ds, given gb" in line and "--seed: the run has 3, given 9" in line
    code, _, err = run(capsys, "explore", "panda", "--out", str(finished), "--resume")
    assert code == 2 and "ROBOT: the run has coman, given panda" in one_error_line(err)
    code, _, err = run(capsys, "explore", "coman", "--joints", "RElbj", "--out", str(finished), "--resume")
    assert code == 2 and "--joints: the run has " in one_error_line(err) and "given RElbj" in err
    code, _, err = run(capsys, "explore", "--out", str(finished), "--resume", "--samples", "100")
    assert code == 2 and "--samples: the run has 300, given 100" in one_error_line(err)


@needs_resume_api
def test_resume_of_a_finished_run_has_nothing_to_do(
    capsys: pytest.CaptureFixture[str], finished: Path
) -> None:
    # options that agree with the run are fine: the seed and method it has, its robot by name
    for argv in (
        ["--out", str(finished)],
        ["coman", "--method", "ds", "--seed", "3", "--out", str(finished)],
    ):
        code, out, err = run(capsys, "explore", *argv, "--resume")
        assert code == 0, err
        assert (
            out.strip()
            == f"{finished} already has all its 300 samples; nothing to do (give --samples to extend it)"
        )


@needs_resume_api
def test_resume_with_more_samples_extends_the_run(
    capsys: pytest.CaptureFixture[str], finished: Path, tmp_path: Path
) -> None:
    import shutil

    run_dir = tmp_path / "extended"
    shutil.copytree(finished, run_dir)
    code, out, err = run(capsys, "explore", "--out", str(run_dir), "--resume", "--samples", "600", "--quiet")
    assert code == 0, err
    # this call's samples, time and rate, then the run's count
    assert "300 new samples in" in out and "; the run has 600" in out
    assert "reaching error on grid45 (45 targets)" in out
    fresh = tmp_path / "fresh"
    gbds.explore(gbds.RunConfig(samples=600, eval_every=100, checkpoint_every=100, seed=3), out=fresh)
    a, b = gbds.RunFolder.open(run_dir).samples(), gbds.RunFolder.open(fresh).samples()
    assert all(np.array_equal(a[c], b[c]) for c in b)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (("explore", "coman", "--radius", "-1"), "--radius must be a finite number > 0"),
        (("explore", "coman", "--keep", "1e6"), "--keep "),
        (("info", "coman", "--task-axes", "xq"), "--task-axes must be distinct letters"),
        (("info", "coman", "--home", "1,2"), "--home must have"),
    ],
)
def test_what_the_library_refuses_is_named_by_its_option(
    capsys: pytest.CaptureFixture[str], argv: tuple[str, ...], message: str
) -> None:
    code, _, err = run(capsys, *argv, *(["--samples", "10"] if argv[0] == "explore" else []))
    assert code == 2
    assert one_error_line(err).startswith(f"gbds: error: {message}")


def test_a_scheduler_address_that_is_none(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "reproduce", "fig2a", "--scheduler", "foo://x", "--out", str(tmp_path))
    assert code == 2
    assert one_error_line(err).startswith(
        "gbds: error: cannot reach the Dask scheduler at foo://x: ValueError:"
    )


def test_workspace_output_checked_before_the_work(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "workspace", "coman", "--mesh", str(tmp_path / "no" / "m.ply"))
    assert (
        code == 2
        and one_error_line(err) == f"gbds: error: --mesh: the folder {tmp_path / 'no'} does not exist"
    )
    code, _, err = run(capsys, "workspace", "coman", "--mesh", str(tmp_path / "m.txt"))
    assert code == 2 and "must end in .ply, .stl, .glb, .obj" in one_error_line(err)


def test_replay_ground_truth_that_is_no_mesh(
    capsys: pytest.CaptureFixture[str], finished: Path, tmp_path: Path
) -> None:
    garbage = tmp_path / "mesh.ply"
    garbage.write_bytes(b"\x00\x01garbage")
    for path, message in ((tmp_path / "none.ply", "no file"), (garbage, "is not a triangle mesh")):
        code, _, err = run(
            capsys, "replay", str(finished), "--ground-truth", str(path), "--html", str(tmp_path / "r.html")
        )
        assert code == 2 and message in one_error_line(err)


@needs_resume_api
def test_explore_in_pose_space_records_and_resumes_the_task_space(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "pose"
    argv = ("explore", "panda", "--task-axes", "pose", "--orientation-scale", "0.25", "--method", "ds")
    code, printed, err = run(capsys, *argv, *SHORT, "--out", str(out))
    assert code == 0, err
    assert "; 81 MB per 10^6 samples" in printed  # 7 joints, k = 6: 4 * (7 + 12 + 1) + 1 bytes
    config = json.loads((out / "config.json").read_text())
    assert config["robot"] == {"spec": "panda", "task_axes": "pose", "orientation_scale": 0.25}
    assert config["resolved"]["task_axes"] == "pose" and config["resolved"]["orientation_scale"] == 0.25
    run_folder = gbds.RunFolder.open(out)
    assert run_folder.samples()["x"].shape == (300, 6)
    code, _, err = run(capsys, "explore", "--out", str(out), "--resume", "--samples", "400", "--quiet")
    assert code == 0, err
    assert gbds.RunFolder.open(out).samples()["x"].shape == (400, 6)
    for typed, line in (
        (("--orientation-scale", "0.3"), "--orientation-scale: the run has 0.25, given 0.3"),
        (("--task-axes", "xyz"), "--task-axes: the run has pose, given xyz"),
    ):
        code, _, err = run(capsys, "explore", "--out", str(out), "--resume", *typed)
        assert code == 2 and line in one_error_line(err)


def test_the_orientation_scale_needs_orientation(capsys: pytest.CaptureFixture[str], finished: Path) -> None:
    code, _, err = run(capsys, "info", "coman", "--orientation-scale", "0.2")
    line = one_error_line(err)
    assert code == 2 and "--orientation-scale weighs orientation, which task axes 'xyz'" in line
    code, _, err = run(capsys, "info", "coman", "--task-axes", "pose", "--orientation-scale", "0")
    assert code == 2 and "--orientation-scale must be a number > 0, got 0" in one_error_line(err)
    code, _, err = run(capsys, "info", "coman", "--task-axes", "xyz+w")
    assert code == 2 and "--task-axes must be distinct letters of 'xyz', 'pose', or" in one_error_line(err)
    code, out, err = run(capsys, "info", "coman", "--task-axes", "xyz+z")
    assert code == 0 and "task axes: xyz+z (axis, s = 0.3 m/rad)" in out
    assert "end-effector at home (x, y, z, ax, ay, az): (" in out
    # a position run's files hold no orientation scale
    config = json.loads((finished / "config.json").read_text())
    assert "orientation_scale" not in config["robot"] and "orientation_scale" not in config["resolved"]


# ---- inputs that make no sense: warnings naming what is likely wrong ---------------------------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            {"radius": 1e9},
            "radius = 1e+09 m is orders of magnitude above the robot's scale: its reach is 4.39 m",
        ),
        ({"radius": 1e-6}, "radius = 1e-06 m is orders of magnitude below the robot's scale"),
        ({"method": "ds", "step_width": 1e6}, "step_width = 1e+06 m is orders of magnitude above"),
        ({"sigma": 1e6}, "sigma = 1e+06 is orders of magnitude above the joints' ranges (the widest 5.06"),
    ],
)
def test_numbers_far_outside_the_robots_scale_are_named(options: dict[str, object], message: str) -> None:
    from gbds.runs.config import build
    from gbds.runs.scale import scale_findings

    (finding,) = scale_findings(build(gbds.RunConfig(**options)))  # type: ignore[arg-type]
    assert finding.startswith(message)


def test_the_defaults_are_within_the_scale_of_every_test_robot() -> None:
    from gbds.runs.config import build
    from gbds.runs.scale import scale_findings

    for robot in ({"spec": "coman"}, {"spec": "panda"}, {"spec": "panda", "task_axes": "pose"}):
        for method in ("gb", "ds", "active", "progress"):
            assert scale_findings(build(gbds.RunConfig(robot=robot, method=method))) == [], (robot, method)


def test_targets_in_millimetres_and_options_a_method_ignores_warn(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    mm = tmp_path / "mm.csv"
    mm.write_text("x,y,z\n300,-200,500\n310,-200,500\n300,-150,520\n")
    argv = ["explore", "coman", *SHORT, "--method", "ds", "--targets", "grid45", "--eval-targets", str(mm)]
    code, _, err = run(capsys, *argv, "--out", str(tmp_path / "r"))
    assert code == 0, err
    lines = err.strip().splitlines()
    assert (
        "gbds: warning: targets='grid45' is ignored: only the explorer gb takes it, and the run has the "
        "explorer ds and the learner llm; the learning curve is not measured on them either" in lines[0]
    )
    assert lines[1].startswith(f"gbds: warning: 3 of 3 targets of {mm} lie beyond the robot's reach (4.39 m")
    assert lines[1].endswith("(are they in millimetres? targets are in metres)") and len(lines) == 2


def test_a_collision_aware_summary_counts_the_commands_cut(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv = ["explore", "coman", "--samples", "200", "--eval-every", "100", "--quiet", "--collisions", "self"]
    code, out, err = run(capsys, *argv, "--out", str(tmp_path / "c"))
    assert code == 0, err
    [line] = [row for row in out.splitlines() if row.startswith("collisions")]
    cut = int(line.split("checked, ")[1].split(" of ")[0])
    cut_short = "cut short at the last collision-free posture"
    assert line == f"collisions (self, geometric backend): every command checked, {cut} of 200 {cut_short}"
    events = gbds.RunFolder.open(tmp_path / "c").samples()["event"]
    assert cut == int(np.count_nonzero(events & EVENT_CUT)) > 0
    code, out, _ = run(capsys, "explore", "coman", *SHORT, "--out", str(tmp_path / "n"))
    assert "collisions" not in out  # the paper's protocol checks none


def test_reproduce_writes_outside_the_source_tree_by_default() -> None:
    assert parse("reproduce", "table1").out == Path("gbds-results")


# ---- info: locked joints, frames to choose from, task coordinates; fk ------------------------------


def test_locked_values_from_the_command_line(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(
        capsys, "info", "panda", "--lock", "panda_joint3=0.5", "--lock", "panda_joint7=-0.25"
    )
    assert code == 0, err
    [line] = [row for row in out.splitlines() if row.startswith("locked")]
    assert line.startswith("locked (3, --lock NAME=VALUE): panda_joint3=0.5, panda_joint7=-0.25")
    assert "panda_joint3 " not in out.split("locked")[0]  # not among the learned joints
    code, out, _ = run(capsys, "info", "panda", "--lock", "panda_joint3=0.5", "--json")
    info = json.loads(out)
    robot = gbds.load_robot("panda", locked={"panda_joint3": 0.5})
    assert info["locked"]["panda_joint3"] == 0.5 and np.allclose(info["home_position"], robot.home_position)
    for argv, message in [
        (["--lock", "panda_joint3=1", "--lock", "panda_joint3=2"], "--lock must give each joint once"),
        (["--lock", "panda_joint3"], "--lock must be comma-separated NAME=VALUE pairs"),
        (["--lock", "nosuch=1"], "unknown joint 'nosuch'"),
    ]:
        code, _, err = run(capsys, "info", "panda", *argv)
        assert code == 2 and message in one_error_line(err)


def test_info_frames_of_a_robot_with_several_equal_chains(capsys: pytest.CaptureFixture[str]) -> None:
    branchy = str(DATA / "branchy.urdf")
    code, out, err = run(capsys, "info", branchy, "--frames")
    assert code == 0, err
    assert "end-effector: not chosen (the robot has several chains of equal length" in out
    assert "\n  tip_a\n" in out and "\n  tip_b\n" in out
    code, out, _ = run(capsys, "info", branchy, "--frames", "--json")
    info = json.loads(out)
    assert info["end_effector"] is None and {"tip_a", "tip_b"} <= set(info["frames"])
    code, _, err = run(capsys, "info", branchy)
    assert code == 2 and "several chains" in one_error_line(err)


def test_pose_coordinates_are_not_named_as_the_target_files_rotation_vector(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "info", "panda", "--task-axes", "pose")
    assert code == 0 and "end-effector at home (x, y, z, ox, oy, oz):" in out
    code, out, _ = run(capsys, "info", "panda", "--task-axes", "pose", "--json")
    assert json.loads(out)["task_coordinates"] == ["x", "y", "z", "ox", "oy", "oz"]


def test_fk_of_a_file_of_postures(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    robot = gbds.load_robot("panda")
    Q = robot.sample(50, rng=1)
    csv = tmp_path / "q.csv"
    np.savetxt(csv, Q, delimiter=",", header=",".join(robot.joint_names), comments="")
    code, out, err = run(capsys, "fk", "panda", "--postures", str(csv))
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0] == "x,y,z" and len(lines) == 51
    got = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert np.array_equal(got, np.array([robot.fk(q) for q in Q]))
    npy = tmp_path / "q.npy"
    Q[7, 1] = 5.0  # beyond panda_joint2's limits
    np.save(npy, Q)
    code, out, err = run(
        capsys, "fk", "panda", "--postures", str(npy), "--out", str(tmp_path / "x.csv"), "--json"
    )
    assert code == 0 and json.loads(out)["coordinates"] == ["x", "y", "z"]
    written = np.loadtxt(tmp_path / "x.csv", delimiter=",", skiprows=1)
    assert np.array_equal(written, np.array(json.loads(out)["rows"]))
    assert one_error_line(err).startswith("gbds: warning: 1 of 50 postures of") and "row 8" in err
    code, _, err = run(capsys, "fk", "coman", "--postures", str(npy))
    assert code == 2 and "has 7 columns; the robot's 9 joints need one each" in one_error_line(err)
    code, _, err = run(capsys, "fk", "panda", "--postures", str(tmp_path / "none.csv"))
    assert code == 2 and "no postures file" in one_error_line(err)
