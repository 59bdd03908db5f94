"""Loading robots: the COMAN chain against the paper's table, home postures, chosen and locked joints,
default end-effectors, and what bad names, files, robots and arguments raise."""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pytest

from gbds import (
    FrameNotFound,
    GbdsError,
    GbdsWarning,
    InvalidInput,
    JointNotFound,
    Robot,
    RobotFileError,
    RobotNotFound,
    UnsupportedRobot,
    XacroError,
    add_planar_base,
    load_robot,
)
from gbds.robot.spec import load_robot_spec
from tests.conftest import DATA

# The paper's chain (notes/algorithms.md): joint, origin xyz [m], axis, lower, upper [rad or m].
COMAN_TABLE = [
    ("base_x", None, (1, 0, 0), -1.5, 1.5),
    ("base_y", (0, 0, 0.52), (0, 1, 0), -1.5, 1.5),
    ("WaistLat", (0.020281504, 0, 0.11912053), (0.93969262078, 0, 0.34202014332), -0.5236, 0.5235),
    ("WaistSag", (0, 0, 0), (0, 1, 0), -0.3491, 0.8727),
    ("WaistYaw", (0, 0, 0.04749999), (0, 0, 1), -1.3963, 1.3962),
    ("RShSag", (-0.014976504, -0.0825, 0.15770847), (0, 1, 0), -3.4034, 1.6581),
    ("RShLat", (0, -0.0733, 0), (1, 0, 0), -2.094, 0.31415),
    ("RShYaw", (0, 0, -0.04480847), (0, 0, 1), -1.5708, 1.5708),
    ("RElbj", (0.015, 0, -0.13519153), (0, 1, 0), -2.3562, 0.0),
]


def test_coman_chain_matches_the_paper_table(coman: Robot) -> None:
    assert coman.joint_names == tuple(row[0] for row in COMAN_TABLE)
    assert coman.end_effector == "hand"
    for j, (name, origin, axis, lower, upper) in enumerate(COMAN_TABLE, start=1):
        assert coman.model.names[j] == name
        jm = coman.model.joints[j]
        short = jm.shortname()
        got_axis = (
            np.asarray(jm.extract().axis) if "Unaligned" in short else np.eye(3)["XYZ".index(short[-1])]
        )
        assert np.allclose(got_axis, axis, atol=1e-10), name
        if origin is not None:
            assert np.allclose(coman.model.jointPlacements[j].translation, origin, atol=1e-9), name
        assert coman.lower[j - 1] == pytest.approx(lower)
        assert coman.upper[j - 1] == pytest.approx(upper)
    assert coman.locked == {"RForearmPlate": 0.0, "RWrj1": 0.0, "RWrj2": 0.0}


def test_coman_home_and_hand_positions(coman: Robot) -> None:
    home = [0, 0, 0, 0, 0, 0.7047622086892001, -0.5677635252336075, 0.2890564140758947, -1.6532190021255193]
    assert np.allclose(coman.home, home)
    # algorithms.md: with the Waist at the origin the hand is at (0.087, -0.182, 0.007) at home and
    # (0.0053, -0.1558, -0.1204) at q = 0; our Waist stands 0.52 m above the floor.
    assert np.allclose(coman.home_position, [0.0874, -0.1816, 0.0065 + 0.52], atol=1e-3)
    assert np.allclose(coman.fk(np.zeros(9)), [0.0053, -0.1558, -0.1204 + 0.52], atol=1e-4)
    wrist = load_robot("coman", end_effector="wrist")
    assert np.linalg.norm(wrist.fk(coman.home) - coman.home_position) == pytest.approx(0.07, abs=1e-9)


def test_joint_selection_locks_the_rest(coman: Robot) -> None:
    arm = load_robot("coman", joints=["RShSag", "RShLat", "RShYaw", "RElbj"], locked={"base_x": 0.2})
    assert arm.joint_names == ("RShSag", "RShLat", "RShYaw", "RElbj")
    assert arm.locked["base_x"] == 0.2
    assert np.allclose(arm.home_position, coman.home_position + [0.2, 0, 0])
    planar = load_robot("coman", task_axes="xy")
    assert planar.fk(planar.home).shape == (2,)
    assert planar.jacobian(planar.home).shape == (2, 9)


def test_default_end_effectors() -> None:
    assert load_robot("panda").end_effector == "panda_hand_tcp"  # from its SRDF
    assert load_robot("panda").n_joints == 7  # the fingers do not move the hand frame
    with pytest.warns(GbdsWarning, match="singular"):  # stretched out at zero
        assert load_robot(DATA / "planar20.urdf").end_effector == "tip"


