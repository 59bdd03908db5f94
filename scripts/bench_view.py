"""Benchmark of the live view's cost: exploration throughput with and without a :class:`gbds.viewer.LiveView`.

The loop is the exploration loop without a learner, so the cost measured is the worst case: a smooth random
walk in joint space, ``robot.fk_unchecked`` per sample, the run loop's per-sample bookkeeping (q, x, x*,
weight, event into block buffers) and ``observer.update(t, block)`` every ``--every`` samples. Rounds
without and with the view alternate, so that both see the same share of a busy machine.

Run: ``python scripts/bench_view.py [--robot coman] [--seconds 2] [--rounds 8] [--every 250] [--browser]``.
Two figures: throughput per CPU second of the exploring process (all its threads: what the view costs the
explorer itself, robust to other load on the machine), and the median over rounds of wall-clock throughput
with view / without in adjacent runs (what a user sees, noisy on a busy machine).
``--browser`` also keeps a headless Chromium on the view's page (needs chromium and chromium-driver). Also
printed: the CPU the view's child process and the browser used while the view was fed [cores].
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext, suppress
from pathlib import Path
from typing import Any

import numpy as np
import psutil
from numpy.typing import NDArray

from gbds import Robot, load_robot
from gbds.viewer import LiveView

# --browser imports tests.browser (the headless Chromium, kept with the tests, outside the package): run as
# ``python scripts/bench_view.py``, only the script's own folder is on the path, not the repo root
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def explore(
    robot: Robot, seconds: float, every: int, observer: LiveView | None, seed: int
) -> tuple[int, float]:
    """Samples done in ``seconds`` of wall time by the learner-free loop, and the CPU time it took [s]."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower, robot.upper
    scale = 0.02 * (hi - lo)
    block: dict[str, NDArray[Any]] = {
        "q": np.empty((every, robot.n_joints)),
        "x": np.empty((every, robot.n_task)),
        "x_star": np.empty((every, robot.n_task)),
        "weight": np.empty(every),
        "event": np.zeros(every, np.uint8),
    }
    q = robot.home.copy()
    t = 0
    cpu = time.process_time()
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        steps = rng.standard_normal((every, robot.n_joints)) * scale
        for i in range(every):
            q += steps[i]
            np.clip(q, lo, hi, out=q)
            x = robot.fk_unchecked(q)
            block["q"][i] = q
            block["x"][i] = x
            block["x_star"][i] = x
            block["weight"][i] = 1.0
        t += every
        if observer is not None:
            observer.update(t, block)
    return t, time.process_time() - cpu


def cpu_seconds(pids: list[int]) -> float:
    """User + system CPU time [s] of these processes and their descendants."""
    total = 0.0
    for pid in pids:
        with suppress(psutil.NoSuchProcess):
            root = psutil.Process(pid)
            for p in [root, *root.children(recursive=True)]:
                with suppress(psutil.NoSuchProcess):
                    t = p.cpu_times()
                    total += t.user + t.system
    return total


@contextmanager
def browser(url: str) -> Iterator[int]:
    """A headless Chromium showing ``url`` for the duration; yields chromedriver's pid (Chromium's parent)."""
    from tests.browser import headless_chromium

    with headless_chromium(1000, 700) as driver:
        driver.get(url)
        yield driver.service.process.pid


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--robot", default="coman")
    parser.add_argument("--seconds", type=float, default=1.0, help="wall time per run [s]")
    parser.add_argument("--rounds", type=int, default=12, help="pairs of runs without and with the view")
    parser.add_argument("--every", type=int, default=250, help="samples per observer call, as explore's")
    parser.add_argument("--max-rate", type=float, default=20.0, help="scene updates per second at most")
    parser.add_argument("--browser", action="store_true", help="keep a headless Chromium on the page")
    args = parser.parse_args()

    robot = load_robot(args.robot)
    explore(robot, 1.0, args.every, None, 0)  # warm-up: caches, frequency scaling
    rate = explore(robot, 1.0, args.every, None, 0)[0]
    # the budget a run of this length would declare: the view thins its points to it
    total = int(rate * args.seconds * args.rounds)
    with LiveView(robot, total=total, max_rate=args.max_rate, announce=False) as view:
        with browser(view.url) if args.browser else nullcontext() as browser_pid:
            without, with_view = [], []
            cpu = {"without": [0, 0.0], "with": [0, 0.0]}  # samples, CPU seconds of this process
            child_cpu = browser_cpu = 0.0
            for r in range(args.rounds):
                n, c = explore(robot, args.seconds, args.every, None, r)
                without.append(n / args.seconds)
                cpu["without"][0] += n
                cpu["without"][1] += c
                before = cpu_seconds([view.pid]), cpu_seconds([browser_pid] if browser_pid else [])
                n, c = explore(robot, args.seconds, args.every, view, r)
                with_view.append(n / args.seconds)
                cpu["with"][0] += n
                cpu["with"][1] += c
                child_cpu += cpu_seconds([view.pid]) - before[0]
                browser_cpu += (cpu_seconds([browser_pid]) if browser_pid else 0.0) - before[1]
        points = view.n_points
    a, b = statistics.median(without), statistics.median(with_view)
    ratio = statistics.median(w / o for o, w in zip(without, with_view, strict=True))
    per_cpu = {k: n / c for k, (n, c) in cpu.items()}
    print(f"robot {robot.name} ({robot.n_joints} joints), observer every {args.every} samples, ", end="")
    print(f"view at most {args.max_rate:g} updates/s{', Chromium on the page' if args.browser else ''}")
    print(f"{args.rounds} rounds of {args.seconds:g} s without, then with the view; {points} points drawn")
    print(f"without view: median {a:,.0f} samples/s (runs: {', '.join(f'{v:,.0f}' for v in without)})")
    print(f"with view:    median {b:,.0f} samples/s (runs: {', '.join(f'{v:,.0f}' for v in with_view)})")
    print(
        f"per CPU second of the exploring process: {per_cpu['without']:,.0f} without, {per_cpu['with']:,.0f} "
        f"with the view: ratio {per_cpu['with'] / per_cpu['without']:.3f} "
        f"(the view costs {100 * (1 - per_cpu['with'] / per_cpu['without']):.1f}%)"
    )
    print(f"wall clock: ratio {ratio:.3f}, median of rounds (the view costs {100 * (1 - ratio):.1f}%)")
    busy = args.rounds * args.seconds
    print(f"CPU while fed: view's process {child_cpu / busy:.2f} cores", end="")
    print(f", browser {browser_cpu / busy:.2f} cores" if args.browser else "")
    print(f"machine: {psutil.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
