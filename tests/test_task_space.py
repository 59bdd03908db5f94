"""Task spaces (gbds.robot.task_space): the rotation vector against Pinocchio's log3 at every angle, the
conversions between poses and task vectors, angle errors, and the refusal of bad names, scales and shapes."""

from __future__ import annotations

import math
import re

import numpy as np
import pinocchio as pin
import pytest

from gbds import InvalidInput, ShapeError
from gbds.robot.task_space import DEFAULT_ORIENTATION_SCALE
from gbds.robot.task_space_axis import AxisSpace
from gbds.robot.task_space_pose import PoseSpace
from gbds.robot.task_space_position import PositionSpace
from gbds.robot.task_spaces import TASK_SPACES, task_space, task_space_class


def _rotations(angles: list[float], seed: int = 0) -> np.ndarray:
    """Rotations by each angle [rad] about random axes, and about the frame's own axes."""
    rng = np.random.default_rng(seed)
    axes = [*np.eye(3), *(a / np.linalg.norm(a) for a in rng.normal(size=(4, 3)))]
    return np.array([pin.exp3(t * a) for t in angles for a in axes])


def _log3(rotations: np.ndarray) -> np.ndarray:
    """gbds' log3 of each rotation: a pose task's orientation with R_ref = I and s = 1."""
    space = PoseSpace("pose", 1.0)
    return space.vectors(np.zeros((len(rotations), 3)), rotations)[:, 3:]


def test_log3_is_pinocchios_at_every_angle() -> None:
    small = [0.0, 1e-12, 1e-8, 1e-5, 0.99e-4, 1.01e-4, 1e-3, 0.1]
    middle = list(np.linspace(0.2, 2.5, 12))
    # about the switch to the symmetric part (pi - 0.5), and towards pi
    near_pi = [2.6, math.pi - 0.501, math.pi - 0.499, 3.0, math.pi - 1e-3, math.pi - 1e-5, math.pi - 1e-8]
    R = _rotations(small + middle + near_pi)
    ours = _log3(R)
    theirs = np.array([pin.log3(r) for r in R])
    assert np.abs(ours - theirs).max() < 1e-9  # pinocchio's own log3 loses digits near pi
    far = _rotations(small + middle)
    assert np.abs(_log3(far) - np.array([pin.log3(r) for r in far])).max() < 1e-14
    # exp3 of our vector gives the rotation back to float64's accuracy at every angle
    assert max(np.abs(pin.exp3(v) - r).max() for v, r in zip(ours, R, strict=True)) < 2e-15


def test_log3_at_pi_is_one_of_the_two_vectors() -> None:
    R = _rotations([math.pi])
    for v, r in zip(_log3(R), R, strict=True):
        assert np.linalg.norm(v) == pytest.approx(math.pi, abs=1e-12)
        assert np.abs(pin.exp3(v) - r).max() < 1e-14


def test_the_home_rotation_is_exactly_zero() -> None:
    R = _rotations([0.4, 2.0, 3.1])
    for r in R:
        space = PoseSpace("pose", 0.3, r)
        x = space.vectors([[0.1, 0.2, 0.3]], r[None])[0]
        assert np.array_equal(x[3:], np.zeros(3))


def test_pose_task_vectors_round_trip() -> None:
    rng = np.random.default_rng(1)
    R_ref = pin.exp3(np.array([0.3, -0.2, 0.5]))
    space = PoseSpace("pose", 0.25, R_ref)
    P = rng.normal(size=(20, 3))
    world = np.array([pin.log3(pin.exp3(0.8 * v) @ R_ref) for v in rng.normal(size=(20, 3))])
    X = space.from_rotation_vectors(P, world)
    assert X.shape == (20, 6) and np.array_equal(X[:, :3], P)
    R = space.rotations(X)
    assert np.abs(R - np.array([pin.exp3(w) for w in world])).max() < 1e-13
    # x's orientation is s log3(R R_ref^T)
    rel = np.array([0.25 * pin.log3(r @ R_ref.T) for r in R])
    assert np.abs(X[:, 3:] - rel).max() < 1e-13
    assert np.abs(space.vectors(P, R) - X).max() < 1e-13
    assert np.abs(space.frame_directions(X) - np.transpose(R, (0, 2, 1))).max() < 1e-13
    quaternions = space.frame_quaternions(X)
    assert (
        max(
            np.abs(pin.Quaternion(*q[[3, 0, 1, 2]]).matrix() - r).max()
            for q, r in zip(quaternions, R, strict=True)
        )
        < 1e-13
    )
    assert np.array_equal(space.position_errors(X, X), np.zeros(20))