def test_bad_names_list_valid_ones(coman: Robot) -> None:
    with pytest.raises(FrameNotFound, match="closest: hand"):
        load_robot("coman", end_effector="hnd")
    with pytest.raises(JointNotFound, match="RElbj"):
        load_robot("coman", joints=["RElbow", "RShSag"])
    with pytest.raises(RobotNotFound, match="unknown robot 'pandaa'.*panda"):
        load_robot("pandaa")


def test_bad_files() -> None:
    with pytest.raises(RobotFileError, match="not found"):
        load_robot(DATA / "missing.urdf")
    with pytest.raises(RobotFileError, match="malformed URDF"):
        load_robot(DATA / "malformed.urdf")
    with pytest.raises(XacroError, match="undefined_property"):
        load_robot(DATA / "broken.urdf.xacro")


def test_unsupported_robots_are_refused() -> None:
    with pytest.raises(UnsupportedRobot, match="several chains.*tip_a"):
        load_robot(DATA / "branchy.urdf")
    with pytest.raises(UnsupportedRobot, match="mimic"):
        load_robot(DATA / "branchy.urdf", end_effector="tip_b")


def test_bad_load_arguments() -> None:
    with pytest.raises(GbdsError):
        load_robot("coman", home=np.zeros(9) + 10)
    with pytest.raises(GbdsError, match="task_axes"):
        load_robot("coman", task_axes="xw")


def test_add_planar_base() -> None:
    urdf = (DATA / "planar20.urdf").read_text()
    based = add_planar_base(urdf, (-1.0, 1.0), (-0.5, 0.5), height=0.2)
    robot = load_robot(DATA / "planar20.urdf", planar_base=((-1.0, 1.0), (-0.5, 0.5)))
    assert robot.joint_names[:2] == ("base_x", "base_y")
    assert (robot.lower[:2] == [-1.0, -0.5]).all() and (robot.upper[:2] == [1.0, 0.5]).all()
    with pytest.raises(UnsupportedRobot, match="base_x"):
        add_planar_base(based)
    with pytest.raises(InvalidInput, match="lower < upper"):
        add_planar_base(urdf, (1.0, -1.0))


URDF_ERRORS = [
    ("malformed.urdf", r"malformed\.urdf: line 4, column 3: mismatched tag"),
    ("no_limit.urdf", r"no_limit\.urdf \(line 6\): revolute joint 'elbow' has no <limit>"),
    ("missing_link.urdf", r"missing_link\.urdf \(line 11\): joint 'elbow' names the child link 'forearm'"),
    ("duplicate_link.urdf", r"duplicate_link\.urdf \(line 11\): two links are named 'arm'"),
]


