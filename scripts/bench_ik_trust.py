"""The trust signal and the model-free refinement on the targets of ``scripts/bench_ik_peers.py``.

Run: ``python scripts/bench_ik_trust.py [--robots panda,ur10] [--tasks xyz,pose] [--samples 1000000]
[--runs-dir DIR] [--markdown FILE]``. The runs are ``bench_ik_peers.py``'s (explored once with Direction
Sampling, then reused from ``--runs-dir``) and so are the targets: the same seed draws the same 2000
reachable positions and 1000 reachable poses (FK of uniform postures, kept where the position lies in an
explored voxel).

**Trust** (:mod:`gbds.ik.trust`). Every target's map-alone error, |x(clip(g(x*))) - x*| in the task space [m]
(for poses also the position error [m] and the angle [deg]), against its expected error
(``LearnedIK.expected_error``): the rank correlation (Spearman), the targets ``trusted`` calls untrusted by
default (expected beyond 5 cm) and those beyond the calibration's reach (``MapTrust.reach``), and the
issue's floor on each (the median error
of the untrusted over that of the trusted, >= 3; the share of the trusted worse than the untrusted median, <=
20%), the same floor where the 10%, 20% and 50% of the targets with the largest expected errors are called
untrusted (beside the ratio a perfect ranking, by the error itself, would give: the ceiling of any signal),
and the calibration: by quintile of the expected error, its mean against the mean error. The CPU time of one
``expected_error(x)`` call (median over 300 targets, ``time.process_time_ns``, numba on one thread).

**Feedback** (:mod:`gbds.ik.feedback`). ``LearnedIK.solve(X, refine="feedback")`` at its defaults (0.1 mm,
0.1 deg; 300 robot steps over its starts): the share within 1 mm (poses also 1 degree) by Pinocchio, the
median and p99 robot steps, probes included.
"""

from __future__ import annotations

import argparse
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.stats import spearmanr

from bench_ik import reachable_targets
from bench_ik_peers import common_arguments, each_run, errors, learned_ik
from gbds._typing import FloatArray
from gbds.ik.solver import LearnedIK

SHARES = (0.1, 0.2, 0.5)


def split(error: FloatArray, untrusted: NDArray[np.bool_]) -> tuple[float, float, float]:
    """The share untrusted, the ratio of the untrusted's median error to the trusted's, and the share of
    the trusted worse than the untrusted median (nan where a side is empty)."""
    if untrusted.all() or not untrusted.any():
        return float(untrusted.mean()), float("nan"), float("nan")
    worse = float(np.median(error[untrusted]))
    ratio = worse / float(np.median(error[~untrusted]))
    return float(untrusted.mean()), ratio, float((error[~untrusted] > worse).mean())


def floor_text(share: float, ratio: float, worse: float) -> str:
    if np.isnan(ratio):
        return f"{share:.0%} untrusted: no {'trusted' if share == 1.0 else 'untrusted'} side (not met)"
    met = ratio >= 3.0 and worse <= 0.2
    return f"{share:.0%} untrusted: x{ratio:.1f}, {worse:.1%} worse ({'met' if met else 'not met'})"


def single_call_us(ik: LearnedIK, X: FloatArray) -> float:
    """The median CPU time of one ``expected_error(x)`` call [us]."""
    for x in X[:5]:
        ik.expected_error(x)
    times = []
    for x in X[:300]:
        t0 = time.process_time_ns()
        ik.expected_error(x)
        times.append(time.process_time_ns() - t0)
    return float(np.median(times)) / 1e3


def bench(name: str, task_axes: str, args: argparse.Namespace) -> dict[Any, Any]:
    rng = np.random.default_rng(args.seed)
    ik = learned_ik(name, task_axes, args.runs_dir, args.samples)
    robot = ik.robot
    pose = robot.task_space.uses_rotation
    X = reachable_targets(ik, args.poses if pose else args.positions, rng)
    alone = ik.solve(X)
    error = np.linalg.norm(alone.position - X, axis=1)
    expected = np.asarray(alone.expected_error)
    row: dict[Any, Any] = {"robot": name, "task": task_axes, "targets": len(X)}
    row["rho"] = float(spearmanr(expected, error)[0])
    untrusted = ~np.asarray(ik.trusted(X))
    row["default"] = split(error, untrusted)
    row["reach"] = ik.trust.reach if ik.trust is not None else float("nan")
    row["beyond"] = split(error, expected > row["reach"])
    for share in SHARES:
        row[share] = split(error, expected > np.quantile(expected, 1.0 - share))
        row["best", share] = split(error, error > np.quantile(error, 1.0 - share))[1]
    edges = np.quantile(expected, np.linspace(0.0, 1.0, 6))
    bins = np.clip(np.searchsorted(edges, expected, side="right") - 1, 0, 4)
    row["calibration"] = [(expected[bins == b].mean(), error[bins == b].mean()) for b in range(5)]
    row["median_error"], row["median_expected"] = float(np.median(error)), float(np.median(expected))
    if pose:
        row["position_angle"] = [
            (float(np.median(alone.error[m])), float(np.degrees(np.median(alone.angle_error[m]))))
            for m in (~untrusted, untrusted)
            if m.any()
        ]
    row["us"] = single_call_us(ik, X)
    fb = ik.solve(X, refine="feedback")
    row["feedback"] = float(errors(robot, fb.q, X).mean())
    row["steps"] = (float(np.median(fb.steps)), float(np.percentile(fb.steps, 99)))
    print(table_row(row), end="", flush=True)
    return row


def table_row(r: dict[Any, Any]) -> str:
    """The row's line of the first table (printed as each row is measured)."""
    shares = " / ".join(f"x{r[s][1]:.1f}, {r[s][2]:.1%} (x{r['best', s]:.1f})" for s in SHARES)
    cells = [
        r["robot"],
        f"{r['task']} ({r['targets']})",
        f"{r['median_error']:.3f} / {r['median_expected']:.3f} m",
        f"{r['rho']:.3f}",
        floor_text(*r["default"]),
        f"reach {r['reach']:.3f} m, " + floor_text(*r["beyond"]),
        shares,
        f"{r['us']:.1f} us",
        f"{r['feedback']:.2%}",
        f"{r['steps'][0]:.0f} / {r['steps'][1]:.0f}",
    ]
    return "| " + " | ".join(cells) + " |\n"


def markdown(rows: list[dict[Any, Any]]) -> str:
    columns = [
        "robot",
        "task",
        "median map-alone error / expected",
        "rank correlation",
        "at the default 5 cm",
        "beyond the calibration's reach",
        "10% / 20% / 50% untrusted: ratio, trusted worse (ceiling)",
        "one call",
        "feedback within 1 mm (1 deg)",
        "its median / p99 robot steps",
    ]
    out = ["| " + " | ".join(columns) + " |\n", "|---" * len(columns) + "|\n", *map(table_row, rows)]
    out.append("\n| robot | task | 1st | 2nd | 3rd | 4th | 5th |\n" + "|---" * 7 + "|\n")
    for r in rows:
        out.append(
            f"| {r['robot']} | {r['task']} | " + " | ".join(f"{e:.3f} / {a:.3f}" for e, a in r["calibration"])
        )
        out.append(" |\n")
    return "".join(out)


def main() -> None:
    args = common_arguments(__doc__).parse_args()
    rows = each_run(args, bench)
    if args.markdown:
        args.markdown.write_text(markdown(rows))


if __name__ == "__main__":
    main()
