"""Model files: a learned inverse written and read back answers bit for bit as before, with a robot rebuilt
from the file alone; anything that is not an unchanged model file of this format (or is for another
robot) is refused in one line naming the file, and nothing is ever unpickled."""

from __future__ import annotations

import io
import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import gbds
from gbds.exceptions import GbdsWarning, InvalidInput, ModelFileError
from gbds.ik import model_file
from gbds.ik.model_file import MODEL_FORMAT, MODEL_FORMAT_VERSION, ModelParts, read_parts, write_model
from gbds.ik.region import ExploredRegion
from gbds.ik.solver import LearnedIK
from gbds.learning.local_linear_map import LocalLinearMap
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from tests.conftest import DATA
from tests.deflate_bomb import deflate_bomb
from tests.pose_ik import near_home, pose_ik


@pytest.fixture(scope="module")
def run_ik(tmp_path_factory: pytest.TempPathFactory) -> LearnedIK:
    """The learned inverse of a small real run (COMAN, 2000 samples)."""
    out = tmp_path_factory.mktemp("ik") / "run"
    gbds.explore(gbds.RunConfig(samples=2000, eval_every=1000, checkpoint_every=1000), out=out)
    return LearnedIK.from_run(out)


@pytest.fixture
def saved(run_ik: LearnedIK, tmp_path: Path) -> Path:
    return write_model(tmp_path / "coman.npz", run_ik)


def _as_ik(parts: ModelParts) -> LearnedIK:
    return LearnedIK(parts.robot, parts.learner, parts.region, source=parts.source)


def _entries(path: Path) -> dict[str, Any]:
    with np.load(path, allow_pickle=False) as archive:
        return {name: archive[name] for name in archive.files}


def _rewrite(path: Path, entries: dict[str, Any], reseal: bool = False) -> Path:
    """The entries written back as an .npz (with a recomputed SHA-256 when ``reseal``)."""
    if reseal:
        entries = {k: v for k, v in entries.items() if k != "sha256"}
        entries["sha256"] = np.array(model_file._digest(entries))
    buf = io.BytesIO()
    np.savez(buf, **entries)
    path.write_bytes(buf.getvalue())
    return path


def _robot_equal(a: Robot, b: Robot) -> None:
    Q = a.sample(1000, rng=1)
    assert np.array_equal(a.fk_batch(Q), b.fk_batch(Q))
    assert a.joint_names == b.joint_names and a.end_effector == b.end_effector and a.name == b.name
    assert np.array_equal(a.lower, b.lower) and np.array_equal(a.upper, b.upper)
    assert np.array_equal(a.home, b.home) and np.array_equal(a.home_position, b.home_position)
    assert np.array_equal(a.reference_configuration, b.reference_configuration)
    assert a.description.urdf == b.description.urdf and a.urdf == b.urdf and a.task_axes == b.task_axes


def test_the_round_trip_keeps_learner_robot_and_region(run_ik: LearnedIK, saved: Path) -> None:
    parts = read_parts(saved)
    before, after = run_ik.learner.state(), parts.learner.state()
    assert before.keys() == after.keys()
    for key in before:
        assert before[key].dtype == after[key].dtype and np.array_equal(before[key], after[key]), key
    _robot_equal(run_ik.robot, parts.robot)
    assert np.array_equal(parts.region.keys, run_ik.region.keys) and parts.region.keys.size > 0
    assert parts.region.cell == run_ik.region.cell and parts.region.k == run_ik.region.k
    assert parts.source == saved and parts.robot.description.source is None
    assert not list(saved.parent.glob("*.tmp"))


