"""The tables of a reproduction (Markdown, ours next to the paper's) and its JSON summary.

``results.md`` and ``results.json`` hold the ground truth, Fig. 2a, Tables 1-3; ``active.md`` and
``active.json`` active against random Direction Sampling. Each section adds its figure
(:mod:`gbds.experiments.figures`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gbds._io import atomic_write_bytes, atomic_write_json
from gbds.experiments.figures import plot_active, plot_fig2a, plot_truth_and_discovered
from gbds.experiments.paper import PAPER, TABLE3_WEIGHTS
from gbds.experiments.protocol import ExperimentProtocol
from gbds.experiments.sweep import JobResult, mean_std
from gbds.exploration.targets import TABLE2_SETS
from gbds.runs.folder import RunFolder

__all__ = ["write_results"]

#: One section of results.md: its Markdown lines and its part of results.json.
_Section = tuple[list[str], Any]
#: The files of each output, by its name ("results": the paper's tables, "active": active against random).
OUTPUTS = {
    "results": ("results.md", "results.json", "fig2a.png", "workspace.png"),
    "active": ("active.md", "active.json", "active.png"),
}


@dataclass(frozen=True)
class _Files:
    """Where a reproduction writes: ``results.md``, ``fig2a.png``, ...; when runs failed,
    ``results.partial.md``, ``fig2a.partial.png``, ... beside them, so that complete results are never
    overwritten by partial ones."""

    folder: Path
    partial: bool

    def __call__(self, name: str) -> Path:
        stem, _, ext = name.partition(".")
        return self.folder / (f"{stem}.partial.{ext}" if self.partial else name)

    def drop_partial(self, output: str) -> None:
        """Remove the partial files of ``output``, outdated once its complete files are written."""
        for name in OUTPUTS[output]:
            _Files(self.folder, True)(name).unlink(missing_ok=True)


def _fmt(values: Sequence[float], scale: float = 1.0, digits: int = 3) -> str:
    """``mean ± std`` of the values times ``scale``, or "n/a" when there is none."""
    m, s = mean_std([v * scale for v in values if v is not None])
    if not np.isfinite(m):
        return "n/a"
    return f"{m:.{digits}g} ± {s:.2g}"


def _budget_values(results: Sequence[JobResult], budget: int, key: str) -> list[float]:
    """The measure ``key`` at ``budget`` of every analysed run that has it."""
    vals = []
    for r in results:
        if r.ok and r.analysis is not None:
            entry = r.analysis["budgets"].get(str(budget), {})
            if key in entry:
                vals.append(float(entry[key]))
    return vals


def _curve(results: Sequence[JobResult]) -> tuple[list[int], list[list[float]]]:
    """The evaluation points of the first run and every run's mean error [m] at them."""
    curves = [
        [(e["samples"], e["mean_error_m"]) for e in r.analysis["evaluations"]]
        for r in results
        if r.ok and r.analysis is not None
    ]
    if not curves:
        return [], []
    samples = [s for s, _ in curves[0]]
    return samples, [[e for _, e in c][: len(samples)] for c in curves]


def _ground_truth(p: ExperimentProtocol, truth: Mapping[str, Any]) -> _Section:
    alpha = truth["alpha_volume_m3"]
    paper_truth = PAPER["ground_truth_m3"]
    lines = [
        "## Ground truth (motor babbling)",
        "",
        "| estimator | ours [m^3] | paper [m^3] |",
        "|---|---|---|",
        *[
            f"| alpha volume, R = {r} m | {v:.3f} | {paper_truth if float(r) == 0.01 else ''} |"
            for r, v in alpha.items()
        ],
        f"| occupied voxels, {p.cell} m | {truth['voxel_volume_m3']:.3f} | |",
        f"| convex hull | {truth['hull_volume_m3']:.3f} | |",
        "",
    ]
    return lines, {k: v for k, v in truth.items() if k != "key"}


