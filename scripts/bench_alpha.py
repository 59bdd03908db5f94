"""Benchmark the alpha volume: one monolithic Qhull Delaunay vs the tiled, parallel computation.

    .venv/bin/python scripts/bench_alpha.py --points 3000000 --radius 0.05

The cloud is the COMAN ground truth (``motor_babbling(load_robot("coman"), N)``) when gbds.robot.loading is
importable, else a synthetic cloud of similar extent and non-uniform density (see ``synthetic_cloud``).
Three children run one after the other, so that none inherits another's memory: ``delaunay`` (the
bare ``scipy.spatial.Delaunay`` of all points, the reference cost), ``monolithic`` and ``tiled``
(``alpha_volume`` with that method). The parent samples the proportional set size (PSS, which
counts pages shared after fork once) of each child and all its worker processes every 0.2 s and
reports the peak of the sum; the children also report their own ``ru_maxrss`` and that of their
largest worker. Wall time depends on what else runs on the machine, so the children also report
the CPU time of the call (user + system, with their workers') and the parent prints the load
average (1 min, mean of before and after the child).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import Delaunay

from gbds.analysis.alpha_shape import alpha_volume
from gbds.analysis.ground_truth import motor_babbling


def synthetic_cloud(n: int, rng: np.random.Generator) -> NDArray[np.float64]:
    """(n, 3) [m]: a hand sweeping an ellipsoidal shell (semi-axes 0.3, 0.3, 0.75 m, 40-100 % of the
    radius) around a base uniform in the 3 m x 3 m square, plus 20 % of the points in 8 Gaussian blobs
    (sigma 0.1 m) for a non-uniform density; extent about 3.6 m x 3.6 m x 1.5 m."""
    n_blob = n // 5
    n_shell = n - n_blob
    base = np.column_stack([rng.uniform(-1.5, 1.5, (n_shell, 2)), np.full(n_shell, 0.75)])
    direction = rng.normal(size=(n_shell, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    scale = rng.uniform(0.4, 1.0, (n_shell, 1)) * np.array([0.3, 0.3, 0.75])
    centres = rng.uniform([-1.5, -1.5, 0.4], [1.5, 1.5, 1.1], (8, 3))
    blobs = centres[rng.integers(0, 8, n_blob)] + rng.normal(0.0, 0.1, (n_blob, 3))
    return np.concatenate([base + direction * scale, blobs])


def make_cloud(n: int, seed: int, kind: str) -> tuple[NDArray[np.float64], str]:
    """The benchmark cloud and a one-line description of it."""
    if kind in ("auto", "coman"):
        try:
            from gbds.robot.loading import load_robot
        except ImportError:
            if kind == "coman":
                raise
        else:
            return motor_babbling(load_robot("coman"), n, rng=seed), "COMAN motor babbling"
    return synthetic_cloud(n, np.random.default_rng(seed)), "synthetic shells + blobs"


def _tree_pss_kib(pid: int) -> int:
    """Summed PSS [KiB] of ``pid`` and its descendants (0 for processes that are gone)."""
    total = 0
    stack = [pid]
    while stack:
        current = stack.pop()
        proc = Path("/proc") / str(current)
        try:
            for line in (proc / "smaps_rollup").read_text().splitlines():
                if line.startswith("Pss:"):
                    total += int(line.split()[1])
                    break
            for task in (proc / "task").iterdir():
                stack.extend(int(c) for c in (task / "children").read_text().split())
        except (FileNotFoundError, ProcessLookupError, PermissionError):
            continue
    return total


def run_child(method: str, cloud: Path, args: argparse.Namespace) -> dict[str, float]:
    """Run one method in a child process; its report plus the peak PSS of its process tree [MB]."""
    cmd = [
        sys.executable,
        __file__,
        "--child",
        method,
        "--cloud-file",
        str(cloud),
        "--radius",
        str(args.radius),
    ]
    if args.workers is not None:
        cmd += ["--workers", str(args.workers)]
    if args.tile is not None:
        cmd += ["--tile", str(args.tile)]
    cmd += ["--delaunay", args.delaunay]
    peak = 0
    load_before = os.getloadavg()[0]
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) as child:
        while child.poll() is None:
            peak = max(peak, _tree_pss_kib(child.pid))
            time.sleep(0.2)
        out = child.stdout.read() if child.stdout else ""
    if child.returncode != 0:
        raise SystemExit(f"{method} child failed with exit code {child.returncode}")
    report = json.loads(out.strip().splitlines()[-1])
    report["peak_pss_mb"] = peak / 1024
    report["load"] = (load_before + os.getloadavg()[0]) / 2
    return report


def _cpu_seconds() -> float:
    """User + system CPU time [s] of this process and its finished children (the tile workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def child_main(args: argparse.Namespace) -> None:
    """Time one method on the saved cloud and print a JSON report."""
    points = np.load(args.cloud_file)
    cpu = _cpu_seconds()
    start = time.perf_counter()
    if args.child == "delaunay":
        tetrahedra = len(Delaunay(points).simplices)
        volume = float("nan")
        tiles = 1
    else:
        shape = alpha_volume(
            points,
            args.radius,
            method=args.child,
            tile=args.tile,
            workers=args.workers,
            delaunay=args.delaunay,
        )
        tetrahedra, volume, tiles = shape.n_tetrahedra, shape.volume, shape.n_tiles
    report = {
        "seconds": time.perf_counter() - start,
        "cpu_seconds": _cpu_seconds() - cpu,
        "volume": volume,
        "n_tetrahedra": tetrahedra,
        "n_tiles": tiles,
        "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "worker_maxrss_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,
    }
    print(json.dumps(report))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=3_000_000, help="number of points")
    parser.add_argument("--radius", type=float, default=0.05, help="alpha radius R [m]")
    parser.add_argument("--workers", type=int, default=None, help="tile processes (default: all cores)")
    parser.add_argument("--tile", type=int, default=None, help="points per tile (default: TILE_POINTS)")
    parser.add_argument(
        "--delaunay", choices=["numba", "qhull"], default="numba", help="triangulation of the tiles"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cloud", choices=["auto", "coman", "synthetic"], default="auto")
    parser.add_argument(
        "--methods", default="delaunay,monolithic,tiled", help="comma-separated subset of the three children"
    )
    parser.add_argument("--child", choices=["delaunay", "monolithic", "tiled"], help=argparse.SUPPRESS)
    parser.add_argument("--cloud-file", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child_main(args)
        return

    start = time.perf_counter()
    points, description = make_cloud(args.points, args.seed, args.cloud)
    extent = np.ptp(points, axis=0)
    print(
        f"cloud: {description}, {len(points)} points, extent {extent[0]:.2f} x {extent[1]:.2f} x "
        f"{extent[2]:.2f} m, generated in {time.perf_counter() - start:.1f} s; R = {args.radius} m; "
        f"tiles by {args.delaunay}",
        flush=True,
    )
    reports: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        cloud = Path(tmp) / "cloud.npy"
        np.save(cloud, points)
        del points
        for method in args.methods.split(","):
            r = run_child(method, cloud, args)
            reports[method] = r
            print(
                f"{method:>10}: {r['seconds']:7.1f} s wall, {r['cpu_seconds']:7.1f} s CPU "
                f"(load {r['load']:.1f})  peak PSS {r['peak_pss_mb']:6.0f} MB (own maxrss "
                f"{r['maxrss_mb']:.0f} MB, largest worker {r['worker_maxrss_mb']:.0f} MB)  "
                f"volume {r['volume']:.6f} m^3  {r['n_tetrahedra']} tetrahedra  {r['n_tiles']} tile(s)",
                flush=True,
            )
    tiled = reports.get("tiled")
    if tiled and "monolithic" in reports:
        mono = reports["monolithic"]
        diff = tiled["volume"] / mono["volume"] - 1
        print(f"tiled vs monolithic: relative volume difference {diff:.3e}, ", end="")
        print(f"tetrahedra difference {tiled['n_tetrahedra'] - mono['n_tetrahedra']}")
    for reference in ("delaunay", "monolithic"):
        if tiled and reference in reports:
            ref = reports[reference]
            print(
                f"speed-up of tiled over {reference}: {ref['seconds'] / tiled['seconds']:.2f}x wall, "
                f"{ref['cpu_seconds'] / tiled['cpu_seconds']:.2f}x CPU"
            )


if __name__ == "__main__":
    main()
