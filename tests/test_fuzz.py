"""Property-based tests: random bytes and numbers given to the readers users feed (targets CSVs, URDFs, run
folders, the CLI's numeric options) give a result or a GbdsError, never another exception."""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gbds
from gbds.analysis.report import evaluate_run
from gbds.cli.commands import _explore_config
from gbds.cli.main import build_parser

DATA = Path(__file__).parent / "data"
FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fuzz") / "run"
    gbds.explore(gbds.RunConfig(samples=300, eval_every=100, checkpoint_every=100), out=out)
    return out


@FUZZ
@given(data=st.binary(max_size=400))
def test_targets_reader_takes_any_bytes(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "targets.csv"
    path.write_bytes(data)
    try:
        targets = gbds.load_targets(path, np.zeros(3), 3)
    except gbds.GbdsError as exc:
        assert str(exc).strip()
    else:
        assert targets.ndim == 2 and targets.shape[1] == 3 and np.isfinite(targets).all()


@FUZZ
@given(rows=st.lists(st.lists(st.one_of(st.floats(), st.text(max_size=4)), max_size=4), max_size=6))
def test_targets_reader_takes_any_table(tmp_path: Path, rows: list[list[float | str]]) -> None:
    path = tmp_path / "targets.csv"
    path.write_text("\n".join(",".join(str(v) for v in row) for row in rows))
    try:
        gbds.load_targets(path, np.zeros(3), 3)
    except gbds.GbdsError as exc:
        assert str(exc).strip()


VALID_URDF = (DATA / "planar20.urdf").read_text()


@FUZZ
@given(cut=st.integers(0, len(VALID_URDF)), junk=st.binary(max_size=40))
def test_urdf_loader_takes_broken_files(tmp_path: Path, cut: int, junk: bytes) -> None:
    path = tmp_path / "arm.urdf"
    path.write_bytes(VALID_URDF[:cut].encode() + junk)
    try:
        gbds.load_robot(path, task_axes="xy")
    except gbds.GbdsError as exc:
        assert str(exc).strip()


RUN_FILES = ["config.json", "progress.json", "metrics.json", "chunk", "checkpoint"]


@FUZZ
@given(
    which=st.sampled_from(RUN_FILES),
    data=st.one_of(
        st.binary(max_size=200),
        st.builds(
            json.dumps,
            st.recursive(
                st.one_of(
                    st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False), st.text(max_size=5)
                ),
                lambda inner: st.one_of(
                    st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=8), inner, max_size=3)
                ),
                max_leaves=6,
            ),
        ).map(str.encode),
    ),
)
def test_run_folder_readers_take_any_file(tmp_path: Path, small_run: Path, which: str, data: bytes) -> None:
    run_dir = tmp_path / "run"
    shutil.rmtree(run_dir, ignore_errors=True)
    shutil.copytree(small_run, run_dir)
    if which == "chunk":
        target = sorted((run_dir / "samples").glob("*.npz"))[0]
    elif which == "checkpoint":
        target = sorted((run_dir / "checkpoints").glob("*.npz"))[-1]
    else:
        target = run_dir / which
    target.write_bytes(data)
    try:
        run = gbds.RunFolder.open(run_dir)
        run.samples()
        run.checkpoint()
        evaluate_run(run_dir, workspace=False)
    except gbds.GbdsError as exc:
        assert str(exc).strip()


NUMERIC_OPTIONS = [
    "--samples",
    "--seed",
    "--eval-every",
    "--checkpoint-every",
    "--radius",
    "--steps",
    "--keep",
]


@FUZZ
@given(
    option=st.sampled_from(NUMERIC_OPTIONS),
    value=st.one_of(st.text(max_size=8), st.floats().map(repr), st.integers(-(10**15), 10**15).map(str)),
)
def test_numeric_options_take_anything(option: str, value: str) -> None:
    """Whatever is typed, the options become a valid config or one error line (argparse exits 2)."""
    argv = ["explore", "coman", f"{option}={value}"]
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            args = build_parser().parse_args(argv)
            config = _explore_config(args)
        except SystemExit as exc:
            assert exc.code == 2 and "error" in err.getvalue()
            return
        except gbds.GbdsError as exc:
            assert str(exc).strip()
            return
    assert isinstance(config, gbds.RunConfig)
