"""Target sets: the paper's grids around the home position, files, paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gbds import InvalidInput, NonFiniteError, ShapeError, TargetSetNotFound
from gbds.exploration.targets import NAMED_SETS, grid, load_targets, path, target_set

HOME = np.array([0.087, -0.182, 0.527])


def test_grid45_layout() -> None:
    X = target_set("grid45", HOME)
    assert X.shape == (45, 3)
    planes = np.unique(np.round(X[:, 0] - HOME[0], 9))
    assert np.allclose(planes, [-0.3, 0.0, 0.3])
    for dx in planes:
        plane = X[np.isclose(X[:, 0] - HOME[0], dx)]
        assert len(plane) == 15
        assert np.allclose(np.unique(np.round(plane[:, 2] - HOME[2], 9)), [-0.1, -0.05, 0, 0.05, 0.1])
        assert np.allclose(np.diff(np.unique(np.round(plane[:, 1], 9))), 0.05)
    assert np.allclose(X.mean(axis=0), HOME)


@pytest.mark.parametrize(("name", "dx"), [("front1", 1), ("front05", 0.5), ("coronal", 0), ("behind1", -1)])
def test_table2_grids(name: str, dx: float) -> None:
    X = target_set(name, HOME)
    assert X.shape == (25, 3)
    assert np.allclose(X[:, 0], HOME[0] + dx)
    assert np.ptp(X[:, 1]) == pytest.approx(0.4)


def test_every_named_set_loads() -> None:
    for name in NAMED_SETS:
        assert load_targets(name, HOME, 3).shape[1] == 3


def test_files(tmp_path: Path) -> None:
    X = grid([0.1, 0.2], 0.05, (3, 2))
    np.save(tmp_path / "t.npy", X)
    assert np.array_equal(load_targets(tmp_path / "t.npy", HOME, 2), X)
    (tmp_path / "h.csv").write_text("x,y\n" + "\n".join(f"{a},{b}" for a, b in X))
    assert np.allclose(load_targets(tmp_path / "h.csv", HOME, 2), X)
    (tmp_path / "n.csv").write_text("\n".join(f"{a},{b}" for a, b in X))
    assert np.allclose(load_targets(tmp_path / "n.csv", HOME, 2), X)
    with pytest.raises(ShapeError):
        load_targets(tmp_path / "n.csv", HOME, 3)
    (tmp_path / "nan.csv").write_text("0.1,nan\n")
    with pytest.raises(NonFiniteError):
        load_targets(tmp_path / "nan.csv", HOME, 2)
    (tmp_path / "bad.csv").write_text("0.1,0.2\nfoo,bar\n")
    with pytest.raises(InvalidInput, match="numbers"):
        load_targets(tmp_path / "bad.csv", HOME, 2)
    with pytest.raises(TargetSetNotFound, match="grid45"):
        load_targets("grid54", HOME, 3)


def test_path_excludes_start_includes_end() -> None:
    p = path([0, 0, 0], [1, 2, 3], 4)
    assert p.shape == (4, 3)
    assert np.allclose(p[0], [0.25, 0.5, 0.75])
    assert np.array_equal(p[-1], [1, 2, 3])
