"""Tables (Markdown, ours next to the paper's) and figures (PNG) of a reproduction."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gbds._io import atomic_write_bytes, atomic_write_json
from gbds.experiments.paper import PAPER, TABLE3_WEIGHTS
from gbds.experiments.sweep import JobResult, mean_std
from gbds.exploration.targets import TABLE2_SETS
from gbds.runs.folder import RunFolder

if TYPE_CHECKING:
    from gbds.experiments.protocol import Protocol

__all__ = ["write_results"]


def _fmt(values: Sequence[float], scale: float = 1.0, digits: int = 3) -> str:
    m, s = mean_std([v * scale for v in values if v is not None])
    if not np.isfinite(m):
        return "n/a"
    return f"{m:.{digits}g} ± {s:.2g}"


def _budget_values(results: Sequence[JobResult], budget: int, key: str) -> list[float]:
    vals = []
    for r in results:
        if r.ok and r.analysis is not None:
            entry = r.analysis["budgets"].get(str(budget), {})
            if key in entry:
                vals.append(float(entry[key]))
    return vals


def _curve(results: Sequence[JobResult]) -> tuple[list[int], list[list[float]]]:
    curves = [
        [(e["samples"], e["mean_error_m"]) for e in r.analysis["evaluations"]]
        for r in results
        if r.ok and r.analysis is not None
    ]
    if not curves:
        return [], []
    samples = [s for s, _ in curves[0]]
    return samples, [[e for _, e in c][: len(samples)] for c in curves]


def write_results(
    out: Path,
    what: Sequence[str],
    p: Protocol,
    truth: Mapping[str, Any] | None,
    by_name: Mapping[str, JobResult],
    seconds: float,
) -> dict[str, Any]:
    """Write ``out/results.md``, ``out/results.json`` and the PNG figures; return the JSON summary."""
    out.mkdir(parents=True, exist_ok=True)
    lines = [
        "# Reproduction of the paper's experiments",
        "",
        f"Protocol: {p.runs} runs per row (seeds 0..{p.runs - 1}), mean ± std over runs; ground truth "
        f"{p.truth_samples:.0e} motor-babbling samples; voxels {p.voxel} m; alpha radii {list(p.radii)} m. "
        f"Wall time {seconds:.0f} s. Written by `gbds reproduce`.",
        "",
    ]
    summary: dict[str, Any] = {"protocol": p.__dict__, "seconds": seconds}
    gb = [r for n, r in by_name.items() if n.startswith("gb-")]
    ds = [r for n, r in by_name.items() if n.startswith("ds-seed")]
    if truth is not None:
        alpha = truth["alpha_volume_m3"]
        paper_truth = PAPER["ground_truth_m3"]
        lines += [
            "## Ground truth (motor babbling)",
            "",
            "| estimator | ours [m^3] | paper [m^3] |",
            "|---|---|---|",
            *[
                f"| alpha volume, R = {r} m | {v:.3f} | {paper_truth if float(r) == 0.01 else ''} |"
                for r, v in alpha.items()
            ],
            f"| occupied voxels, {p.voxel} m | {truth['voxel_volume_m3']:.3f} | |",
            f"| convex hull | {truth['hull_volume_m3']:.3f} | |",
            "",
        ]
        summary["ground_truth"] = {k: v for k, v in truth.items() if k != "key"}

    if "fig2a" in what and gb:
        samples, curves = _curve(gb)
        errs = np.array(curves)
        summary["fig2a"] = {
            "samples": samples,
            "mean_error_m": errs.mean(axis=0).tolist(),
            "std_error_m": errs.std(axis=0).tolist(),
        }
        _figure_curve(out / "fig2a.png", samples, errs)
        at = {n: errs[:, i] for i, n in enumerate(samples)}
        probe = sorted({n for n in (800, 2000, 5000, 10000, p.gb_samples) if n in at})
        lines += [
            "## Fig. 2a: Goal Babbling on grid45",
            "",
            "![learning curve](fig2a.png)",
            "",
            "| samples | mean reaching error [mm] | paper |",
            "|---|---|---|",
            *[
                f"| {n} | {_fmt(at[n].tolist(), 1000)} | {'2 mm after 800 movements' if n == 800 else ''} |"
                for n in probe
            ],
            "",
        ]

    if "table1" in what and ds and truth is not None:
        alpha = truth["alpha_volume_m3"]
        rows = []
        t1: dict[str, Any] = {}
        head = "| samples | " + " | ".join(f"alpha @ {r} m [m^3] | % of truth @ {r}" for r in p.radii)
        head += " | coverage (voxels) | grid45 error [m] | paper volume [m^3] | paper % | paper error [m] |"
        rows += [head, "|" + "---|" * (3 + 2 * len(p.radii) + 3)]
        for n in p.ds_budgets:
            cells = []
            entry: dict[str, Any] = {}
            for r in p.radii:
                vols = _budget_values(ds, n, f"alpha_volume_m3@{r}")
                pct = [100 * v / alpha[str(r)] for v in vols]
                cells += [_fmt(vols), _fmt(pct)]
                entry[f"alpha@{r}"] = mean_std(vols)
                entry[f"percent@{r}"] = mean_std(pct)
            cov = _budget_values(ds, n, "coverage")
            err = _budget_values(ds, n, "grid45.mean_error_m")
            entry["coverage"] = mean_std(cov)
            entry["grid45_error_m"] = mean_std(err)
            paper = PAPER["table1"].get(n, ("", "", ""))
            cells += [_fmt(cov, 100) + " %", _fmt(err), *(str(v) for v in paper)]
            rows.append(f"| {n:.0e} | " + " | ".join(cells) + " |")
            t1[str(n)] = entry
        if gb:
            gb_err = [r.analysis["evaluations"][-1]["mean_error_m"] for r in gb if r.ok and r.analysis]
            rows.append(
                "| Goal Babbling | "
                + " | ".join([""] * (2 * len(p.radii) + 1))
                + f" | {_fmt(gb_err)} | | | {PAPER['goal_babbling_error_m']} |"
            )
            t1["goal_babbling_error_m"] = mean_std(gb_err)
        summary["table1"] = t1
        lines += ["## Table 1: discovered workspace (Direction Sampling)", "", *rows, ""]
        _figure_workspace(out / "workspace.png", out / "runs", ds)
        lines += ["![discovered against ground truth](workspace.png)", ""]

    if "table2" in what and ds:
        rows = ["| samples | " + " | ".join(TABLE2_SETS) + " |", "|" + "---|" * (1 + len(TABLE2_SETS))]
        t2: dict[str, Any] = {}
        for n in p.ds_budgets:
            cells = []
            paper = PAPER["table2"].get(n)
            for i, name in enumerate(TABLE2_SETS):
                vals = _budget_values(ds, n, f"{name}.mean_error_m")
                t2.setdefault(str(n), {})[name] = mean_std(vals)
                cells.append(_fmt(vals) + (f" ({paper[i]})" if paper else ""))
            rows.append(f"| {n:.0e} | " + " | ".join(cells) + " |")
        summary["table2"] = t2
        lines += ["## Table 2: mean reaching error [m] on the test grids (paper in brackets)", "", *rows, ""]

    if "table3" in what:
        rows = [
            "| noise weights | coverage (voxels) | "
            + " | ".join(f"% of truth, alpha @ {r} m" for r in p.radii)
            + " | paper % |",
            "|" + "---|" * (3 + len(p.radii)),
        ]
        t3 = []
        for w, weights in enumerate(TABLE3_WEIGHTS):
            res = [r for n, r in by_name.items() if n.startswith(f"ds-w{w}-")]
            cov = _budget_values(res, p.table3_samples, "coverage")
            cells = [_fmt(cov, 100) + " %"]
            entry = {"weights": list(weights), "coverage": mean_std(cov)}
            for r in p.radii:
                vals = _budget_values(res, p.table3_samples, f"alpha_volume_m3@{r}")
                pct = [100 * v / truth["alpha_volume_m3"][str(r)] for v in vals] if truth else []
                cells.append(_fmt(pct))
                entry[f"percent@{r}"] = mean_std(pct)
            t3.append(entry)
            rows.append(f"| {list(weights)} | " + " | ".join(cells) + f" | {PAPER['table3'][w]} |")
        summary["table3"] = t3
        lines += [f"## Table 3: noise scaling, {p.table3_samples} samples", "", *rows, ""]

    if "active" in what and truth is not None:
        summary["active"] = _write_active(out, p, truth, by_name, ds)

    failed = [f"- {n}: {r.error}" for n, r in by_name.items() if not r.ok]
    if failed:
        lines += ["## Failed runs", "", *failed, ""]
    # `reproduce active` alone adds active.md and leaves the paper's tables of an earlier call as they are
    name = "results" if set(what) - {"active"} else "active"
    if name == "results":
        atomic_write_bytes(out / "results.md", "\n".join(lines).encode())
    atomic_write_json(out / f"{name}.json", json.loads(json.dumps(summary, default=float)))
    return summary


def _write_active(
    out: Path,
    p: Protocol,
    truth: Mapping[str, Any],
    by_name: Mapping[str, JobResult],
    ds: Sequence[JobResult],
) -> dict[str, Any]:
    """``out/active.md``: active against random Direction Sampling at equal budgets, and a figure."""
    active = [r for n, r in by_name.items() if n.startswith("active-seed")]
    budgets = [n for n in p.ds_budgets if n != 50_000]
    keys = [("coverage", "coverage (voxels) [%]", 100.0)]
    keys += [
        (
            f"alpha_volume_m3@{r}",
            f"alpha volume @ {r} m [% of truth]",
            100.0 / truth["alpha_volume_m3"][str(r)],
        )
        for r in p.radii
    ]
    keys += [(f"{g}.mean_error_m", f"{g} error [m]", 1.0) for g in ("grid45", *TABLE2_SETS)]
    rows = ["| measure | samples | random DS | active DS | active / random |", "|---|---|---|---|---|"]
    table: dict[str, Any] = {}
    for key, label, scale in keys:
        for n in budgets:
            a = _budget_values(active, n, key)
            r = _budget_values(ds, n, key)
            ma, mr = mean_std(a)[0], mean_std(r)[0]
            ratio = ma / mr if mr else float("nan")
            table.setdefault(key, {})[str(n)] = {"random": mean_std(r), "active": mean_std(a), "ratio": ratio}
            rows.append(f"| {label} | {n:.0e} | {_fmt(r, scale)} | {_fmt(a, scale)} | {ratio:.2f} |")
    throughput = {
        name: mean_std([e["samples_per_second"] for e in (_throughput(r) for r in runs) if e is not None])
        for name, runs in (("random", ds), ("active", active))
    }
    lines = [
        "# Active Direction Sampling against random Direction Sampling",
        "",
        f"{p.runs} seeds each, the same budgets, the same parameters (step width, home period, noise,"
        " learner; active DS crosses visited cells towards its goals in longer target steps, its"
        " transit_step, docs/protocol.md); mean ± std over seeds. Coverage: the fraction of the ground"
        f" truth's occupied {p.voxel} m voxels that the run visited. Written by `gbds reproduce active`.",
        "",
        *rows,
        "",
        f"Throughput (samples/s, runs of {max(p.ds_budgets):.0e} samples, sharing the machine with the "
        f"rest of the sweep): random {throughput['random'][0]:,.0f}, active {throughput['active'][0]:,.0f} "
        f"(ratio {throughput['active'][0] / throughput['random'][0]:.2f}). These depend on what ran beside"
        " each run (analyses, other runs, runs reused from an earlier sweep); the like-for-like figure is"
        " `python scripts/bench_explore.py --methods ds,active` (interleaved rounds, docs/performance.md).",
        "What Direction Sampling's rules could cover with a perfect inverse model, the ceiling for any"
        " choice of directions: `python scripts/coverage_bound.py` (docs/results.md).",
        "",
        "![coverage by budget](active.png)",
        "",
    ]
    atomic_write_bytes(out / "active.md", "\n".join(lines).encode())
    _figure_active(out / "active.png", budgets, table)
    return {"table": table, "throughput": throughput}


def _throughput(r: JobResult) -> dict[str, Any] | None:
    if not r.ok:
        return None
    data = RunFolder.open(r.job.out).metrics().get("throughput")
    return data if isinstance(data, dict) else None


def _figure_active(path: Path, budgets: Sequence[int], table: Mapping[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), dpi=120)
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
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _figure_curve(path: Path, samples: Sequence[int], errs: np.ndarray) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m, s = errs.mean(axis=0), errs.std(axis=0)
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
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
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _figure_workspace(path: Path, runs_dir: Path, ds: Sequence[JobResult]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    truth = np.load(runs_dir / "ground_truth_points.npy")
    done = [r for r in ds if r.ok]
    if not done:
        return
    x = RunFolder.open(done[0].job.out).samples()["x"]
    x = x[:: max(1, len(x) // 200_000)]
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), dpi=110)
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
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