@pytest.mark.parametrize("refine", ["none", "feedback", "jacobian"])
def test_the_round_trip_solves_bit_for_bit(run_ik: LearnedIK, saved: Path, refine: str) -> None:
    again = _as_ik(read_parts(saved))
    rng = np.random.default_rng(3)
    X = run_ik.robot.fk_batch(run_ik.robot.sample(50, rng=rng)) + rng.normal(0, 0.02, (50, 3))
    X = np.vstack([X, run_ik.robot.home_position + [5.0, 0.0, 0.0]])  # one unreachable target
    a, b = run_ik.solve(X, refine=refine), again.solve(X, refine=refine)
    for field in ("q", "position", "error", "reached", "explored", "steps"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    one_a, one_b = run_ik.solve(X[0], refine=refine), again.solve(X[0], refine=refine)
    assert np.array_equal(one_a.q, one_b.q) and one_a.error == one_b.error


def test_the_file_holds_the_documented_entries(run_ik: LearnedIK, saved: Path) -> None:
    entries = _entries(saved)
    assert str(entries["format"]) == MODEL_FORMAT == "gbds-learned-ik"
    assert int(entries["format_version"]) == 1 and MODEL_FORMAT_VERSION == 2  # 2: with collision checks
    assert str(entries["gbds_version"]) == gbds.__version__
    assert str(entries["robot_urdf"]) == run_ik.robot.description.urdf
    resolved = json.loads(str(entries["robot_resolved"]))
    assert {"spec", "name", "end_effector", "joints", "locked", "home", "planar_base", "task_axes"} <= set(
        resolved
    )
    assert list(entries["joint_names"]) == list(run_ik.robot.joint_names)
    assert np.array_equal(entries["lower"], run_ik.robot.lower)
    assert np.array_equal(entries["region.keys"], run_ik.region.keys)
    assert {f"learner.{k}" for k in run_ik.learner.state()} <= set(entries)
    assert str(entries.pop("sha256")) == model_file._digest(entries)


def _fresh_ik(robot: Robot, seed: int = 0) -> LearnedIK:
    """A map with a few prototypes (no run needed), and the region of some reached positions."""
    learner = LocalLinearMap(robot.home, robot.n_task, radius=0.05)
    Q = robot.sample(200, rng=seed)
    X = robot.fk_batch(Q)
    for x, q in zip(X, Q, strict=True):
        learner.update(x, q, 1.0)
    return LearnedIK(robot, learner, ExploredRegion.from_points(X), source=None)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"spec": "coman"},
        {"spec": DATA / "planar20.urdf", "task_axes": "xy", "planar_base": ((-1.0, 1.0), (-0.5, 0.5))},
        {
            "spec": DATA / "branchy.urdf",
            "joints": ["shoulder"],
            "end_effector": "finger_a",
            "locked": {"wrist": 0.7},
        },
    ],
    ids=["coman-home-locked", "planar-base", "locked-continuous"],
)
def test_a_robot_rebuilds_bit_for_bit(tmp_path: Path, kwargs: dict[str, Any]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GbdsWarning)  # a singular default home, said by load_robot
        robot = load_robot(**kwargs)
    ik = _fresh_ik(robot)
    parts = read_parts(write_model(tmp_path / "m.npz", ik))
    _robot_equal(robot, parts.robot)
    X = robot.fk_batch(robot.sample(20, rng=5))
    assert np.array_equal(ik.solve(X, refine="jacobian").q, _as_ik(parts).solve(X, refine="jacobian").q)


def test_the_files_own_robot_may_be_given(run_ik: LearnedIK, saved: Path) -> None:
    parts = read_parts(saved, robot=run_ik.robot)
    assert parts.robot is run_ik.robot


def test_a_robot_of_another_kind_is_refused(saved: Path, planar20: Robot, run_ik: LearnedIK) -> None:
    with pytest.raises(ModelFileError, match=r"coman\.npz is a model for another robot: its joint names"):
        read_parts(saved, robot=planar20)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GbdsWarning)
        narrower = load_robot("coman", joints=list(run_ik.robot.joint_names)[1:])
    with pytest.raises(ModelFileError, match="another robot: its joint names"):
        read_parts(saved, robot=narrower)


def test_a_robot_with_other_limits_or_urdf_is_refused(tmp_path: Path, planar20: Robot) -> None:
    path = write_model(tmp_path / "arm.npz", _fresh_ik(planar20))
    text = planar20.description.urdf.replace('lower="-1.5708"', 'lower="-1.2"', 1)
    assert text != planar20.description.urdf
    (tmp_path / "arm2.urdf").write_text(text)
    other = load_robot(tmp_path / "arm2.urdf", task_axes="xy")
    with pytest.raises(ModelFileError, match="arm.npz is a model for another robot: its lower joint limits"):
        read_parts(path, robot=other)
    (tmp_path / "arm3.urdf").write_text(
        planar20.description.urdf.replace("<robot", "<!-- mine -->\n<robot", 1)
    )
    same_kinematics = load_robot(tmp_path / "arm3.urdf", task_axes="xy")
    with pytest.raises(ModelFileError, match="another robot: its URDF differ"):
        read_parts(path, robot=same_kinematics)


