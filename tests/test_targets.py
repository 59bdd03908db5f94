"""Target sets: the paper's grids around the home position, files, paths."""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pytest

from gbds import GbdsError, InvalidInput, NonFiniteError, ShapeError, TargetSetNotFound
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
    with pytest.raises(InvalidInput, match=r"line 2, column 1: .foo. is not a number"):
        load_targets(tmp_path / "bad.csv", HOME, 2)
    with pytest.raises(TargetSetNotFound, match="grid45"):
        load_targets("grid54", HOME, 3)


def test_path_excludes_start_includes_end() -> None:
    p = path([0, 0, 0], [1, 2, 3], 4)
    assert p.shape == (4, 3)
    assert np.allclose(p[0], [0.25, 0.5, 0.75])
    assert np.array_equal(p[-1], [1, 2, 3])


CSV_ERRORS = [
    ("empty.csv", "", "empty.csv is empty"),
    ("blank.csv", "\n  \n# a comment\n", "blank.csv is empty"),
    ("header.csv", "x,y,z\n", r"header.csv holds a header line \(x,y,z\) but no targets"),
    ("ragged.csv", "x,y,z\n0.3,0,0.5\n0.3,0,0.5\n0.3,0\n", "ragged.csv: line 4 has 2 columns, line 2 has 3"),
    ("text.csv", "0.3,0,0.5\n\n0.3,abc,0.5\n", "text.csv: line 3, column 2: 'abc' is not a number"),
    ("nan.csv", "x,y,z\n0.3,0,0.5\n0.3,0,0.6\n\n0.3,nan,0.5\n", "nan.csv: line 5, column 2 holds NaN"),
    ("inf.csv", "0.3,0,-inf\n", "inf.csv: line 1, column 3 holds -inf"),
    ("empty_cell.csv", "0.3,,0.5\n", "line 1, column 2 is empty"),
    ("comma.csv", "0,3;0;0,5\n", r"'0,3' is not a number \(write decimals with a point\)"),
    ("two.csv", "0.3,0\n0.2,0.1\n", "two.csv has 2 columns; the robot's task axes xyz need 3"),
]


@pytest.mark.parametrize(("name", "text", "message"), CSV_ERRORS)
def test_csv_errors_name_file_line_and_column(tmp_path: Path, name: str, text: str, message: str) -> None:
    (tmp_path / name).write_text(text)
    with pytest.raises(InvalidInput, match=message) as info:
        load_targets(tmp_path / name, HOME, 3, task_axes="xyz")
    assert "\n" not in str(info.value)
    assert str(tmp_path / name) in str(info.value)


def test_files_as_users_write_them(tmp_path: Path) -> None:
    X = np.array([[0.3, 0.0, 0.5], [0.3, 0.1, -0.5]])
    for name, text in [
        ("semicolons.csv", "x;y;z\n0.3;0;0.5\n0.3;0.1;-0.5\n"),
        ("tabs.tsv", "0.3\t0\t0.5\n0.3\t0.1\t-0.5\n"),
        ("spaces.txt", "# x y z\n 0.3  0  0.5\n0.3 0.1 -0.5\n"),
        ("excel.csv", '\ufeff"x","y","z"\r\n"0.3","0","0.5"\r\n0.3,0.1,-0.5,\r\n'),
    ]:
        (tmp_path / name).write_text(text, encoding="utf-8")
        assert np.array_equal(load_targets(tmp_path / name, HOME, 3), X), name
    assert np.array_equal(load_targets(str(tmp_path / "semicolons.csv"), HOME, 3), X)


def test_missing_files_and_unknown_names(tmp_path: Path) -> None:
    with pytest.raises(InvalidInput, match="targets file not found: missing.csv"):
        load_targets("missing.csv", HOME, 3)
    with pytest.raises(InvalidInput, match="targets file not found: some/targets"):
        load_targets("some/targets", HOME, 3)
    with pytest.raises(InvalidInput, match="is a folder"):
        load_targets(tmp_path, HOME, 3)
    with pytest.raises(TargetSetNotFound, match="unknown target set 'grid54'"):
        load_targets("grid54", HOME, 3)


def test_bad_npy_files(tmp_path: Path) -> None:
    np.save(tmp_path / "objects.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    np.save(tmp_path / "text.npy", np.array([["a", "b", "c"]]))
    np.save(tmp_path / "flat.npy", np.zeros(3))
    np.save(tmp_path / "none.npy", np.zeros((0, 3)))
    np.save(tmp_path / "nan.npy", np.array([[0, 0, 0], [0, np.nan, 0]]))
    (tmp_path / "fake.npy").write_text("0.3,0,0.5\n")
    (tmp_path / "cut.npy").write_bytes((tmp_path / "nan.npy").read_bytes()[:100])
    np.savez(tmp_path / "archive.npz", a=np.zeros((2, 3)))
    for name, message in [
        ("objects.npy", "holds Python objects, not numbers"),
        ("text.npy", "holds text"),
        ("flat.npy", r"holds an array of shape \(3,\): targets are \(N, k\)"),
        ("none.npy", "holds no targets"),
        ("nan.npy", r"row 2 \(of 2\) holds NaN"),
        ("fake.npy", "is not a .npy array file"),
        ("cut.npy", "damaged"),
        ("archive.npz", r"is a zip \(.npz\) archive"),
    ]:
        with pytest.raises(InvalidInput, match=message) as info:
            load_targets(tmp_path / name, HOME, 3)
        text = str(info.value)
        assert str(tmp_path / name) in text and "pickle" not in text and "\n" not in text, text


def test_random_bytes_raise_only_gbds_errors(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    alphabet = np.frombuffer(b'0123456789.,;-eE+naif \t\n\r"#x', dtype=np.uint8)
    for i in range(300):
        size = int(rng.integers(0, 200))
        data = rng.integers(0, 256, size, dtype=np.uint8) if i % 2 else rng.choice(alphabet, size)
        for suffix in (".csv", ".npy"):
            path = tmp_path / f"r{i}{suffix}"
            path.write_bytes((b"\x93NUMPY" if i % 4 == 1 and suffix == ".npy" else b"") + data.tobytes())
            with contextlib.suppress(GbdsError):  # anything else fails the test
                load_targets(path, HOME, 3)