@pytest.mark.parametrize(("name", "message"), URDF_ERRORS)
def test_urdf_errors_name_the_joint_or_link(
    name: str, message: str, capfd: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(RobotFileError, match=message) as info:
        load_robot(DATA / name)
    assert "\n" not in str(info.value)
    assert capfd.readouterr().err == ""  # refused before urdfdom could print


def test_more_urdf_errors(tmp_path: Path) -> None:
    good = (
        (DATA / "missing_link.urdf")
        .read_text()
        .replace("forearm", "arm2")
        .replace('<link name="arm"/>', '<link name="arm"/><link name="arm2"/>')
        .replace('<child link="arm2"/>', '<child link="arm2"/><origin xyz="0 0 0.3"/>')  # a hand that moves
    )
    load_robot(_write(tmp_path, "good.urdf", good))
    cases = [
        (good.replace('name="elbow"', 'name="shoulder"'), r"\(line 11\): two joints are named 'shoulder'"),
        (
            good.replace('<parent link="arm"/>', '<parent link="hand"/>'),
            "joint 'elbow' names the parent link 'hand'",
        ),
        ("<?xml version='1.0'?><notarobot/>", "the root element is <notarobot>, not <robot>"),
        ("", "is empty"),
        (
            good.replace('upper="1" effort', 'upper="one" effort', 1),
            r"<limit upper=\"one\"> must be a number",
        ),
        (good.replace('type="revolute"', 'type="hinge"', 1), "joint 'shoulder' has the unknown type 'hinge'"),
        (
            good.replace('<child link="arm2"/>', '<child link="arm"/>').replace(
                'parent link="arm"', 'parent link="arm2"'
            ),
            "link 'arm' is the child of two joints",
        ),
        (good.replace(' effort="1"', "", 1), "has no effort"),
    ]
    for i, (text, message) in enumerate(cases):
        with pytest.raises(RobotFileError, match=message):
            load_robot(_write(tmp_path, f"bad{i}.urdf", text))
    (tmp_path / "binary.urdf").write_bytes(bytes(range(256)) * 4)
    with pytest.raises(RobotFileError, match="binary.urdf is not a URDF: byte 129 is not UTF-8"):
        load_robot(tmp_path / "binary.urdf")
    with pytest.raises(RobotFileError, match="is a folder"):
        load_robot(tmp_path)


def _write(folder: Path, name: str, text: str) -> Path:
    (folder / name).write_text(text)
    return folder / name


def test_floating_or_planar_joint_on_the_chain(tmp_path: Path) -> None:
    with pytest.raises(UnsupportedRobot, match="joint 'free' on the chain to 'tip' is a floating joint"):
        load_robot(DATA / "floating_chain.urdf")
    planar = _write(
        tmp_path, "planar.urdf", (DATA / "floating_chain.urdf").read_text().replace("floating", "planar")
    )
    with pytest.raises(UnsupportedRobot, match="joint 'free' on the chain to 'tip' is a planar joint"):
        load_robot(planar)
    with pytest.raises(UnsupportedRobot, match="joint 'free' is a floating joint"):
        load_robot(DATA / "floating_chain.urdf", joints=["free", "shoulder"])
    with pytest.raises(InvalidInput, match="cannot be locked"):
        load_robot(DATA / "floating_chain.urdf", joints="shoulder", locked={"free": 0.0})
    # named joints hold the floating joint at its origin
    arm = load_robot(DATA / "floating_chain.urdf", joints="shoulder")
    assert arm.joint_names == ("shoulder",)
    assert np.allclose(arm.fk([0.0]), [0.5, 0, 0.3])


def test_joints_as_one_name_and_argument_types() -> None:
    one = load_robot("coman", joints="RElbj")
    assert one.joint_names == ("RElbj",)
    cases: list[tuple[dict[str, object], str]] = [
        ({"joints": []}, "joints is empty"),
        ({"joints": ["RElbj", 3]}, "joint names"),
        ({"joints": 5}, "joint name or a list"),
        ({"end_effector": 5}, "end_effector must be a non-empty string"),
        ({"locked": {"RWrj1": "a"}}, "locked value of joint 'RWrj1' must be a finite number"),
        ({"locked": {"RWrj1": float("nan")}}, "finite number"),
        ({"locked": [1, 2]}, "locked must map"),
        ({"planar_base": (1, 2, 3)}, "planar_base must be"),
        ({"planar_base": ((1, -1), (0, 1))}, "lower < upper"),
        ({"task_axes": ["x", "y"]}, "task_axes"),
        ({"xacro_args": ["a"]}, "xacro_args must map"),
        ({"package_dirs": 5}, "package_dirs must be a folder"),
        ({"name": ""}, "name must be a non-empty string"),
        ({"home": ["a"] * 9}, "home must be a numeric array"),
    ]
    for kwargs, message in cases:
        with pytest.raises(InvalidInput, match=message):
            load_robot("coman", **kwargs)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="the robot must be a name or a"):
        load_robot(5)  # type: ignore[arg-type]


def test_planar_base_from_json_lists() -> None:
    robot = load_robot(DATA / "planar20.urdf", planar_base=[[-1, 1], [-0.5, 0.5]], home=[0.1] * 22)  # type: ignore[arg-type]
    assert robot.joint_names[:2] == ("base_x", "base_y")


@pytest.mark.parametrize("spec", ["coman", "panda"])
def test_rebuilt_from_a_urdf_copy_is_bit_identical(spec: str, tmp_path: Path) -> None:
    # what a run folder does: the URDF text as loaded, and the resolved joints, end-effector, locked, home
    robot = load_robot(spec)
    copy = _write(tmp_path, "robot.urdf", robot.description.urdf)
    again = load_robot(
        copy,
        end_effector=robot.end_effector,
        joints=list(robot.joint_names),
        locked=robot.locked,
        home=robot.home,
        package_dirs=robot.description.package_dirs,
        name=robot.name,
    )
    Q = robot.sample(1000, np.random.default_rng(3))
    assert np.array_equal(again.fk_batch(Q), robot.fk_batch(Q))
    assert np.array_equal(again.fk(Q[0]), robot.fk(Q[0]))
    assert np.array_equal(again.reference_configuration, robot.reference_configuration)
    assert np.array_equal(again.home, robot.home)
    assert (again.name, again.description.package_dirs) == (robot.name, robot.description.package_dirs)
    assert again.urdf == robot.urdf