def test_refusals_name_the_file(saved: Path, tmp_path: Path) -> None:
    text = tmp_path / "notes.npz"
    text.write_text("these are not arrays\n")
    with pytest.raises(ModelFileError, match=r"notes\.npz is not a gbds model file"):
        read_parts(text)
    one = tmp_path / "one.npy"
    np.save(one, np.arange(3))
    with pytest.raises(ModelFileError, match=r"one\.npy is not a gbds model file: it holds one array"):
        read_parts(one)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(saved.read_bytes()[: saved.stat().st_size // 2])
    with pytest.raises(ModelFileError, match=r"truncated\.npz is not a gbds model file, or is truncated"):
        read_parts(truncated)
    with pytest.raises(ModelFileError, match=r"model file not found: .*missing\.npz"):
        read_parts(tmp_path / "missing.npz")
    with pytest.raises(ModelFileError, match="is a folder"):
        read_parts(tmp_path)


@pytest.mark.parametrize("entry", ["lower", "region.keys", "learner.offsets", "robot_urdf"])
def test_a_changed_entry_is_refused(saved: Path, entry: str) -> None:
    entries = _entries(saved)
    value = entries[entry]
    entries[entry] = np.array(str(value) + " ") if value.dtype.kind == "U" else value + 1
    with pytest.raises(ModelFileError, match=r"coman\.npz has been changed since it was written"):
        read_parts(_rewrite(saved, entries))


def test_a_missing_checksum_is_refused(saved: Path) -> None:
    entries = _entries(saved)
    del entries["sha256"]
    with pytest.raises(ModelFileError, match="has been changed since it was written"):
        read_parts(_rewrite(saved, entries))


def test_another_format_is_refused(saved: Path) -> None:
    entries = _entries(saved)
    entries["format"] = np.array("someone-elses-model")
    with pytest.raises(ModelFileError, match=r"coman\.npz is not a gbds model file \(its format is 'someone"):
        read_parts(_rewrite(saved, entries, reseal=True))
    del entries["format"]
    with pytest.raises(ModelFileError, match=r"coman\.npz is not a gbds model file"):
        read_parts(_rewrite(saved, entries, reseal=True))


def test_a_newer_format_version_is_refused(saved: Path) -> None:
    entries = _entries(saved)
    entries["format_version"] = np.array(MODEL_FORMAT_VERSION + 1, dtype=np.int64)
    with pytest.raises(ModelFileError, match=r"coman\.npz has model file format version 3; .* update gbds"):
        read_parts(_rewrite(saved, entries, reseal=True))


def test_a_pickled_object_array_is_refused_not_loaded(saved: Path) -> None:
    entries = _entries(saved)
    entries["extra"] = np.array([{"a": 1}, None], dtype=object)
    with pytest.raises(ModelFileError, match=r"coman\.npz: an entry holds Python objects"):
        read_parts(_rewrite(saved, entries))


def test_the_file_is_loaded_without_pickle(saved: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[dict[str, Any]] = []
    load = np.load

    def spy(*args: Any, **kwargs: Any) -> Any:
        calls.append(kwargs)
        return load(*args, **kwargs)

    monkeypatch.setattr(np, "load", spy)
    read_parts(saved)
    assert calls and all(c.get("allow_pickle") is False for c in calls)


def test_mistyped_resolved_values_are_refused(saved: Path) -> None:
    entries = _entries(saved)
    entries["robot_resolved"] = np.array(json.dumps({"name": "coman"}))
    with pytest.raises(ModelFileError, match="robot's recorded values are incomplete"):
        read_parts(_rewrite(saved, entries, reseal=True))


def test_only_a_registered_learner_is_saved(run_ik: LearnedIK, tmp_path: Path) -> None:
    class Other:
        def predict_batch(self, X: Any) -> Any:
            return np.zeros((len(X), run_ik.robot.n_joints))

    ik = LearnedIK(run_ik.robot, Other(), run_ik.region)
    with pytest.raises(
        InvalidInput, match=r"only a registered learner \(llm[^)]*\) can be saved .* not Other"
    ):
        write_model(tmp_path / "x.npz", ik)
    assert not (tmp_path / "x.npz").exists()


def test_the_file_records_its_learners_kind(saved: Path) -> None:
    entries = _entries(saved)
    assert str(entries["learner_kind"]) == "llm"
    del entries["learner_kind"]  # a file written before learners had names: a local linear map
    assert isinstance(read_parts(_rewrite(saved, entries, reseal=True)).learner, LocalLinearMap)
    entries["learner_kind"] = np.array("other")
    with pytest.raises(
        ModelFileError, match=r"learned map cannot be restored \(unknown learner 'other'; valid: llm"
    ):
        read_parts(_rewrite(saved, entries, reseal=True))


# -- a task space with orientation --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pose() -> LearnedIK:
    return pose_ik(samples=300)


def test_a_pose_model_round_trips_with_its_task_space(pose: LearnedIK, tmp_path: Path) -> None:
    saved = write_model(tmp_path / "pose.npz", pose)
    entries = _entries(saved)
    assert str(entries["task_axes"]) == "pose"
    assert float(entries["orientation_scale"]) == pose.robot.task_space.scale
    assert np.array_equal(entries["task_reference"], pose.robot.task_space.reference)
    again = _as_ik(read_parts(saved))
    space = again.robot.task_space
    assert space.task_axes == "pose" and space.scale == pose.robot.task_space.scale
    assert np.array_equal(space.reference, pose.robot.task_space.reference)
    _robot_equal(pose.robot, again.robot)
    X = pose.robot.fk_batch(near_home(pose.robot, 20, 5))
    for refine in ("none", "jacobian"):
        a, b = pose.solve(X, refine=refine), again.solve(X, refine=refine)
        for field in ("q", "position", "error", "angle_error", "reached", "explored", "steps"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field


def test_a_pose_model_refuses_another_task_space(pose: LearnedIK, tmp_path: Path) -> None:
    saved = write_model(tmp_path / "pose.npz", pose)
    scaled = load_robot("panda", task_axes="pose", orientation_scale=0.5)
    with pytest.raises(
        ModelFileError, match=r"pose.npz is a model for another task space: its orientation scale"
    ):
        read_parts(saved, robot=scaled)
    turned = load_robot("panda", task_axes="pose", home=pose.robot.home + 0.1)  # another R_ref
    with pytest.raises(ModelFileError, match="its reference rotation R_ref"):
        read_parts(saved, robot=turned)
    with pytest.raises(ModelFileError, match="task axes differ"):
        read_parts(saved, robot=load_robot("panda", task_axes="xyz+z"))
    assert read_parts(saved, robot=load_robot("panda", task_axes="pose")).robot.task_axes == "pose"


def test_a_position_model_holds_no_orientation_entries(saved: Path) -> None:
    entries = _entries(saved)
    assert "orientation_scale" not in entries and "task_reference" not in entries
    assert "orientation_scale" not in json.loads(str(entries["robot_resolved"]))


def test_a_deflate_bomb_is_refused_before_it_inflates(tmp_path: Path) -> None:
    import tracemalloc

    model = DATA / "release-0" / "arm-ds-model.npz"
    # 64 MiB of zeros deflate to 64 kB (the file: 3 GiB in 3.5 MB, scripts/bad_inputs.py)
    n = 64 << 20
    bomb = deflate_bomb(model, tmp_path / "bomb.npz", n)
    assert bomb.stat().st_size < n // 500
    tracemalloc.start()
    try:
        with pytest.raises(ModelFileError) as info:
            read_parts(bomb)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    message = str(info.value)
    assert message.startswith(f"{bomb}: its compressed entries would inflate") and "\n" not in message
    assert peak < n // 8  # nothing inflated


def test_an_entry_whose_header_and_size_disagree_is_refused(tmp_path: Path) -> None:
    model = DATA / "release-0" / "arm-ds-model.npz"
    lying = deflate_bomb(model, tmp_path / "lying.npz", 1 << 20, shape=(4,))  # 32 bytes claimed
    with pytest.raises(
        ModelFileError, match=r"lying\.npz: the entry 'padding\.npy' declares \d+ bytes, its header"
    ):
        read_parts(lying)
    honest = deflate_bomb(model, tmp_path / "honest.npz", 32)  # small: read, then refused
    with pytest.raises(ModelFileError, match="has been changed since it was written"):
        read_parts(honest)
