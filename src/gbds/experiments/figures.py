"""The figures of a reproduction (PNG): Fig. 2a's learning curve, the discovered workspace against the
ground truth, and active against random Direction Sampling. Drawn without pyplot (see
:func:`gbds.analysis.plots.new_figure`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gbds._typing import FloatArray
from gbds.analysis.plots import MAX_SCATTER, new_figure, save_figure
from gbds.experiments.sweep import JobResult
from gbds.runs.folder import RunFolder

__all__ = ["plot_active", "plot_fig2a", "plot_truth_and_discovered"]


def plot_active(path: Path, budgets: Sequence[int], table: Mapping[str, Any]) -> Path:
    """Coverage and grid45 error of random and active Direction Sampling by budget, mean ± std.

    Args:
        path: the PNG file to write.
        budgets: the sample budgets, in order.
        table: by measure key ("coverage", "grid45.mean_error_m" [m]), by budget (as a string), by
            method ("random", "active"): (mean, std) over seeds.

    Returns:
        ``path``.
    """
    fig = new_figure(9, 3.6, layout="tight")
    axes = fig.subplots(1, 2)
    for ax, key, label, scale in (
        (axes[0], "coverage", "coverage of the ground truth's voxels [%]", 100.0),
        (axes[1], "grid45.mean_error_m", "grid45 mean error [m]", 1.0),
    ):
        for method, color in (("random", "C0"), ("active", "C3")):
            m = np.array([table[key][str(n)][method][0] for n in budgets]) * scale
            s = np.array([table[key][str(n)][method][1] for n in budgets]) * scale
            ax.errorbar(budgets, m, yerr=s, color=color, marker="o", capsize=3, label=f"{method} DS")
        ax.set_xscale("log")
        ax.set_xlabel("samples")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    axes[1].set_yscale("log")
    return save_figure(fig, path, 120)


def plot_fig2a(path: Path, samples: Sequence[int], errs: FloatArray) -> Path:
    """Fig. 2a: Goal Babbling's mean reaching error on grid45 against samples, mean ± std over runs.

    Args:
        path: the PNG file to write.
        samples: the evaluation points (S,).
        errs: the mean error (R, S) [m] of each of R runs at each point.

    Returns:
        ``path``.
    """
    m, s = errs.mean(axis=0), errs.std(axis=0)
    fig = new_figure(6, 3.6, layout="tight")
    ax = fig.subplots()
    ax.plot(samples, m * 1000, color="C0", label=f"mean of {len(errs)} runs")
    ax.fill_between(
        samples, np.maximum((m - s) * 1000, 1e-3), (m + s) * 1000, color="C0", alpha=0.25, label="± std"
    )
    ax.set_yscale("log")
    ax.set_xlabel("samples")
    ax.set_ylabel("mean reaching error on grid45 [mm]")
    ax.set_title("Goal Babbling on COMAN (Fig. 2a)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return save_figure(fig, path, 120)


def plot_truth_and_discovered(path: Path, runs_dir: Path, ds: Sequence[JobResult]) -> Path | None:
    """The ground truth and the first finished run's discovered positions, from above and from the side.

    Args:
        path: the PNG file to write.
        runs_dir: the folder holding ``ground_truth_points.npy`` (positions [m]).
        ds: Direction Sampling's results; the first that finished is drawn.

    Returns:
        ``path``, or None when no run finished (nothing is written then).
    """
    truth = np.load(runs_dir / "ground_truth_points.npy")
    done = [r for r in ds if r.ok]
    if not done:
        return None
    x = RunFolder.open(done[0].job.out).samples()["x"]
    x = x[:: max(1, len(x) // MAX_SCATTER)]
    fig = new_figure(9, 6, layout="tight")
    axes = fig.subplots(2, 2)
    for col, (i, j, label) in enumerate([(0, 1, "x-y (top)"), (0, 2, "x-z (side)")]):
        for row, (pts, title, color) in enumerate(
            [(truth, "ground truth (motor babbling)", "0.5"), (x, f"discovered ({done[0].job.name})", "C1")]
        ):
            ax = axes[row, col]
            ax.scatter(pts[:, i], pts[:, j], s=0.2, color=color, alpha=0.3, rasterized=True)
            ax.set_title(f"{title}, {label}", fontsize=9)
            ax.set_aspect("equal")
            ax.set_xlabel("xyz"[i] + " [m]")
            ax.set_ylabel("xyz"[j] + " [m]")
    return save_figure(fig, path, 110)
