"""A sensible start: singular and at-limit home postures are found and warned about, with a suggestion."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from gbds import GbdsWarning, InvalidInput, load_robot
from gbds.robot.home import AWAY_FROM_LIMITS, home_issues, manipulability, suggest_home
from tests.conftest import DATA

TWO_LINKS = """<robot name="two_links">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="LOWER" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tip_frame" type="fixed"><parent link="fore"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
</robot>
"""


def _two_links(folder: Path, lower: float = -3.0) -> Path:
    path = folder / "two_links.urdf"
    path.write_text(TWO_LINKS.replace("LOWER", str(lower)))
    return path


def test_default_homes_of_coman_and_panda_do_not_warn() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", GbdsWarning)
        coman = load_robot("coman")
        panda = load_robot("panda")
        load_robot("coman", task_axes="xy")
    assert home_issues(coman) == [] and home_issues(panda) == []


def test_stretched_planar_arm_warns_with_a_reproducible_suggestion() -> None:
    with pytest.warns(GbdsWarning, match=r"planar20: the home posture is singular \(stretched out") as record:
        robot = load_robot(DATA / "planar20.urdf", task_axes="xy")
    assert len(record) == 1  # one warning, however many issues
    message = str(record[0].message)
    assert "\n" not in message
    suggested = np.array([float(v) for v in re.search(r"home=\[([^]]*)\]", message)[1].split(",")])  # type: ignore[index]
    q = suggest_home(robot)
    assert np.array_equal(q, suggest_home(robot))  # a fixed seed: the same suggestion every time
    assert np.allclose(suggested, q, atol=5e-5)  # the message's rounded values
    inset = AWAY_FROM_LIMITS * (robot.upper - robot.lower)
    assert (q >= robot.lower + inset).all() and (q <= robot.upper - inset).all()
    with warnings.catch_warnings():
        warnings.simplefilter("error", GbdsWarning)
        better = load_robot(DATA / "planar20.urdf", task_axes="xy", home=suggested)
    assert home_issues(better) == []
    # the suggestion is the best of the samples: better than the median posture by far
    Q = robot.sample(200, 1)
    assert manipulability(robot, q[None])[0] > np.median(manipulability(robot, Q))


def test_a_given_home_does_not_warn_but_its_issues_are_listed() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", GbdsWarning)
        robot = load_robot(DATA / "planar20.urdf", task_axes="xy", home=np.zeros(20))
        upper = load_robot(DATA / "planar20.urdf", task_axes="xy", home=[1.5708] * 20)
    assert [i for i in home_issues(robot) if i.startswith("singular")]
    issues = home_issues(upper)
    assert len(issues) == 20 and issues[0] == "at the upper limit of joint 'j1' (1.571 rad)"


def test_at_a_joint_limit(tmp_path: Path) -> None:
    with pytest.warns(GbdsWarning, match=r"at the lower limit of joint 'elbow' \(0 rad\); singular"):
        robot = load_robot(_two_links(tmp_path, lower=0.0), task_axes="xy")
    assert home_issues(robot)[0] == "at the lower limit of joint 'elbow' (0 rad)"


def test_manipulability_of_two_links(tmp_path: Path) -> None:
    # a planar arm of links 0.5 m and 0.3 m: sqrt(det(J J^T)) = 0.5 * 0.3 * |sin(elbow)|
    robot = load_robot(_two_links(tmp_path), task_axes="xy", home=[0.0, 1.0])
    Q = robot.sample(50, 0)
    assert np.allclose(manipulability(robot, Q), 0.15 * np.abs(np.sin(Q[:, 1])), atol=1e-12)
    assert home_issues(robot) == []
    q = suggest_home(robot)
    assert abs(abs(q[1]) - np.pi / 2) < 0.1  # the elbow at a right angle is the best posture


def test_the_srdf_posture_is_suggested_first(tmp_path: Path) -> None:
    (tmp_path / "arm.urdf").write_text((DATA / "planar20.urdf").read_text())
    joints = "".join(f'<joint name="j{i}" value="0.3"/>' for i in range(1, 20))  # j20 is not named
    (tmp_path / "arm.srdf").write_text(
        '<robot name="planar20">'
        '<group_state name="home" group="arm"><joint name="j1" value="0"/></group_state>'
        f'<group_state name="bent" group="arm">{joints}</group_state></robot>'
    )
    with pytest.warns(GbdsWarning, match=r"\(the description's 'bent' posture\)"):
        robot = load_robot(tmp_path / "arm.urdf", task_axes="xy")
    q = suggest_home(robot)
    assert np.array_equal(q[:19], np.full(19, 0.3))
    assert q[19] == pytest.approx(0.0)  # the home value, already inside the limits


def test_suggest_home_arguments() -> None:
    robot = load_robot(DATA / "planar20.urdf", task_axes="xy", home=[0.1] * 20)
    with pytest.raises(InvalidInput, match="samples"):
        suggest_home(robot, samples=0)
    with pytest.raises(InvalidInput, match="rng must be"):
        suggest_home(robot, rng="x")  # type: ignore[arg-type]
    assert not np.array_equal(suggest_home(robot, samples=50, rng=1), suggest_home(robot, samples=50, rng=2))