@pytest.mark.parametrize(("name", "axis"), [("xyz+x", 0), ("xyz+y", 1), ("xyz+z", 2)])
def test_axis_task_vectors(name: str, axis: int) -> None:
    space = AxisSpace(name, 0.5)
    assert isinstance(space, AxisSpace) and (space.tool_axis, space.k, space.frame_axes) == (axis, 6, (axis,))
    assert space.coordinate_names == ("x", "y", "z", "ax", "ay", "az")
    R = _rotations([0.3, 1.7])
    P = np.arange(3.0 * len(R)).reshape(-1, 3)
    X = space.vectors(P, R)
    assert np.array_equal(X[:, :3], P) and np.array_equal(X[:, 3:], 0.5 * R[:, :, axis])
    assert np.abs(space.directions(X) - R[:, :, axis]).max() < 1e-15
    world = np.array([pin.log3(r) for r in R])
    assert np.abs(space.from_rotation_vectors(P, world) - X).max() < 1e-14
    # the viewer's frame: the shortest turn from the node's tool axis to the target's
    for q, r in zip(space.frame_quaternions(X), R, strict=True):
        turned = pin.Quaternion(q[3], q[0], q[1], q[2]).matrix() @ np.eye(3)[axis]
        assert np.abs(turned - r[:, axis]).max() < 1e-12
    with pytest.raises(InvalidInput, match="X row 1 has no tool axis"):
        space.check(np.vstack([X[:1], np.zeros((1, 6))]), "X")


def test_angle_errors() -> None:
    rng = np.random.default_rng(2)
    pose = PoseSpace("pose", 0.3)
    R = _rotations([0.5, 2.5])
    angles = rng.uniform(0.0, 3.0, len(R))
    units = rng.normal(size=(len(R), 3))
    units /= np.linalg.norm(units, axis=1, keepdims=True)
    turns = np.array([pin.exp3(a * u) for a, u in zip(angles, units, strict=True)])
    P = np.zeros((len(R), 3))
    reached = pose.vectors(P, np.einsum("nij,njk->nik", turns, R))
    targets = pose.vectors(P, R)
    assert np.abs(pose.angle_errors(reached, targets) - angles).max() < 1e-12
    assert pose.angle_errors(targets, targets).max() < 1e-15
    tool = AxisSpace("xyz+z", 0.3)
    a, b = tool.vectors(P, np.einsum("nij,njk->nik", turns, R)), tool.vectors(P, R)
    expected = np.arccos(np.clip(np.einsum("ni,ni->n", a[:, 3:], b[:, 3:]) / 0.09, -1, 1))
    assert np.abs(tool.angle_errors(a, b) - expected).max() < 1e-7
    # a small angle is accurate (atan2), where arccos of the dot product would lose it
    tiny = tool.vectors(P[:1], (pin.exp3(np.array([1e-9, 0.0, 0.0])) @ R[0])[None])
    assert tool.angle_errors(tiny, b[:1])[0] == pytest.approx(1e-9, rel=1e-6)


def test_position_tasks() -> None:
    space = task_space("zx")
    assert isinstance(space, PositionSpace) and (space.k, space.uses_rotation, space.frame_axes) == (
        2,
        False,
        (),
    )
    assert space.position_index.tolist() == [2, 0] and space.coordinate_names == ("z", "x")
    X = space.vectors([[1.0, 2.0, 3.0]], np.eye(3)[None])
    assert X.tolist() == [[3.0, 1.0]]
    assert space.describe() == "zx"
    errors, angles = space.errors(np.array([[3.0, 2.0]]), X)
    assert errors.tolist() == [1.0] and angles is None
    with pytest.raises(InvalidInput, match="hold no orientation"):
        space.angle_errors(X, X)
    with pytest.raises(InvalidInput, match="hold no orientation"):
        space.frame_directions(X)
    with pytest.raises(InvalidInput, match="hold no orientation"):
        space.frame_quaternions(X)


def test_descriptions_and_parsing() -> None:
    assert task_space_class("pose") is PoseSpace and task_space_class("xyz+y") is AxisSpace
    assert task_space_class("yx") is PositionSpace
    assert [task_space(n).position_axes for n in ("pose", "xyz+y", "yx")] == ["xyz", "xyz", "yx"]
    assert TASK_SPACES.names() == ["axis", "pose", "position"]
    pose = task_space("pose")
    assert pose.scale == DEFAULT_ORIENTATION_SCALE and pose.k == 6
    assert pose.coordinate_names == ("x", "y", "z", "ox", "oy", "oz")
    assert pose.describe() == f"pose (pose, s = {DEFAULT_ORIENTATION_SCALE:g} m/rad)"
    assert task_space("xyz+z", 0.25).describe() == "xyz+z (axis, s = 0.25 m/rad)"


@pytest.mark.parametrize("name", ["", "xx", "xyzw", "pos", "POSE", "xyz+", "xyz+w", "xy+z", "xyz+zz", 3])
def test_bad_names_are_refused(name: object) -> None:
    with pytest.raises(InvalidInput, match="task_axes must be distinct letters of 'xyz', 'pose', or"):
        task_space(name)


@pytest.mark.parametrize("scale", [0.0, -0.3, math.nan, math.inf, True, "0.3", None])
def test_bad_scales_are_refused(scale: object) -> None:
    with pytest.raises(InvalidInput, match=r"orientation_scale must be .*\[m/rad\]"):
        task_space("pose", scale)  # type: ignore[arg-type]