def _fig2a(files: _Files, p: ExperimentProtocol, gb: Sequence[JobResult]) -> _Section:
    samples, curves = _curve(gb)
    errs = np.array(curves)
    data = {
        "samples": samples,
        "mean_error_m": errs.mean(axis=0).tolist(),
        "std_error_m": errs.std(axis=0).tolist(),
    }
    plot_fig2a(files("fig2a.png"), samples, errs)
    at = {n: errs[:, i] for i, n in enumerate(samples)}
    probe = sorted({n for n in (800, 2000, 5000, 10000, p.gb_samples) if n in at})
    lines = [
        "## Fig. 2a: Goal Babbling on grid45",
        "",
        f"![learning curve]({files('fig2a.png').name})",
        "",
        "| samples | mean reaching error [mm] | paper |",
        "|---|---|---|",
        *[
            f"| {n} | {_fmt(at[n].tolist(), 1000)} | {'2 mm after 800 movements' if n == 800 else ''} |"
            for n in probe
        ],
        "",
    ]
    return lines, data


def _table1_row(
    p: ExperimentProtocol, alpha: Mapping[str, float], ds: Sequence[JobResult], n: int
) -> _Section:
    """One budget's row of Table 1 and its entry."""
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
    return [f"| {n:.0e} | " + " | ".join(cells) + " |"], entry


def _table1(
    files: _Files,
    p: ExperimentProtocol,
    truth: Mapping[str, Any],
    ds: Sequence[JobResult],
    gb: Sequence[JobResult],
) -> _Section:
    head = "| samples | " + " | ".join(f"alpha @ {r} m [m^3] | % of truth @ {r}" for r in p.radii)
    head += " | coverage (voxels) | grid45 error [m] | paper volume [m^3] | paper % | paper error [m] |"
    rows = [head, "|" + "---|" * (3 + 2 * len(p.radii) + 3)]
    t1: dict[str, Any] = {}
    for n in p.ds_budgets:
        row, t1[str(n)] = _table1_row(p, truth["alpha_volume_m3"], ds, n)
        rows += row
    if gb:
        gb_err = [r.analysis["evaluations"][-1]["mean_error_m"] for r in gb if r.ok and r.analysis]
        rows.append(
            "| Goal Babbling | "
            + " | ".join([""] * (2 * len(p.radii) + 1))
            + f" | {_fmt(gb_err)} | | | {PAPER['goal_babbling_error_m']} |"
        )
        t1["goal_babbling_error_m"] = mean_std(gb_err)
    plot_truth_and_discovered(files("workspace.png"), files.folder / "runs", ds)
    lines = ["## Table 1: discovered workspace (Direction Sampling)", "", *rows, ""]
    return [*lines, f"![discovered against ground truth]({files('workspace.png').name})", ""], t1


def _table2(p: ExperimentProtocol, ds: Sequence[JobResult]) -> _Section:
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
    return ["## Table 2: mean reaching error [m] on the test grids (paper in brackets)", "", *rows, ""], t2


def _table3(
    p: ExperimentProtocol, truth: Mapping[str, Any] | None, by_name: Mapping[str, JobResult]
) -> _Section:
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
    return [f"## Table 3: noise scaling, {p.table3_samples} samples", "", *rows, ""], t3


def _header(p: ExperimentProtocol, seconds: float, failed: Sequence[str]) -> list[str]:
    """The title and protocol of results.md, and what is missing when runs failed."""
    lines = [
        "# Reproduction of the paper's experiments",
        "",
        f"Protocol: {p.runs} runs per row (seeds 0..{p.runs - 1}), mean ± std over runs; ground truth "
        f"{p.truth_samples:.0e} motor-babbling samples; voxels {p.cell} m; alpha radii {list(p.radii)} m. "
        f"Wall time {seconds:.0f} s. Written by `gbds reproduce`.",
        "",
    ]
    if failed:
        lines += [
            f"**Partial results**: {len(failed)} runs failed (listed at the end); the tables below hold the "
            "others. Complete results, when there are, stay in `results.md`.",
            "",
        ]
    return lines


