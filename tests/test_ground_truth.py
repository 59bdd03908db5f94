"""Motor babbling, and the ground truth computed once: the cache returns the same bits, its key tells
robots, counts and seeds apart, a corrupt file is recomputed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gbds.analysis import ground_truth as gt
from gbds.analysis.ground_truth import TRUTH_SEED, ground_truth_cache, ground_truth_points, motor_babbling
from gbds.exceptions import InvalidInput, NonFiniteError
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from tests.conftest import DATA


class TwoLinkArm:
    """A vectorised planar 2-link arm (links 0.5 m and 0.3 m): reach is the annulus 0.2 m .. 0.8 m."""

    n_task = 2

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform([-np.pi, -np.pi], [np.pi, np.pi], size=(n, 2))

    def fk_batch(self, Q: np.ndarray) -> np.ndarray:
        elbow = 0.5 * np.column_stack([np.cos(Q[:, 0]), np.sin(Q[:, 0])])
        return elbow + 0.3 * np.column_stack([np.cos(Q.sum(axis=1)), np.sin(Q.sum(axis=1))])


# -- motor babbling ------------------------------------------------------------------------------------


def test_motor_babbling_two_link_arm() -> None:
    x = motor_babbling(TwoLinkArm(), 5000, rng=1, chunk=333)
    assert x.shape == (5000, 2)
    reach = np.linalg.norm(x, axis=1)
    assert reach.min() >= 0.2 - 1e-12
    assert reach.max() <= 0.8 + 1e-12
    # chunking does not change the samples, a seed reproduces them
    assert np.array_equal(x, motor_babbling(TwoLinkArm(), 5000, rng=np.random.default_rng(1), chunk=5000))
    assert not np.array_equal(x, motor_babbling(TwoLinkArm(), 5000, rng=2))


def test_motor_babbling_coman(coman: Robot) -> None:
    x = motor_babbling(coman, 2000, rng=0, chunk=300)
    expected = coman.fk_batch(coman.sample(2000, np.random.default_rng(0)))
    assert np.array_equal(x, expected)


def test_motor_babbling_errors() -> None:
    class Broken(TwoLinkArm):
        def fk_batch(self, Q: np.ndarray) -> np.ndarray:
            out = super().fk_batch(Q)
            out[0, 0] = np.nan
            return out

    with pytest.raises(NonFiniteError):
        motor_babbling(Broken(), 10)
    for bad in ({"n": 0}, {"n": 2.5}, {"chunk": 0}):
        with pytest.raises(InvalidInput):
            motor_babbling(TwoLinkArm(), **{"n": 10, **bad})  # type: ignore[arg-type]


# -- the cached ground truth -------------------------------------------------------------------------------


def test_cache_returns_the_motor_babbling_bits(planar20: Robot, tmp_path: Path) -> None:
    first = ground_truth_points(planar20, 3000, cache_dir=tmp_path)
    assert first.dtype == np.float64 and first.shape == (3000, 2)
    assert np.array_equal(first, motor_babbling(planar20, 3000, rng=TRUTH_SEED))
    files = list(tmp_path.glob("*.npy"))
    assert len(files) == 1
    stamp = files[0].stat().st_mtime_ns
    again = ground_truth_points(planar20, 3000, cache_dir=tmp_path)
    assert np.array_equal(again, first)
    assert files[0].stat().st_mtime_ns == stamp  # read, not rewritten
    assert np.array_equal(np.load(files[0]), first)


def test_cache_key_tells_seeds_counts_and_robots_apart(planar20: Robot, tmp_path: Path) -> None:
    planar_x = load_robot(DATA / "planar20.urdf", task_axes="x")
    calls = [(planar20, 1000, 1), (planar20, 1000, 2), (planar20, 1001, 1), (planar_x, 1000, 1)]
    for robot, n, seed in calls:
        points = ground_truth_points(robot, n, seed=seed, cache_dir=tmp_path)
        assert np.array_equal(points, motor_babbling(robot, n, rng=seed))
    assert len(list(tmp_path.glob("*.npy"))) == len(calls)
    keys = {gt.ground_truth_key(robot, n, seed) for robot, n, seed in calls}
    assert len(keys) == len(calls)
    assert gt.ground_truth_key(planar20, 1000, 1) == gt.ground_truth_key(
        load_robot(DATA / "planar20.urdf", task_axes="xy"), 1000, 1
    )  # the same robot loaded again: the same key


def test_corrupt_cache_file_is_recomputed(planar20: Robot, tmp_path: Path) -> None:
    expected = motor_babbling(planar20, 500, rng=TRUTH_SEED)
    ground_truth_points(planar20, 500, cache_dir=tmp_path)
    (path,) = tmp_path.glob("*.npy")
    for corrupt in (b"not a numpy file", path.read_bytes()[:100], b""):
        path.write_bytes(corrupt)
        assert np.array_equal(ground_truth_points(planar20, 500, cache_dir=tmp_path), expected)
        assert np.array_equal(np.load(path), expected)  # and written again
    np.save(path, expected.astype(np.float32))  # the wrong dtype: recomputed too
    assert np.array_equal(ground_truth_points(planar20, 500, cache_dir=tmp_path), expected)
    np.savez(path.with_suffix(""), expected)  # a zip archive under the name: recomputed
    path.with_suffix(".npz").replace(path)
    assert np.array_equal(ground_truth_points(planar20, 500, cache_dir=tmp_path), expected)


def test_cache_folder_from_the_environment(
    planar20: Robot, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(gt.CACHE_ENV, str(tmp_path / "gbds"))
    assert ground_truth_cache() == tmp_path / "gbds" / "ground_truth"
    assert ground_truth_cache(tmp_path / "elsewhere") == tmp_path / "elsewhere"
    ground_truth_points(planar20, 200)
    assert len(list((tmp_path / "gbds" / "ground_truth").glob("*.npy"))) == 1
    monkeypatch.delenv(gt.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert ground_truth_cache() == tmp_path / "xdg" / "gbds" / "ground_truth"


def test_unwritable_cache_still_gives_the_points(planar20: Robot, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a folder")
    points = ground_truth_points(planar20, 300, cache_dir=blocker / "cache")
    assert np.array_equal(points, motor_babbling(planar20, 300, rng=TRUTH_SEED))


def test_ground_truth_points_errors(planar20: Robot, tmp_path: Path) -> None:
    for bad in ({"n": 0}, {"n": 2.5}, {"seed": -1}):
        with pytest.raises(InvalidInput):
            ground_truth_points(planar20, **{"n": 10, "cache_dir": tmp_path, **bad})  # type: ignore[arg-type]


def test_with_collision_checks_only_the_free_configurations_are_kept(tmp_path: Path) -> None:
    """The two-link arm's ball (radius 0.05 m, its centre the end-effector) against a wall at y = 0.6 m:
    the free workspace is the reachable one below y = 0.55 m, and it is cached apart from the full one."""
    from gbds.robot.collision_coal import CoalBackend
    from gbds.robot.obstacles import load_obstacles

    arm = load_robot(DATA / "two_link_arm.urdf", task_axes="xy", home=[0.0, 0.0])
    checker = CoalBackend(arm, "all", load_obstacles(DATA / "obstacles_wall.json"), samples=0)
    every = motor_babbling(arm, 4000, rng=1)
    free = motor_babbling(arm, 4000, rng=1, chunk=700, checker=checker)
    assert np.array_equal(free, every[every[:, 1] < 0.55]) and 0 < len(free) < len(every)
    cached = ground_truth_points(arm, 4000, seed=1, cache_dir=tmp_path, checker=checker)
    assert np.array_equal(cached, free)
    assert np.array_equal(ground_truth_points(arm, 4000, seed=1, cache_dir=tmp_path), every)
    assert len(list(tmp_path.glob("*.npy"))) == 2
    assert np.array_equal(ground_truth_points(arm, 4000, seed=1, cache_dir=tmp_path, checker=checker), free)
