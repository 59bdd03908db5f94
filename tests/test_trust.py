"""MapTrust: the expected map-alone error of a target, from the errors of the run's prototypes near it,
calibrated on held-back samples; in IKSolution, LearnedIK and model files."""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np
import pytest

from gbds.exceptions import InvalidInput, ModelFileError
from gbds.ik import model_file
from gbds.ik.model_file import read_parts, write_model
from gbds.ik.solver import LearnedIK
from gbds.ik.trust import CALIBRATION_SAMPLES, DEFAULT_TRUST_TOL, MapTrust, held_back
from gbds.runs.config import RunConfig
from gbds.runs.folder import RunFolder
from gbds.runs.run import explore
from tests.conftest import DATA
from tests.pose_ik import near_home, pose_ik


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("trust") / "planar20"
    robot = {"spec": str(DATA / "planar20.urdf"), "task_axes": "xy"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # planar20's straight home posture is singular
        explore(RunConfig(robot=robot, method="ds", samples=4000, eval_every=4000, seed=2), out=out)
    return out


@pytest.fixture(scope="module")
def ik(run_dir: Path) -> LearnedIK:
    return LearnedIK.from_run(run_dir)


@pytest.fixture(scope="module")
def pose() -> LearnedIK:
    ik = pose_ik()
    held = ik.robot.fk_batch(near_home(ik.robot, 300, 7))
    trust = MapTrust.measure(ik.robot, ik.learner, held)
    return LearnedIK(ik.robot, ik.learner, ik.region, trust=trust)


def by_hand(ik: LearnedIK, X: np.ndarray) -> np.ndarray:
    """The module's formula in numpy: the nearest prototype by brute force, its error plus the distance,
    through the knots (linear, flat below, slope 1 above)."""
    assert ik.trust is not None
    C = np.asarray(ik.learner.centres)
    d = np.linalg.norm(X[:, None, :] - C[None], axis=2)
    p = d.argmin(axis=1)
    s = ik.trust.residuals[p] + d[np.arange(len(X)), p]
    score, value = ik.trust.knots
    return np.where(s > score[-1], value[-1] + s - score[-1], np.interp(s, score, value))


@pytest.mark.parametrize("which", ["planar", "pose"])
def test_the_expected_error_is_the_calibrated_score_of_the_nearest_prototype(
    ik: LearnedIK, pose: LearnedIK, which: str
) -> None:
    solver = ik if which == "planar" else pose
    robot = solver.robot
    X = robot.fk_batch(robot.sample(200, 3) if which == "planar" else near_home(robot, 200, 3))
    X[:20, :2] += 0.5  # some far from the data, beyond the last knot
    np.testing.assert_allclose(solver.expected_error(X), by_hand(solver, X), rtol=1e-12, atol=1e-12)


def test_measured_errors_and_knots(run_dir: Path, ik: LearnedIK) -> None:
    trust = ik.trust
    assert trust is not None and trust.residuals.shape == (ik.learner.n_prototypes,)
    robot = ik.robot
    C = np.asarray(ik.learner.centres)
    offsets = ik.learner.state()["offsets"]
    np.testing.assert_allclose(
        trust.residuals, np.linalg.norm(robot.fk_batch(robot.clip(offsets)) - C, axis=1)
    )
    assert (np.diff(trust.knots, axis=1) >= 0).all() and trust.knots.shape == (2, 50)
    # calibrated on the held-back samples: their mean expected error is their mean map-alone error
    # (measured: 0.0949 against 0.0954 m)
    with RunFolder.open(run_dir) as run:
        x = run.samples()["x"]
    held = x[held_back(len(x))].astype(np.float64)
    actual = np.linalg.norm(robot.fk_batch(robot.clip(ik.learner.predict_batch(held))) - held, axis=1)
    assert ik.expected_error(held).mean() == pytest.approx(actual.mean(), rel=0.15)
    # the calibration's reach: all but the held-back samples' worst 1% lie within it
    assert 0.98 <= (ik.expected_error(held) <= trust.reach).mean() < 1.0


def test_held_back_samples_spread_over_the_run() -> None:
    assert held_back(0).size == 0 and held_back(5).tolist() == [0, 1, 2, 3, 4]
    big = held_back(10**6)
    assert big.size == CALIBRATION_SAMPLES and big[0] == 0 and big[-1] == 10**6 - 1
    assert np.ptp(np.diff(big)) <= 1


def test_it_tells_good_answers_from_bad(ik: LearnedIK) -> None:
    robot = ik.robot
    X = robot.fk_batch(robot.sample(2000, 11))
    error = np.linalg.norm(ik.solve(X).position - X, axis=1)
    expected = ik.expected_error(X)
    untrusted = expected > np.quantile(expected, 0.8)
    worse = np.median(error[untrusted])
    # measured (planar20, 4000 samples): 6.7x, and 0.6% of the trusted worse than the untrusted median
    assert worse >= 3 * np.median(error[~untrusted])
    assert (error[~untrusted] > worse).mean() <= 0.2
    far = X + 5.0
    assert (ik.expected_error(far) > expected.max()).all()
    assert not ik.trusted(far).any() and ik.trusted(far[0]) is False


def test_answers_carry_their_expected_error(ik: LearnedIK) -> None:
    X = ik.robot.fk_batch(ik.robot.sample(6, 5))
    expected = ik.expected_error(X)
    for refine in ("none", "feedback", "jacobian"):
        batch = ik.solve(X, refine=refine)
        assert np.array_equal(batch.expected_error, expected)
        one = ik.solve(X[0], refine=refine)
        assert type(one.expected_error) is float and one.expected_error == expected[0]
    assert np.array_equal(ik.solve_path(X).expected_error, expected)
    assert np.array_equal(ik.trusted(X, tol=0.01), expected <= 0.01)
    assert np.array_equal(ik.trusted(X), expected <= DEFAULT_TRUST_TOL)
    with pytest.raises(InvalidInput, match="tol"):
        ik.trusted(X, tol=0.0)


def test_without_a_trust_answers_carry_none(ik: LearnedIK) -> None:
    bare = LearnedIK(ik.robot, ik.learner, ik.region)
    X = ik.robot.fk_batch(ik.robot.sample(3, 1))
    assert bare.solve(X).expected_error is None and bare.solve(X[0]).expected_error is None
    assert bare.expected_error(X) is None
    with pytest.raises(InvalidInput, match="no trust"):
        bare.trusted(X)


def _entries(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as archive:
        return {name: archive[name] for name in archive.files}


def _resealed(path: Path, entries: dict[str, np.ndarray]) -> Path:
    entries = {k: v for k, v in entries.items() if k != "sha256"}
    entries["sha256"] = np.array(model_file._digest(entries))
    buf = io.BytesIO()
    np.savez(buf, **entries)  # type: ignore[arg-type]
    path.write_bytes(buf.getvalue())
    return path


def test_model_files_keep_the_trust(ik: LearnedIK, pose: LearnedIK, tmp_path: Path) -> None:
    for name, solver in (("planar", ik), ("pose", pose)):
        path = write_model(tmp_path / f"{name}.npz", solver)
        again = LearnedIK.from_file(path)
        assert again.trust is not None and solver.trust is not None
        assert np.array_equal(again.trust.residuals, solver.trust.residuals)
        assert np.array_equal(again.trust.knots, solver.trust.knots)
        X = solver.robot.fk_batch(solver.robot.sample(20, 2))
        assert np.array_equal(again.expected_error(X), solver.expected_error(X))


def test_an_older_file_loads_without_a_trust(ik: LearnedIK, tmp_path: Path) -> None:
    entries = _entries(write_model(tmp_path / "m.npz", ik))
    older = _resealed(
        tmp_path / "older.npz", {k: v for k, v in entries.items() if not k.startswith("trust.")}
    )
    assert (
        read_parts(older).trust is None
        and LearnedIK.from_file(older).solve(ik.robot.home_position).expected_error is None
    )


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda e: e.update({"trust.residuals": e["trust.residuals"][:-1]}), "errors for"),
        (lambda e: e.update({"trust.knots": e["trust.knots"][:, ::-1].copy()}), "non-decreasing"),
        (lambda e: e.update({"trust.residuals": e["trust.residuals"].astype(np.int64)}), "mistyped"),
    ],
)
def test_a_file_with_a_bad_trust_is_refused(
    ik: LearnedIK, tmp_path: Path, change: object, message: str
) -> None:
    entries = _entries(write_model(tmp_path / "m.npz", ik))
    change(entries)  # type: ignore[operator]
    with pytest.raises(ModelFileError, match=message):
        read_parts(_resealed(tmp_path / "bad.npz", entries))


def test_bad_trust_arrays_are_refused() -> None:
    with pytest.raises(InvalidInput, match="residuals"):
        MapTrust([0.1, -0.1], [[0.0], [0.0]])
    with pytest.raises(InvalidInput, match="knots"):
        MapTrust([0.1], [[0.0, 1.0]])
    with pytest.raises(InvalidInput, match="non-decreasing"):
        MapTrust([0.1], [[0.0, 1.0], [0.5, 0.1]])