def test_bad_references_and_shapes_are_refused() -> None:
    with pytest.raises(InvalidInput, match="rotation matrix"):
        task_space("pose", 0.3, np.diag([1.0, 1.0, 2.0]))
    with pytest.raises(InvalidInput, match="rotation matrix"):
        task_space("pose", 0.3, np.eye(2))
    space = PoseSpace("pose")
    with pytest.raises(ShapeError, match=r"rotations must have shape \(2, 3, 3\)"):
        space.vectors(np.zeros((2, 3)), np.zeros((1, 3, 3)))
    with pytest.raises(ShapeError):
        space.vectors(np.zeros((2, 2)), np.zeros((2, 3, 3)))
    with pytest.raises(ShapeError):
        space.rotations(np.zeros((2, 3)))
    with pytest.raises(ShapeError):
        space.angle_errors(np.zeros((2, 6)), np.zeros((2, 5)))
    with pytest.raises(ShapeError):
        space.from_rotation_vectors(np.zeros((2, 3)), np.zeros((2, 4)))


def test_what_a_space_records_and_reads() -> None:
    pose, tool, position = PoseSpace("pose", 0.25), task_space("xyz+z", 0.25), task_space("zx")
    assert pose.record() == tool.record() == {"orientation_scale": 0.25} and position.record() == {}
    assert position.model_entries() == {} and position.difference({}) is None
    entries = pose.model_entries()
    assert set(entries) == {"orientation_scale", "task_reference"} and pose.difference(entries) is None
    other = task_space("pose", 0.3).model_entries()
    assert "orientation scale differs (the file's: 0.3 m/rad; the robot's: 0.25 m/rad)" in str(
        pose.difference(other)
    )
    turned = {**entries, "task_reference": pin.exp3(np.array([0.0, 0.0, 1e-6]))}
    assert "reference rotation R_ref" in str(pose.difference(turned))
    assert (pose.target_columns, pose.target_units) == (("x", "y", "z", "rx", "ry", "rz"), "[m], then [rad]")
    assert (position.target_columns, position.target_units) == (("z", "x"), "[m]")
    assert [s.evaluation_set for s in (pose, tool, position, task_space("xyz"))] == [
        "poses81",
        "poses81",
        None,
        "grid45",
    ]
    values = np.array([[0.1, 0.2, 0.3, 0.0, 0.5, 0.0]])
    assert (
        np.abs(pose.targets(values, "f.csv") - pose.from_rotation_vectors(values[:, :3], values[:, 3:])).max()
        == 0
    )
    with pytest.raises(ShapeError, match="f.csv has 6 columns; the robot's task axes zx need 2"):
        position.targets(values, "f.csv")
    assert position.targets(values[:, :2], "f.csv") is not None


def test_a_position_path_is_the_straight_line_bit_for_bit() -> None:
    rng = np.random.default_rng(4)
    start, end = rng.normal(size=3), rng.normal(size=3)
    frac = np.arange(1, 8)[:, None] / 7
    assert np.array_equal(task_space("xyz").path(start, end, 7), (1 - frac) * start + frac * end)
    pose = PoseSpace("pose")
    a, b = pose.vectors(rng.normal(size=(2, 3)), _rotations([0.4])[:2])
    steps, f = pose.path(a, b, 5), np.arange(1, 6)[:, None] / 5
    assert np.array_equal(steps[-1], b) and np.array_equal(steps[:, :3], (1 - f) * a[:3] + f * b[:3])
    # the orientation turns on SO(3): the rotations between the path's ends, evenly
    turns = [np.linalg.norm(pin.log3(r @ pose.rotations(a[None])[0].T)) for r in pose.rotations(steps)]
    assert np.abs(np.diff([0.0, *turns])).max() - np.abs(np.diff([0.0, *turns])).min() < 1e-9


class _Tilted(PoseSpace):
    """A kind of one's own for the registry's tests: a pose named ``"tilted"``."""

    name = "tilted"
    pattern = re.compile("tilted")
    syntax = "'tilted'"


def test_a_registered_kind_is_found_by_its_name() -> None:
    TASK_SPACES.register("tilted", _Tilted)
    try:
        space = task_space("tilted", 0.2)
        assert isinstance(space, _Tilted) and space.describe() == "tilted (tilted, s = 0.2 m/rad)"
        with pytest.raises(InvalidInput, match=r"task_axes must be .*'xyz\+z', or 'tilted', got 'q'"):
            task_space("q")
    finally:
        TASK_SPACES.unregister("tilted")
    TASK_SPACES.register("pose-again", type("PoseAgain", (PoseSpace,), {"name": "pose-again"}))
    try:
        with pytest.raises(InvalidInput, match="'pose' is a name of several task spaces: pose, pose-again"):
            task_space("pose")
    finally:
        TASK_SPACES.unregister("pose-again")