def test_package_dirs_one_or_several(tmp_path: Path) -> None:
    assert load_robot("panda", package_dirs=str(tmp_path)).description.package_dirs == (tmp_path,)
    both = load_robot("panda", package_dirs=[tmp_path, str(tmp_path / "b")]).description.package_dirs
    assert both == (tmp_path, tmp_path / "b")


def test_random_bytes_and_mutated_urdfs_raise_only_gbds_errors(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    text = (DATA / "branchy.urdf").read_bytes()
    tokens = [b"<", b">", b'"', b"/", b"nan", b"1e400", b'type="floating"', b"<limit/>", b"\x00", b"link"]
    for i in range(200):
        if i % 2:
            data = rng.integers(0, 256, int(rng.integers(0, 300)), dtype=np.uint8).tobytes()
        else:  # a URDF with a few bytes cut out or put in
            data = text
            for _ in range(int(rng.integers(1, 5))):
                at = int(rng.integers(0, len(data)))
                cut = int(rng.integers(0, 20)) if rng.random() < 0.5 else 0
                data = data[:at] + (b"" if cut else tokens[int(rng.integers(len(tokens)))]) + data[at + cut :]
        for suffix in (".urdf", ".urdf.xacro"):
            path = _write(tmp_path, f"r{i}{suffix}", "")
            path.write_bytes(data)
            with contextlib.suppress(GbdsError):  # anything else fails the test
                load_robot(path, end_effector="tip_a" if i % 4 == 0 else None)


def test_floating_joint_held_at_its_origin_rebuilds(tmp_path: Path) -> None:
    arm = load_robot(DATA / "floating_chain.urdf", joints="shoulder")
    assert arm.locked == {}  # a floating joint has no one value to lock
    again = load_robot(DATA / "floating_chain.urdf", joints=arm.joint_names, locked=arm.locked, home=arm.home)
    assert np.array_equal(again.reference_configuration, arm.reference_configuration)


def test_robot_spec_keys() -> None:
    with pytest.raises(
        InvalidInput, match="unknown robot spec key 'endeffector'; did you mean 'end_effector'"
    ):
        load_robot_spec({"spec": "coman", "endeffector": "hand"})
    with pytest.raises(InvalidInput, match="robot spec must be an object"):
        load_robot_spec("coman")  # type: ignore[arg-type]
    planar = load_robot_spec(
        {"spec": str(DATA / "planar20.urdf"), "planar_base": [[-1, 1], [-1, 1]], "home": [0.1] * 22}
    )
    assert planar.joint_names[:2] == ("base_x", "base_y")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"task_axes": "posture"}, "task_axes must be distinct letters of 'xyz', 'pose', or 'xyz\\+x'"),
        ({"task_axes": "xyz+q"}, "task_axes must be distinct letters"),
        ({"task_axes": "xx"}, "task_axes must be distinct letters"),
        ({"task_axes": "pose", "orientation_scale": 0}, r"must be finite and > 0 \[m/rad\], got 0"),
        ({"task_axes": "pose", "orientation_scale": -0.3}, "orientation_scale must be finite and > 0"),
        ({"task_axes": "xyz+z", "orientation_scale": float("inf")}, "orientation_scale must be finite"),
        ({"task_axes": "pose", "orientation_scale": "0.3"}, r"orientation_scale must be a number \[m/rad\]"),
        ({"orientation_scale": True}, "orientation_scale must be a number"),
    ],
)
def test_bad_task_spaces_are_refused(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidInput, match=message):
        load_robot("coman", **kwargs)  # type: ignore[arg-type]


def test_task_spaces_with_orientation_from_a_spec() -> None:
    robot = load_robot_spec({"spec": "coman", "task_axes": "xyz+x", "orientation_scale": 0.2})
    assert (robot.task_axes, robot.orientation_scale, robot.n_task) == ("xyz+x", 0.2, 6)
    assert robot.task_space.describe() == "xyz+x (axis, s = 0.2 m/rad)"
    assert np.array_equal(robot.home_position[3:], 0.2 * robot.placement(robot.home).rotation[:, 0])
    # a position task ignores the scale: its x is the position, as before
    plain = load_robot("coman", orientation_scale=0.2)
    assert plain.n_task == 3 and np.array_equal(plain.home_position, robot.home_position[:3])