def write_results(
    out: Path,
    what: Sequence[str],
    p: ExperimentProtocol,
    truth: Mapping[str, Any] | None,
    by_name: Mapping[str, JobResult],
    seconds: float,
    partial: bool = False,
) -> dict[str, Any]:
    """Write the tables, their JSON summary and the figures of a reproduction.

    ``reproduce active`` alone writes ``active.md`` and ``active.json`` and leaves the paper's tables of
    an earlier call as they are; otherwise ``results.md`` and ``results.json``. With ``partial`` (some
    runs failed) every file is written as ``NAME.partial.EXT`` beside the complete one, which is left as
    it is; complete results remove the partial files they supersede.

    Args:
        out: the folder to write to (created).
        what: the experiments run (names of :data:`~gbds.experiments.protocol.EXPERIMENTS`).
        p: the protocol they ran with.
        truth: the ground truth's summary (:func:`~gbds.experiments.reproduction.ground_truth`), or
            None when no experiment needed it.
        by_name: every run's result, by job name (``gb-seedS``, ``ds-seedS``, ``active-seedS``,
            ``ds-wW-seedS``).
        seconds: the wall time so far [s].
        partial: some runs failed.

    Returns:
        The JSON summary, by section, with ``partial``, ``failed`` (a line per failed run) and
        ``results`` (the Markdown file written).
    """
    out.mkdir(parents=True, exist_ok=True)
    files = _Files(out, partial)
    failed = [f"{n}: {r.error}" for n, r in by_name.items() if not r.ok]
    lines = _header(p, seconds, failed)
    summary: dict[str, Any] = {
        "protocol": p.__dict__,
        "seconds": seconds,
        "partial": partial,
        "failed": failed,
    }
    gb = [r for n, r in by_name.items() if n.startswith("gb-")]
    ds = [r for n, r in by_name.items() if n.startswith("ds-seed")]
    if truth is not None:
        part, summary["ground_truth"] = _ground_truth(p, truth)
        lines += part
    if "fig2a" in what and any(r.ok for r in gb):
        part, summary["fig2a"] = _fig2a(files, p, [r for r in gb if r.ok])
        lines += part
    if "table1" in what and ds and truth is not None:
        part, summary["table1"] = _table1(files, p, truth, ds, gb)
        lines += part
    if "table2" in what and ds:
        part, summary["table2"] = _table2(p, ds)
        lines += part
    if "table3" in what:
        part, summary["table3"] = _table3(p, truth, by_name)
        lines += part
    if "active" in what and truth is not None:
        summary["active"] = _write_active(files, p, truth, by_name, ds)
    if failed:
        lines += ["## Failed runs", "", *[f"- {line}" for line in failed], ""]
    name = "results" if set(what) - {"active"} else "active"
    if name == "results":
        atomic_write_bytes(files("results.md"), "\n".join(lines).encode())
    atomic_write_json(files(f"{name}.json"), json.loads(json.dumps(summary, default=float)))
    if not partial:
        for output in {name, "active"} if "active" in what else {name}:
            files.drop_partial(output)
    summary["results"] = str(files(f"{name}.md"))
    return summary


def _active_table(
    p: ExperimentProtocol,
    truth: Mapping[str, Any],
    budgets: Sequence[int],
    ds: Sequence[JobResult],
    active: Sequence[JobResult],
) -> _Section:
    """Rows of active against random Direction Sampling, by measure and budget, and their data."""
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
    return rows, table


def _write_active(
    files: _Files,
    p: ExperimentProtocol,
    truth: Mapping[str, Any],
    by_name: Mapping[str, JobResult],
    ds: Sequence[JobResult],
) -> dict[str, Any]:
    """``active.md``: active against random Direction Sampling at equal budgets, and a figure."""
    active = [r for n, r in by_name.items() if n.startswith("active-seed")]
    budgets = [n for n in p.ds_budgets if n != 50_000]
    rows, table = _active_table(p, truth, budgets, ds, active)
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
        f" truth's occupied {p.cell} m voxels that the run visited. Written by `gbds reproduce active`.",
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
        f"![coverage by budget]({files('active.png').name})",
        "",
    ]
    atomic_write_bytes(files("active.md"), "\n".join(lines).encode())
    plot_active(files("active.png"), budgets, table)
    return {"table": table, "throughput": throughput}


def _throughput(r: JobResult) -> dict[str, Any] | None:
    """The run's throughput record from ``metrics.json``, if it finished and has one."""
    if not r.ok:
        return None
    data = RunFolder.open(r.job.out).metrics().get("throughput")
    return data if isinstance(data, dict) else None
