"""Figures of a run folder as PNG files (matplotlib's Agg renderer, no display needed).

``learning_curve.png``: reaching error [m] against samples, from the run's learning curve (mean,
median and max on the first target set, the mean on any further set); for a task space with orientation
the angle error [deg] in a second panel. ``workspace.png``: the discovered end-effector positions (of a
task space with orientation, the position part) projected on the planes of the task axes (x-y, x-z, y-z),
coloured by sample index, Goal Babbling's targets on top and an optional ground-truth workspace in grey
behind.
"""

from __future__ import annotations

import io
import logging
import math
from collections.abc import Sequence
from itertools import combinations
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gbds._io import atomic_write_bytes
from gbds._typing import FloatArray
from gbds.exceptions import RunError, ShapeError
from gbds.robot.task_spaces import task_space
from gbds.runs.config import RunConfig
from gbds.runs.copies import training_targets
from gbds.runs.folder import RunFolder

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["MAX_SCATTER", "new_figure", "plot_learning_curve", "plot_run", "plot_workspace", "save_figure"]

_log = logging.getLogger(__name__)
MAX_SCATTER = 200_000
"""Points drawn per scatter at most: more only slows the drawing down (every ceil(N / this)-th sample)."""


def new_figure(
    width: float, height: float, layout: Literal["constrained", "tight"] = "constrained"
) -> Figure:
    """A figure of its own, drawn by the Agg renderer: no pyplot, no global state, no display needed.

    Args:
        width: its width [inch].
        height: its height [inch].
        layout: matplotlib's layout engine: "constrained" or "tight".

    Returns:
        The empty figure.
    """
    # imported here: matplotlib takes 0.7 s to import, a quarter of every gbds command's start
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout=layout)


