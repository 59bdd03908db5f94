"""``gbds export`` and ``gbds ik``, in-process on a small real run."""

from __future__ import annotations

import dataclasses
import errno
import json
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from gbds import _io
from gbds.cli import ik as cli_ik
from gbds.cli.ik import DEFAULT_REFINE, DEFAULT_TOL
from gbds.cli.main import main
from gbds.ik.solver import LearnedIK
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.model import Robot
from gbds.runs.config import RunConfig
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore
from tests.pose_ik import near_home, pose_ik

FAR = "5,5,5"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli-ik") / "run"
    explore(RunConfig(samples=3000, eval_every=1000, checkpoint_every=1000, keep=[2000]), out=out)
    return out


@pytest.fixture(scope="module")
def model_file(run_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli-ik-model") / "model.npz"
    assert main(["export", str(run_dir), str(path)]) == 0
    return path


@pytest.fixture(scope="module")
def targets_file(run_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    with RunFolder.open(run_dir) as run:
        x = run.samples()["x"][::500]  # positions the run visited: in its explored region
    X = np.vstack([x, [[5.0, 5.0, 5.0]]])
    path = tmp_path_factory.mktemp("cli-ik-targets") / "targets.csv"
    np.savetxt(path, X, delimiter=",", header="x,y,z", comments="")
    return path


def test_export_prints_what_it_wrote(
    run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.npz"
    assert main(["export", str(run_dir), str(path), "--at", "2000"]) == 0
    ik = LearnedIK.from_file(path)
    out = capsys.readouterr().out.strip()
    assert (
        out == f"wrote {path} ({ik.learner.n_prototypes} prototypes, {len(ik.region.keys)} explored voxels)"
    )
    at2000 = LearnedIK.from_run(run_dir, at=2000)
    assert ik.learner.n_prototypes == at2000.learner.n_prototypes
    assert np.array_equal(ik.region.keys, at2000.region.keys)


@pytest.mark.parametrize("refine", ["none", "feedback", "jacobian"])
def test_ik_from_the_file_gives_the_rows_of_the_run(
    run_dir: Path, model_file: Path, targets_file: Path, refine: str, capsys: pytest.CaptureFixture[str]
) -> None:
    outputs = []
    for source in (run_dir, model_file):
        assert main(["ik", str(source), "--targets", str(targets_file), "--refine", refine]) == 0
        outputs.append(capsys.readouterr().out)
    assert outputs[0] == outputs[1]
    lines = outputs[0].strip().splitlines()
    assert len(lines) == 1 + 7 + 1  # header, one row per target, summary
    assert lines[-1].startswith("7 targets: ")
    assert lines[-1].endswith("1 outside the explored region")


def test_ik_json_holds_rows_and_summary(
    model_file: Path, targets_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["ik", str(model_file), "--targets", str(targets_file), "--refine", "jacobian", "--json"]
    assert main(argv) == 0
    got = json.loads(capsys.readouterr().out)
    ik = LearnedIK.from_file(model_file)
    X = np.loadtxt(targets_file, delimiter=",", skiprows=1)
    s = ik.solve(X, refine="jacobian")
    assert got["joint_names"] == list(ik.robot.joint_names)
    assert [r["target"] for r in got["rows"]] == X.tolist()
    assert [r["q"] for r in got["rows"]] == s.q.tolist()
    assert [r["reached"] for r in got["rows"]] == s.reached.tolist()
    assert [r["explored"] for r in got["rows"]] == [True] * 6 + [False]
    assert got["summary"] == {
        "targets": 7,
        "reached": int(s.reached.sum()),
        "tol_m": DEFAULT_TOL,
        "median_error_m": float(np.median(s.error)),
        "outside": 1,
    }
    assert got["summary"]["reached"] >= 5  # jacobian refinement reaches reachable targets


def test_ik_out_writes_the_postures(
    run_dir: Path, targets_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "q.csv"
    argv = ["ik", str(run_dir), "--targets", str(targets_file), "--refine", "feedback", "--tol", "1e-3"]
    assert main([*argv, "--max-steps", "5", "--out", str(out)]) == 0
    capsys.readouterr()
    ik = LearnedIK.from_run(run_dir)
    s = ik.solve(np.loadtxt(targets_file, delimiter=",", skiprows=1), "feedback", tol=1e-3, max_steps=5)
    header = out.read_text().splitlines()[0].split(",")
    assert header == [*ik.robot.joint_names, "reached", "error_m", "explored"]
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    n = ik.robot.n_joints
    assert np.array_equal(table[:, :n], s.q)  # repr: the floats round-trip exactly
    assert np.array_equal(table[:, n], s.reached)
    assert np.array_equal(table[:, n + 1], s.error)
    assert np.array_equal(table[:, n + 2], s.explored)
    assert not list(tmp_path.glob("*.tmp"))


def test_one_target_and_the_defaults(model_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ik = LearnedIK.from_file(model_file)
    x = ik.robot.home_position
    assert main(["ik", str(model_file), "--target", ",".join(map(repr, x.tolist())), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    s = ik.solve(x, refine=DEFAULT_REFINE, tol=DEFAULT_TOL)
    assert got["refine"] == DEFAULT_REFINE
    assert got["rows"][0]["q"] == s.q.tolist()
    assert got["rows"][0]["steps"] == s.steps


def test_a_far_target_gives_one_warning(model_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ik", str(model_file), "--target", FAR]) == 0
    captured = capsys.readouterr()
    assert captured.err == (
        "gbds: warning: 1 target lies outside the region the run explored; its answer is extrapolated\n"
    )
    assert captured.out.strip().splitlines()[-1].endswith("; 1 outside the explored region")
    assert " no " in captured.out.splitlines()[1]  # neither reached nor explored


def test_several_far_targets_are_counted(
    model_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "far.npy"
    np.save(path, np.array([[5.0, 5, 5], [-5, 5, 5], [5, -5, 5]]))
    assert main(["ik", str(model_file), "--targets", str(path)]) == 0
    err = capsys.readouterr().err
    assert err == (
        "gbds: warning: 3 targets lie outside the region the run explored; their answers are extrapolated\n"
    )


def test_negative_target_values_parse(model_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ik", str(model_file), "--target", "-5,-5,-5"]) == 0
    assert "(-5.0000, -5.0000, -5.0000)" in capsys.readouterr().out


def test_ik_path_writes_the_paths_postures(
    run_dir: Path, targets_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "q.csv"
    argv = ["ik", str(run_dir), "--targets", str(targets_file), "--refine", "jacobian", "--path"]
    assert main([*argv, "--out", str(out)]) == 0
    capsys.readouterr()
    s = LearnedIK.from_run(run_dir).solve_path(np.loadtxt(targets_file, delimiter=",", skiprows=1))
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert np.array_equal(table[:, : s.q.shape[1]], s.q)
    assert main([*argv[:-2], "--refine", "none", "--path"]) == 2


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--target", "1,2"], "--target must have 3 values (x,y,z) [m], got 2"),
        (["--target", "1,a,2"], "--target must be comma-separated finite numbers, got 1,a,2"),
        (["--target", "1,nan,2"], "--target must be comma-separated finite numbers"),
        ([], "give either --target x,y,z or --targets FILE (one is needed)"),
        (["--target", "1,2,3", "--targets", "t.csv"], "(not both)"),
        (["--target", "1,2,3", "--target", "1,2,3"], "--target"),
        (["--targets", "missing.csv"], "targets file not found: missing.csv"),
        (["--target", "1,2,3", "--tol", "0"], "--tol must be a number > 0, got 0"),
        (["--target", "1,2,3", "--refine", "newton"], "--refine"),
        (["--target", "1,2,3", "--max-steps", "-1"], "--max-steps must be a whole number >= 0"),
        (["--target", "1,2,3", "--path"], "--path solves the targets in order with --refine jacobian"),
    ],
)
def test_bad_options_are_one_error_line(
    model_file: Path, extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["ik", str(model_file), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("gbds: error: ")
    assert message in err[-1]
    assert not [line for line in err[:-1] if not line.startswith("usage:")]


def test_bad_sources_are_one_error_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nothing"
    assert main(["ik", str(missing), "--target", "1,2,3"]) == 2
    assert capsys.readouterr().err == f"gbds: error: no run folder or model file at {missing}\n"
    not_a_model = tmp_path / "notes.npz"
    not_a_model.write_text("hello")
    assert main(["ik", str(not_a_model), "--target", "1,2,3"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"gbds: error: {not_a_model} is not a gbds model file")
    assert err.count("\n") == 1
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["ik", str(empty), "--target", "1,2,3"]) == 2
    assert capsys.readouterr().err == f"gbds: error: {empty} is not a run folder: config.json is missing\n"


def test_a_tampered_model_file_is_refused(
    model_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    entries = dict(np.load(model_file, allow_pickle=False))
    entries["region.cell"] = np.float64(0.2)
    tampered = tmp_path / "tampered.npz"
    np.savez(tampered, **entries)  # type: ignore[arg-type]
    assert main(["ik", str(tampered), "--target", "1,2,3"]) == 2
    assert capsys.readouterr().err == (
        f"gbds: error: {tampered} has been changed since it was written (its SHA-256 differs)\n"
    )


def test_export_errors(run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", str(tmp_path / "none"), str(tmp_path / "m.npz")]) == 2
    assert capsys.readouterr().err == f"gbds: error: no run folder at {tmp_path / 'none'}\n"
    assert main(["export", str(run_dir), str(tmp_path / "m.npz"), "--at", "1500"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gbds: error: ") and "1500" in err and err.count("\n") == 1
    assert not (tmp_path / "m.npz").exists()


def test_out_into_a_missing_folder(
    model_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "no" / "q.csv"
    assert main(["ik", str(model_file), "--target", "1,2,3", "--out", str(out)]) == 2
    assert capsys.readouterr().err.endswith(
        f"gbds: error: --out: cannot write {out}: its folder {out.parent} does not exist\n"
    )


@pytest.fixture
def read_only(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A folder this user cannot write (for root, who writes anyway, the refusal the kernel gives others)."""
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    if os.access(folder, os.W_OK):
        create = _io._create_exclusive

        def refused(tmp: Path) -> int:
            if tmp.parent == folder:
                raise PermissionError(errno.EACCES, "Permission denied")
            return create(tmp)

        monkeypatch.setattr(_io, "_create_exclusive", refused)
    yield folder
    folder.chmod(0o755)


def test_export_and_ik_write_errors_are_one_line(
    run_dir: Path, model_file: Path, tmp_path: Path, read_only: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing, folder = tmp_path / "no" / "m.npz", tmp_path / "a-folder"
    folder.mkdir()
    for out, why in (
        (missing, f"its folder {missing.parent} does not exist"),
        (folder, "it is a folder"),
        (read_only / "m.npz", f"{read_only} is not writable"),
    ):
        assert main(["export", str(run_dir), str(out)]) == 2
        assert capsys.readouterr().err == f"gbds: error: cannot write {out}: {why}\n"
    out = read_only / "q.csv"
    assert main(["ik", str(model_file), "--target", "1,2,3", "--out", str(out)]) == 2
    assert capsys.readouterr().err.endswith(
        f"gbds: error: --out: cannot write {out}: {read_only} is not writable\n"
    )
    assert folder.is_dir() and not list(read_only.iterdir()) and not list(tmp_path.rglob("*.tmp"))


def test_ik_in_batches_gives_the_answers_of_one_solve(
    model_file: Path,
    targets_file: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    ik = LearnedIK.from_file(model_file)
    X = np.loadtxt(targets_file, delimiter=",", skiprows=1)
    whole = ik.solve(X, refine="jacobian")
    monkeypatch.setattr(cli_ik, "BATCH", 2)  # 7 targets: batches of 2, 2, 2, 1
    parts = cli_ik.solve_in_batches(ik, X, refine="jacobian")
    for field in dataclasses.fields(whole):
        a, b = getattr(whole, field.name), getattr(parts, field.name)
        assert (a is None and b is None) or np.array_equal(a, b), field.name
    outputs = {}
    for batch in (2, 10_000):
        monkeypatch.setattr(cli_ik, "BATCH", batch)
        for flag in ("--json", "--out"):
            out = tmp_path / f"{batch}.csv"
            argv = ["ik", str(model_file), "--targets", str(targets_file), "--refine", "jacobian"]
            argv += ["--json"] if flag == "--json" else ["--out", str(out)]
            assert main(argv) == 0
            printed = capsys.readouterr()
            assert "outside the region the run explored" in printed.err
            outputs[batch, flag] = printed.out.replace(str(out), "OUT")
            if flag == "--out":
                outputs[batch, "csv"] = out.read_text()
    for key in ("--json", "--out", "csv"):
        assert outputs[2, key] == outputs[10_000, key], key
    rows = json.loads(outputs[2, "--json"])["rows"]
    assert len(rows) == len(X) and [r["q"] for r in rows] == whole.q.tolist()


# -- a task space with orientation --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pose_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli-ik-pose") / "pose.npz"
    pose_ik(samples=300).save(path)
    return path


def _pose_rows(robot: Robot, count: int) -> np.ndarray:
    """Pose targets as files and --target give them: x, y, z [m], the world rotation vector [rad]."""
    placements = [robot.placement(q) for q in near_home(robot, count, 6)]
    return np.array([[*M.translation, *pin.log3(M.rotation)] for M in placements])


def test_a_pose_target_prints_both_errors(pose_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    robot = LearnedIK.from_file(pose_file).robot
    (row,) = _pose_rows(robot, 1)
    target = ",".join(map(repr, row.tolist()))
    assert main(["ik", str(pose_file), "--target", target, "--refine", "jacobian", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["coordinates"] == ["x", "y", "z", "ox", "oy", "oz"]
    (answer,) = got["rows"]
    assert answer["reached"] and answer["error_m"] <= DEFAULT_TOL and answer["angle_error_deg"] <= 0.1
    reached = robot.placement(np.array(answer["q"]))
    assert np.linalg.norm(pin.log3(reached.rotation @ pin.exp3(row[3:]).T)) <= np.radians(0.1)
    summary = got["summary"]
    assert summary["angle_tol_deg"] == pytest.approx(0.1) and summary["reached"] == 1
    assert summary["max_angle_error_deg"] == answer["angle_error_deg"]
    assert main(["ik", str(pose_file), "--target", target, "--refine", "jacobian"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "angle [deg]" in out[0]
    assert out[-1].startswith("1 targets: 1 reached within 0.1 mm and 0.1 deg, median error ")


def test_a_pose_file_and_the_csv_out(
    pose_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    robot = LearnedIK.from_file(pose_file).robot
    targets = tmp_path / "poses.csv"
    np.savetxt(targets, _pose_rows(robot, 5), delimiter=",", header="x,y,z,rx,ry,rz", comments="")
    out = tmp_path / "q.csv"
    args = ["ik", str(pose_file), "--targets", str(targets), "--refine", "feedback", "--out", str(out)]
    assert main([*args, "--angle-tol", "0.5"]) == 0
    assert "reached within 0.1 mm and 0.5 deg" in capsys.readouterr().out
    lines = out.read_text().splitlines()
    assert lines[0] == ",".join([*robot.joint_names, "reached", "error_m", "angle_error_deg", "explored"])
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    reached, error, angle = table[:, -4] == 1, table[:, -3], table[:, -2]
    assert len(table) == 5 and reached.any()
    assert (error[reached] <= DEFAULT_TOL).all() and (angle[reached] <= 0.5).all()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--target", "0.3,0,0.5"], "--target must have 6 values (x,y,z,rx,ry,rz) [m], then [rad], got 3"),
        ([], "give either --target x,y,z,rx,ry,rz or --targets FILE (one is needed)"),
        (
            ["--target", "0.3,0,0.5,0,0,4"],
            "--target: row 1's rotation vector (rx, ry, rz) has the angle 4 rad",
        ),
        (["--target", "0.3,0,0.5,0,0,0", "--angle-tol", "0"], "--angle-tol must be a number > 0"),
    ],
)
def test_bad_pose_options_are_one_error_line(
    pose_file: Path, extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["ik", str(pose_file), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("gbds: error: ") and message in err[-1]


def test_export_of_a_collision_aware_run_keeps_its_checks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """COMAN explored with ``--collisions self``: the exported file's answers are the run's, free of
    self-collisions under a checker of the test's own, and ``gbds ik`` prints the same rows for both."""
    run, path = tmp_path / "run", tmp_path / "model.npz"
    argv = ["explore", "coman", "--samples", "300", "--eval-every", "300", "--quiet", "--collisions", "self"]
    assert main([*argv, "--out", str(run)]) == 0
    assert main(["export", str(run), str(path)]) == 0
    from_run, from_file = LearnedIK.from_run(run), LearnedIK.from_file(path)
    assert from_run.checker is not None and from_file.checker is not None
    assert from_file.checker.mode == "self" and from_file.checker.key() == from_run.checker.key()
    with RunFolder.open(run) as folder:
        X = folder.samples()["x"][::10] + 0.05  # near the visited positions, some beyond them
    own = CoalBackend(from_file.robot)
    for refine in ("none", "jacobian"):
        a, b = from_run.solve(X, refine=refine), from_file.solve(X, refine=refine)
        assert np.array_equal(a.q, b.q) and np.array_equal(a.collision_free, b.collision_free)
        assert b.collision_free.all() and not own.in_collision_batch(b.q).any()
    targets = tmp_path / "targets.csv"
    np.savetxt(targets, X[:5], delimiter=",", header="x,y,z", comments="")
    capsys.readouterr()
    outputs = []
    for source in (run, path):
        assert main(["ik", str(source), "--targets", str(targets), "--refine", "jacobian"]) == 0
        outputs.append(capsys.readouterr().out)
    assert outputs[0] == outputs[1]