def _arm(tmp_path: Path, joint_extra: str, axis: str = "0 0 1") -> Path:
    """A two-link arm whose joint j1 has ``axis`` and, inside it, ``joint_extra``."""
    path = tmp_path / "arm.urdf"
    path.write_text(
        '<?xml version="1.0"?>\n<robot name="arm"><link name="base"/><link name="l1"/><link name="l2"/>'
        f'<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="{axis}"/>'
        f'<limit lower="-1" upper="1" effort="1" velocity="1"/>{joint_extra}</joint>'
        '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>\n'
    )
    return path


def test_a_joint_axis_of_length_zero_is_refused_naming_the_joint(tmp_path: Path) -> None:
    with pytest.raises(RobotFileError, match=r"revolute joint 'j1' has the axis xyz=\"0 0 0\", of length 0"):
        load_robot(_arm(tmp_path, "", axis="0 0 0"))
    assert load_robot(_arm(tmp_path, "", axis="0 0 2")).n_joints == 2  # any length but 0 is a direction


def test_a_mimic_of_a_joint_that_does_not_exist_is_refused(tmp_path: Path) -> None:
    with pytest.raises(RobotFileError, match="joint 'j1' mimics the joint 'nosuch', which the URDF does not"):
        load_robot(_arm(tmp_path, '<mimic joint="nosuch"/>'))


def test_an_end_effector_no_learned_joint_moves_is_refused() -> None:
    # panda_link1's origin lies on panda_joint1's axis: the joint turns the frame but never moves it
    with pytest.raises(UnsupportedRobot, match=r"no learned joint \(panda_joint1\) moves .*'panda_link1'"):
        load_robot("panda", end_effector="panda_link1")
    turned = load_robot("panda", end_effector="panda_link1", task_axes="pose")  # its orientation moves
    assert np.abs(turned.jacobian(turned.home)).max() > 0.1


def test_a_humanoid_whose_srdf_names_only_feet_gets_a_hand() -> None:
    from gbds.robot.descriptions import example_robots

    if "romeo" not in example_robots():
        pytest.skip("example-robot-data without romeo")
    robot = load_robot("romeo")  # its SRDF's end-effectors are r_sole and l_sole; its grippers are hands
    assert robot.end_effector == "r_gripper" and "RElbowRoll" in robot.joint_names


def test_several_equal_chains_list_the_frames_to_choose_from() -> None:
    import pickle

    from gbds import AmbiguousEndEffector

    with pytest.raises(AmbiguousEndEffector) as caught:
        load_robot(DATA / "branchy.urdf")
    assert {"tip_a", "tip_b", "palm"} <= set(caught.value.frames)
    copy = pickle.loads(pickle.dumps(caught.value))  # sweeps send errors across processes
    assert str(copy) == str(caught.value) and copy.frames == caught.value.frames


def test_locked_joints_are_left_out_of_the_default_joints() -> None:
    robot = load_robot("panda", locked={"panda_joint3": 0.5, "panda_joint7": 0.0})
    assert "panda_joint3" not in robot.joint_names and "panda_joint7" not in robot.joint_names
    assert robot.locked["panda_joint3"] == 0.5 and robot.n_joints == 5
    assert robot.info()["locked"]["panda_joint3"] == 0.5


@pytest.mark.filterwarnings("ignore::gbds.GbdsWarning")  # planar20's stretched-out home
@pytest.mark.parametrize("spec", ["coman", "panda", str(DATA / "planar20.urdf")])
def test_every_posture_lies_within_the_reach(spec: str) -> None:
    robot = load_robot(spec, task_axes="xy" if spec.endswith("planar20.urdf") else "xyz")
    axes = robot.task_space.position_index
    X = robot.fk_batch(robot.sample(20_000, rng=0))
    distances = np.linalg.norm(X[:, : len(axes)] - robot.reach.origin[axes], axis=1)
    assert distances.max() <= robot.reach.length
    assert distances.max() >= 0.4 * robot.reach.length  # a bound, but not a loose one
    assert robot.beyond_reach(X[:100]) is None


def test_targets_beyond_the_reach_are_counted_and_millimetres_suspected() -> None:
    robot = load_robot("panda")
    near = robot.home_position[None]
    message = robot.beyond_reach(np.vstack([near, near, near, near * 1000, near * 1000]), "targets of t.csv")
    assert message is not None and message.startswith("2 of 5 targets of t.csv lie beyond the robot's reach")
    assert "millimetres" not in message  # the median target is within reach
    message = robot.beyond_reach(near * 1000, "targets of mm.csv")
    assert message is not None and "(are they in millimetres? targets are in metres)" in message
    far = robot.beyond_reach(near + [100.0, 0, 0], "targets")
    assert far is not None and "the farthest 100 m" in far