def save_figure(fig: Figure, path: Path, dpi: int) -> Path:
    """Render a figure to a PNG file, written atomically.

    Args:
        fig: the figure (from :func:`new_figure`).
        path: the PNG file to (over)write.
        dpi: its resolution [dots per inch].

    Returns:
        ``path``.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    try:
        atomic_write_bytes(path, buf.getvalue())
    except OSError as exc:
        raise RunError(f"cannot write {path}: {exc}") from None
    return path


def plot_learning_curve(
    evaluations: Sequence[dict[str, Any]], path: Path, title: str = "", dpi: int = 120
) -> Path:
    """The learning curve: the reaching error (log scale) against samples; for a task space with
    orientation a second panel below, the angle error [deg].

    Args:
        evaluations: evaluation entries ``{"samples": N, "mean_error_m": e, "median_error_m": ...,
            "max_error_m": ..., "SET.mean_error_m": ...}`` (errors [m]), as in ``metrics.json``; with
            orientation also ``mean_angle_error_deg``, ... (and ``SET.mean_angle_error_deg``) [deg].
        path: the PNG file to write.
        title: the figure's title (default "learning curve").
        dpi: the resolution [dots per inch].

    Returns:
        ``path``.
    """
    entries = sorted((e for e in evaluations if "mean_error_m" in e), key=lambda e: e["samples"])
    if not entries:
        raise RunError("no evaluation holds mean_error_m: nothing to plot")
    panels = [("error_m", "reaching error [m]")]
    if any("mean_angle_error_deg" in e for e in entries):
        panels.append(("angle_error_deg", "angle error [deg]"))
    fig = new_figure(7, 4.5 if len(panels) == 1 else 7.5)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (unit, label) in zip(axes, panels, strict=True):
        _curve_panel(ax, entries, unit)
        ax.set_ylabel(label)
    axes[-1].set_xlabel("samples")
    fig.suptitle(title or "learning curve")
    return save_figure(fig, path, dpi)


def _curve_panel(ax: Any, entries: Sequence[dict[str, Any]], unit: str) -> None:
    """One panel of the learning curve: the entries' ``mean_``, ``median_``, ``max_`` + ``unit`` of the
    first set, and ``SET.mean_`` + ``unit`` of the others (log scale when all are positive)."""
    n = np.array([e["samples"] for e in entries], dtype=np.float64)
    for stat, style in (
        ("mean", {"lw": 2.0, "marker": "o", "ms": 3}),
        ("median", {"lw": 1.2}),
        ("max", {"lw": 1.0, "ls": "--"}),
    ):
        key = f"{stat}_{unit}"
        if all(key in e for e in entries):
            ax.plot(n, [e[key] for e in entries], label=stat, **style)
    suffix = f".mean_{unit}"
    others = sorted({k.removesuffix(suffix) for e in entries for k in e if k.endswith(suffix)})
    for name in others:
        xs = [(e["samples"], e[f"{name}{suffix}"]) for e in entries if f"{name}{suffix}" in e]
        ax.plot(*zip(*xs, strict=True), lw=1.2, ls=":", marker=".", label=f"mean, {name}")
    values = [e[k] for e in entries for k in e if k.endswith(unit)]
    if values and min(values) > 0:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend()


def plot_workspace(
    x: ArrayLike,
    path: Path,
    task_axes: str = "xyz",
    ground_truth: ArrayLike | None = None,
    targets: ArrayLike | None = None,
    title: str = "",
    dpi: int = 120,
) -> Path:
    """Scatter plots of discovered positions on every plane of two task axes, coloured by sample index.

    One panel per pair of axes; for a single axis, x against the sample index. At most
    :data:`MAX_SCATTER` points are drawn per scatter (every ceil(N / MAX_SCATTER)-th).

    Args:
        x: the positions (N, k) [m], N >= 1.
        path: the PNG file to write.
        task_axes: the names of the k task axes, e.g. "xyz".
        ground_truth: workspace points (M, k) [m] or a mesh (its vertices), drawn in grey behind.
        targets: Goal Babbling's targets x* (T, k) [m], drawn as red crosses.
        title: the figure's title (default: the number of samples).
        dpi: the resolution [dots per inch].

    Returns:
        ``path``.
    """
    X = np.asarray(x, dtype=np.float64)
    k = len(task_axes)
    if X.ndim != 2 or X.shape[1] != k or len(X) == 0:
        raise ShapeError(f"positions must have shape (N, {k}) with N >= 1, got {X.shape}")
    extra = {
        name: _points(v, k, name)
        for name, v in (("ground truth", ground_truth), ("targets", targets))
        if v is not None
    }
    step = max(1, math.ceil(len(X) / MAX_SCATTER))
    index = np.arange(0, len(X), step)
    pairs = list(combinations(range(k), 2)) or [(-1, 0)]
    fig = new_figure(5.2 * len(pairs) + 1.0, 5.0)
    axes = fig.subplots(1, len(pairs), squeeze=False)[0]
    scatters = []
    for ax, (i, j) in zip(axes, pairs, strict=True):
        if "ground truth" in extra:
            g = extra["ground truth"]
            g = g[:: max(1, math.ceil(len(g) / MAX_SCATTER))]
            ax.scatter(*_coords(g, i, j), s=1, c="0.75", linewidths=0, rasterized=True, label="ground truth")
        scatters.append(
            ax.scatter(
                *_coords(X[index], i, j, index),
                s=2,
                c=index,
                cmap="viridis",
                vmin=0,
                vmax=max(len(X) - 1, 1),
                linewidths=0,
                rasterized=True,
            )
        )
        if "targets" in extra and i >= 0:
            ax.scatter(
                *_coords(extra["targets"], i, j),
                s=30,
                marker="x",
                c="tab:red",
                linewidths=1.2,
                label="targets",
            )
        ax.set_xlabel("sample" if i < 0 else f"{task_axes[i]} [m]")
        ax.set_ylabel(f"{task_axes[j]} [m]")
        if i >= 0:
            ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize="small", markerscale=3)
    fig.colorbar(scatters[0], ax=list(axes), label="sample", shrink=0.9)
    fig.suptitle(title or f"discovered workspace ({len(X)} samples)")
    return save_figure(fig, path, dpi)


def _coords(P: FloatArray, i: int, j: int, rows: NDArray[Any] | None = None) -> tuple[Any, Any]:
    """Horizontal and vertical coordinates of points P on the plane of axes i, j (i < 0: the sample index)."""
    if i >= 0:
        return P[:, i], P[:, j]
    return (np.arange(len(P)) if rows is None else rows), P[:, j]


def _points(value: Any, k: int, name: str) -> FloatArray:
    """``value`` (points, or a mesh: its vertices) as an (M, k) float64 array."""
    vertices = getattr(value, "vertices", None)  # a trimesh.Trimesh: its vertices
    P = np.asarray(value if vertices is None else vertices, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != k:
        raise ShapeError(f"{name} must have shape (M, {k}), got {P.shape}")
    return P


def plot_run(
    run_dir: str | Path,
    out_dir: str | Path | None = None,
    ground_truth: ArrayLike | None = None,
    dpi: int = 120,
) -> list[Path]:
    """Write a run's figures: ``learning_curve.png`` and ``workspace.png``.

    The learning curve needs evaluations in ``metrics.json``; without any it is skipped, with a warning
    logged.

    Args:
        run_dir: the run folder.
        out_dir: where to write (default ``RUN_DIR/plots``, created).
        ground_truth: workspace points (M, k) [m] or a ``trimesh.Trimesh``, drawn in grey behind.
        dpi: the resolution [dots per inch].

    Returns:
        The PNG files written.
    """
    run = RunFolder.open(run_dir)
    out = Path(out_dir) if out_dir is not None else run.path / "plots"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunError(f"cannot create {out}: {exc}") from None
    name = f"{run.path.name} ({RunConfig.from_json(run.config, run.path / 'config.json').explorer['method']})"
    written = []
    evaluations = [e for e in run.metrics().get("evaluations", []) if "mean_error_m" in e]
    if evaluations:
        written.append(
            plot_learning_curve(evaluations, out / "learning_curve.png", f"learning curve: {name}", dpi)
        )
    else:
        _log.warning("%s: no evaluations in metrics.json; learning curve skipped", run.path)
    samples = run.samples()
    robot = run.config.get("robot")
    task_axes = robot.get("task_axes", "xyz") if isinstance(robot, dict) else "xyz"
    x = samples["x"]
    targets = training_targets(run)  # the explorer's record, else the run's copy of its targets file
    space = task_space(task_axes)
    n = len(space.position_index)  # the positions (of poses too): the first coordinates of (k,)
    task_axes, x = space.position_axes, x[:, :n]
    targets = targets[:, :n] if targets is not None else None
    written.append(
        plot_workspace(
            x,
            out / "workspace.png",
            task_axes,
            ground_truth=ground_truth,
            targets=targets,
            title=f"discovered workspace: {name}, {len(x)} samples",
            dpi=dpi,
        )
    )
    return written
