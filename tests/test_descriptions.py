"""Robot descriptions: xacro expanded thread-safely and once per process (until a file changes), the
robot's name from the URDF, the SRDF's postures."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from gbds import load_robot
from gbds.robot import descriptions
from gbds.robot.descriptions import builtin_robots, resolve
from tests.conftest import DATA


def test_threads_load_coman(empty_cache: None) -> None:
    # xacro keeps global state: without the lock 2 threads failed 11-25% of the loads of COMAN
    with ThreadPoolExecutor(8) as pool:
        robots = list(pool.map(lambda _: load_robot("coman"), range(40)))
    assert len({robot.urdf for robot in robots}) == 1
    assert all(robot.joint_names == robots[0].joint_names for robot in robots)


def test_threads_expand_xacro_one_at_a_time(empty_cache: None) -> None:
    # a distinct (unused) xacro argument per call defeats the cache: every call runs xacro, in 8 threads
    path = builtin_robots()["coman"]
    with ThreadPoolExecutor(8) as pool:
        texts = list(pool.map(lambda i: descriptions._expand_xacro(path, {"unused": str(i)}), range(40)))
    assert len(set(texts)) == 1
    assert len(descriptions._XACRO_CACHE) == 40


def test_xacro_runs_once_per_file(empty_cache: None, monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    run = descriptions._run_xacro

    def counted(path: str, args: dict[str, str], trusted: bool = False) -> tuple[str, list[str]]:
        calls.append(path)
        return run(path, args, trusted)

    monkeypatch.setattr(descriptions, "_run_xacro", counted)
    for _ in range(3):
        resolve("coman")
    resolve("coman", {"base_range": "1.0"})
    assert len(calls) == 2  # once per (file, arguments)


def _xacro_pair(folder: Path, length: str, height: str) -> Path:
    (folder / "part.xacro").write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro">'
        f'<xacro:property name="height" value="{height}"/></robot>'
    )
    main = folder / "arm.urdf.xacro"
    main.write_text(
        '<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        '<xacro:include filename="part.xacro"/>'
        '<link name="base"/><link name="tip"/>'
        '<joint name="j" type="revolute"><parent link="base"/><child link="tip"/>'
        f'<origin xyz="{length} 0 ${{height}}"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    return main


def _touch_later(path: Path) -> None:
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))


def test_cache_notices_edited_files(tmp_path: Path, empty_cache: None) -> None:
    main = _xacro_pair(tmp_path, "0.5", "0.1")
    assert 'xyz="0.5 0 0.1"' in resolve(main).urdf
    _xacro_pair(tmp_path, "0.7", "0.1")  # the file itself edited
    _touch_later(main)
    assert 'xyz="0.7 0 0.1"' in resolve(main).urdf
    _xacro_pair(tmp_path, "0.7", "0.3")  # only the included file's content changes
    _touch_later(tmp_path / "part.xacro")
    assert 'xyz="0.7 0 0.3"' in resolve(main).urdf
    robot = load_robot(main, task_axes="pose")  # its tip lies on its one joint's axis: only turned
    assert robot.home_position[:3].tolist() == pytest.approx([0.7, 0.0, 0.3])


def test_robot_name_from_the_urdf(tmp_path: Path) -> None:
    copy = tmp_path / "my_copy.urdf"
    copy.write_text((DATA / "planar20.urdf").read_text().replace('name="planar20"', 'name="snake"', 1))
    assert load_robot(copy, task_axes="xy", home=[0.1] * 20).name == "snake"
    assert load_robot(copy, task_axes="xy", home=[0.1] * 20, name="mine").name == "mine"
    assert load_robot("coman").name == "coman"  # built-in and example-robot-data names stay
    assert load_robot("panda").name == "panda"
    unnamed = tmp_path / "unnamed.urdf"
    unnamed.write_text((DATA / "branchy.urdf").read_text())
    assert resolve(unnamed).name == "branchy"


def test_srdf_postures(tmp_path: Path) -> None:
    (tmp_path / "arm.urdf").write_text((DATA / "planar20.urdf").read_text())
    (tmp_path / "arm.srdf").write_text(
        '<robot name="planar20"><end_effector name="e" parent_link="link10" group="g"/>'
        '<group_state name="up" group="g"><joint name="j1" value="0.5"/><joint name="j2" value="nan"/>'
        '</group_state><group_state name="home" group="g"><joint name="j1" value="0.2"/></group_state>'
        "</robot>"
    )
    desc = resolve(tmp_path / "arm.urdf")
    assert desc.end_effector == "link10"
    assert desc.home == {"j1": 0.2}  # the "home" group state wins
    assert desc.postures == {"up": {"j1": 0.5}, "home": {"j1": 0.2}}  # NaN is dropped


def test_an_example_robots_srdf_under_its_short_name() -> None:
    # ur5_robot.urdf's SRDF is ur5.srdf: without it every adjacent link pair counts as a collision pair
    for name in ("ur5", "ur5_robot"):
        srdf = resolve(name).srdf
        assert srdf is not None and srdf.name == "ur5.srdf"
    assert resolve("ur5_joint_limited_robot").srdf.name == "ur5_joint_limited_robot.srdf"  # type: ignore[union-attr]
