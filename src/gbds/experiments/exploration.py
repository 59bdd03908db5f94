"""The ``exploration`` experiment: how many samples each explorer needs to know its workspace, and what it
costs in accuracy meanwhile.

Every explorer of the protocol (random, active and learning-progress Direction Sampling, and variants
given as ``method:field=value``) runs once per seed. Its coverage curve (the fraction of the ground
truth's voxels visited by the first b samples, at log-spaced b) and the exact samples to each coverage
level come from the run's saved positions in one pass (:func:`gbds.voxels.coverage_curve`); its reaching
errors from the learner kept at the error budgets. Beside the curves, when
``coverage_bound-ROBOT.json`` is in the output folder (``scripts/coverage_bound.py --curve``), the same
explorers with an exact inverse: the ceiling of Direction Sampling's rules.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gbds._io import atomic_write_bytes, atomic_write_json
from gbds.analysis.plots import new_figure, save_figure
from gbds.experiments.protocol import ExperimentProtocol
from gbds.experiments.sweep import Job, JobResult, mean_std
from gbds.experiments.tables import _throughput
from gbds.exploration.targets import TABLE2_SETS
from gbds.runs.config import RunConfig

__all__ = [
    "curve_budgets",
    "exploration_jobs",
    "explorer_label",
    "parse_explorer",
    "write_exploration",
]


def parse_explorer(spec: str) -> tuple[str, dict[str, Any]]:
    """An explorer of the protocol: its method and the RunConfig fields it sets.

    Args:
        spec: ``method`` or ``method:field=value,field=value`` (values as JSON numbers).

    Returns:
        The method name and the fields by name.
    """
    method, _, rest = spec.partition(":")
    fields = {}
    for item in filter(None, rest.split(",")):
        name, _, value = item.partition("=")
        fields[name.strip()] = json.loads(value)
    return method.strip(), fields


def explorer_label(spec: str) -> str:
    """The explorer's name in job names and tables: the spec without ``:``, ``=`` and ``,``.

    Args:
        spec: as :func:`parse_explorer` takes it.

    Returns:
        e.g. ``active-transit_step0.05``.
    """
    return spec.replace(":", "-").replace("=", "").replace(",", "-")


def curve_budgets(samples: int, points: int) -> list[int]:
    """Log-spaced sample counts from 10^3 (or fewer, for shorter runs) to ``samples``.

    Args:
        samples: the run's samples.
        points: how many budgets at most (equal roundings merge).

    Returns:
        The budgets, increasing.
    """
    start = math.log10(min(1000, samples))
    return sorted({round(b) for b in np.logspace(start, math.log10(samples), points)})


def eval_sets(robot: str) -> list[str]:
    """The target sets whose errors the experiment reports.

    Args:
        robot: the robot's name or file.

    Returns:
        grid45 and Table 2's grids on COMAN, grid45 and cube27 on other robots (Table 2's grids lie
        metres away from an arm without a base).
    """
    return ["grid45", *TABLE2_SETS] if robot == "coman" else ["grid45", "cube27"]


def exploration_jobs(p: ExperimentProtocol, runs_dir: Path, truth_keys: Path, seed0: int) -> list[Job]:
    """One run per explorer and seed, analysed for its coverage curve and errors.

    Args:
        p: the protocol (explorers, samples, budgets, robot).
        runs_dir: the folder of the run folders.
        truth_keys: the ground truth's voxel keys (``.npy``).
        seed0: the seed of the first run of each explorer.

    Returns:
        The jobs, named ``LABEL-seedS``.
    """
    jobs = []
    sets = eval_sets(p.robot)
    for spec in p.explorers:
        method, fields = parse_explorer(spec)
        samples = p.random_samples if spec == "ds" else p.exploration_samples
        keep = [n for n in p.error_budgets if n < samples]
        measure = {
            "truth_keys": str(truth_keys),
            "cell": p.cell,
            "eval_sets": sets,
            "curve_budgets": curve_budgets(samples, p.curve_points),
            "coverage_levels": list(p.coverage_levels),
        }
        for s in range(p.runs):
            cfg = RunConfig(
                robot={"spec": p.robot},
                method=method,
                samples=samples,
                seed=seed0 + s,
                eval_every=min(p.error_budgets),
                checkpoint_every=min(p.error_budgets),
                keep=keep,
                eval_targets=sets,
                **fields,
            )
            name = f"{explorer_label(spec)}-seed{s}"
            budgets = tuple(n for n in p.error_budgets if n <= samples)
            jobs.append(Job(name, cfg.to_json(), str(runs_dir / name), budgets, measure))
    return jobs


def _level_cell(needed: Sequence[int | None], samples: int) -> tuple[str, float]:
    """``median [min - max]`` of the samples to a level over seeds, or "not reached by N"; and the
    median (inf when fewer than half the seeds reached it)."""
    values = sorted(math.inf if n is None else n for n in needed)
    if not values:
        return "n/a", math.nan
    median = float(np.median(values))
    reached = sum(math.isfinite(v) for v in values)
    if not math.isfinite(median):
        return f"not reached by {samples:.0e} ({reached} of {len(values)} seeds)", math.inf
    top = f"{values[-1]:.2g}" if math.isfinite(values[-1]) else f"not reached by {samples:.0e}"
    return f"{median:.2g} [{values[0]:.2g} - {top}]", median


def _levels_table(
    p: ExperimentProtocol, runs: Mapping[str, list[JobResult]], ceiling: Mapping[str, Any] | None
) -> tuple[list[str], dict[str, Any]]:
    """Samples to each coverage level, by explorer (and the exact inverse's, when measured)."""
    head = "| explorer | " + " | ".join(f"{100 * v:g}%" for v in p.coverage_levels) + " |"
    rows = [head, "|" + "---|" * (1 + len(p.coverage_levels))]
    data: dict[str, Any] = {}
    random = {}
    for label, results in runs.items():
        cells = []
        samples = max(r.job.config["samples"] for r in results)
        for level in p.coverage_levels:
            needed = [r.analysis["samples_to_coverage"][str(level)] for r in results if r.analysis]
            text, median = _level_cell(needed, samples)
            if label == "ds":
                random[level] = median
            ratio = median / random[level] if random.get(level) else math.nan
            cells.append(text + (f", {ratio:.2f}x random" if label != "ds" and math.isfinite(ratio) else ""))
            data.setdefault(label, {})[str(level)] = {
                "samples": needed,
                "median": median if math.isfinite(median) else None,  # None: not reached by most seeds
                "ratio": ratio if math.isfinite(ratio) else None,
            }
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    for method, by_level in (ceiling or {}).get("samples_to_coverage", {}).items():
        samples = int(ceiling["samples"]) if ceiling else 0
        cells = [_level_cell(by_level.get(str(v), []), samples)[0] for v in p.coverage_levels]
        seeds = len(ceiling["seeds"]) if ceiling else 0
        rows.append(f"| {method}, exact inverse (ceiling, {seeds} seeds) | " + " | ".join(cells) + " |")
    return rows, data


def _errors_table(p: ExperimentProtocol, runs: Mapping[str, list[JobResult]]) -> tuple[list[str], Any]:
    """Mean reaching errors [mm] on each evaluation set at each error budget, by explorer."""
    sets = eval_sets(p.robot)
    rows = ["| explorer | samples | " + " | ".join(sets) + " |", "|" + "---|" * (2 + len(sets))]
    data: dict[str, Any] = {}
    for label, results in runs.items():
        for n in p.error_budgets:
            cells = []
            for name in sets:
                vals = [
                    1000 * r.analysis["budgets"][str(n)][f"{name}.mean_error_m"]
                    for r in results
                    if r.analysis and f"{name}.mean_error_m" in r.analysis["budgets"].get(str(n), {})
                ]
                m, s = mean_std(vals)
                data.setdefault(label, {}).setdefault(str(n), {})[name] = (m, s)
                cells.append(f"{m:.3g} ± {s:.2g}" if math.isfinite(m) else "n/a")
            rows.append(f"| {label} | {n:.0e} | " + " | ".join(cells) + " |")
    return rows, data


def plot_exploration(
    path: Path, runs: Mapping[str, list[JobResult]], ceiling: Mapping[str, Any] | None, title: str
) -> Path:
    """Coverage curves (median and range over seeds; the exact inverse's dashed) and grid45 learning
    curves (median over seeds) of each explorer.

    Args:
        path: the PNG file to write.
        runs: the finished results by explorer label.
        ceiling: ``coverage_bound-ROBOT.json``'s content, or None.
        title: the figure's title.

    Returns:
        ``path``.
    """
    fig = new_figure(11, 4.2, layout="tight")
    cov_ax, err_ax = fig.subplots(1, 2)
    for i, (label, results) in enumerate(runs.items()):
        color = f"C{i}"
        analyses = [r.analysis or {} for r in results]  # finished runs only: each has its analysis
        curves = [a["coverage_curve"] for a in analyses]
        b = curves[0]["budgets"]
        c = 100 * np.array([cv["coverage"][: len(b)] for cv in curves])
        cov_ax.plot(b, np.median(c, axis=0), color=color, label=label)
        cov_ax.fill_between(b, c.min(axis=0), c.max(axis=0), color=color, alpha=0.2)
        ev = [[(e["samples"], e["mean_error_m"]) for e in a["evaluations"]] for a in analyses]
        n = min(len(e) for e in ev)
        samples = [s for s, _ in ev[0][:n]]
        err_ax.plot(
            samples, 1000 * np.median([[v for _, v in e[:n]] for e in ev], axis=0), color=color, label=label
        )
    for j, (method, per_seed) in enumerate((ceiling or {}).get("curves", {}).items()):
        b = ceiling["budgets"] if ceiling else []
        cov_ax.plot(
            b,
            100 * np.median(per_seed, axis=0),
            "--",
            color=f"C{j + len(runs)}",
            label=f"{method}, exact inverse",
        )
    cov_ax.set_xscale("log")
    cov_ax.set_xlabel("samples")
    cov_ax.set_ylabel("coverage of the ground truth's voxels [%]")
    err_ax.set_xscale("log")
    err_ax.set_yscale("log")
    err_ax.set_xlabel("samples")
    err_ax.set_ylabel("grid45 mean error [mm]")
    for ax in (cov_ax, err_ax):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    cov_ax.set_title(title, fontsize=10)
    return save_figure(fig, path, 120)


def write_exploration(
    out: Path, p: ExperimentProtocol, by_name: Mapping[str, JobResult], seconds: float
) -> dict[str, Any]:
    """``exploration-ROBOT.md``, its JSON and its figure (``.partial.`` files when runs failed).

    Args:
        out: the folder to write to (it may hold ``coverage_bound-ROBOT.json``, the ceiling).
        p: the protocol the runs were made with.
        by_name: every run's result, by job name.
        seconds: the wall time [s].

    Returns:
        The JSON summary: ``levels``, ``errors``, ``throughput`` (samples/s, mean and std), ``failed``.
    """
    failed = [f"{n}: {r.error}" for n, r in by_name.items() if not r.ok]
    stem = f"exploration-{Path(p.robot).stem}" + (".partial" if failed else "")
    runs = {
        explorer_label(spec): [
            r for n, r in by_name.items() if n.startswith(f"{explorer_label(spec)}-seed") and r.ok
        ]
        for spec in p.explorers
    }
    runs = {label: results for label, results in runs.items() if results}
    bound_path = out / f"coverage_bound-{Path(p.robot).stem}.json"
    ceiling = json.loads(bound_path.read_text()) if bound_path.exists() else None
    level_rows, levels = _levels_table(p, runs, ceiling)
    error_rows, errors = _errors_table(p, runs)
    throughput = {
        label: mean_std([t["samples_per_second"] for t in map(_throughput, results) if t is not None])
        for label, results in runs.items()
    }
    plot_exploration(out / f"{stem}.png", runs, ceiling, f"{p.robot}: coverage, {p.runs} seeds")
    lines = [
        f"# Exploration efficiency on {p.robot}",
        "",
        f"{p.runs} seeds per explorer; coverage: the fraction of the ground truth's {p.cell} m voxels "
        f"({p.truth_samples:.0e} motor-babbling samples) visited. Written by `gbds reproduce exploration` "
        f"in {seconds:.0f} s.",
        "",
        "Samples to each coverage level: median [min - max] over seeds.",
        "",
        *level_rows,
        "",
        "Mean reaching error [mm], mean ± std over seeds:",
        "",
        *error_rows,
        "",
        "Throughput during the sweep [samples/s] (other runs beside each): "
        + ", ".join(f"{label} {m:,.0f}" for label, (m, _) in throughput.items()),
        "",
        f"![coverage curves]({stem}.png)",
        "",
        *([f"Failed runs: {', '.join(failed)}", ""] if failed else []),
    ]
    atomic_write_bytes(out / f"{stem}.md", "\n".join(lines).encode())
    summary = {"levels": levels, "errors": errors, "throughput": throughput, "failed": failed}
    atomic_write_json(out / f"{stem}.json", json.loads(json.dumps(summary, default=float)))
    return {**summary, "results": str(out / f"{stem}.md")}
