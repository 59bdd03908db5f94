"""Benchmark of a first run: ``gbds explore`` with empty caches, then again with the caches it left.

Run: ``python scripts/bench_cold.py [--runs 1] [-- EXPLORE OPTIONS]`` (default ``coman``, the README's
first command). Each round makes new, empty ``NUMBA_CACHE_DIR`` and ``GBDS_CACHE_DIR`` folders, runs
``python -m gbds.cli explore ...`` in a subprocess twice (cold, then warm) and reports when its first
output line came and when it ended [s], and the CPU time the cold run used (user + system [s]: on a shared
machine far steadier than the wall time, which the other processes stretch), beside the time of ``python
-c "import gbds.cli.main"`` measured in the same round (the imports every command pays): the ratios to it
are what to compare across loads. ``--events S`` runs one cold ``gbds explore`` more, with numba's compile
events recorded (``numba:compile``: one per kernel compiled, its callees' nested inside), and lists those
of at least S seconds where each ended, callees indented under their caller, with the CPU time of each:
where a first run's time goes.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(argv: list[str], env: dict[str, str], cwd: Path) -> tuple[float, float, float]:
    """(seconds to the first line on stdout or stderr, seconds to the end, CPU seconds) of a command."""
    started = time.perf_counter()
    proc = subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, cwd=cwd, bufsize=0
    )
    assert proc.stdout is not None
    first = None
    while chunk := proc.stdout.read(4096):  # unbuffered: returns what the child wrote so far
        if first is None and chunk.strip():
            first = time.perf_counter() - started
    _, status, usage = os.wait4(proc.pid, 0)
    end = time.perf_counter() - started
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(argv)} failed with exit code {os.waitstatus_to_exitcode(status)}")
    return (end if first is None else first), end, usage.ru_utime + usage.ru_stime


#: A cold ``gbds explore`` (its arguments on the command line) that prints numba's compile events at its
#: end, one line each: "EVENT depth seconds cpu end kernel", ``cpu`` its CPU seconds, ``end`` the seconds
#: from the start.
_EVENTS = """
import sys, time
from numba.core import event
started, running, ended = time.perf_counter(), [], []
class Listener(event.Listener):
    def on_start(self, ev):
        running.append((ev.data["dispatcher"].py_func, time.perf_counter(), time.process_time()))
    def on_end(self, ev):
        f, t, c = running.pop()
        now, cpu = time.perf_counter(), time.process_time() - c
        ended.append((len(running), now - t, cpu, now - started, f"{f.__module__}.{f.__qualname__}"))
event.register("numba:compile", Listener())
from gbds.cli.main import main
code = main(["explore", *sys.argv[1:]])
for depth, seconds, cpu, end, name in ended:
    print("EVENT", depth, seconds, cpu, end, name)
print("CPU", time.process_time())
sys.exit(code)
"""


def events(explore: list[str], at_least: float) -> None:
    """Print the compile events of a cold run (see :data:`_EVENTS`).

    Args:
        explore: ``gbds explore``'s arguments.
        at_least: the shortest event listed [s].
    """
    with tempfile.TemporaryDirectory(prefix="gbds-cold-") as tmp:
        root = Path(tmp)
        env = {**os.environ, "NUMBA_CACHE_DIR": str(root / "numba"), "GBDS_CACHE_DIR": str(root / "gbds")}
        argv = [sys.executable, "-c", _EVENTS, *explore, "--quiet", "--out", "cold"]
        started = time.perf_counter()
        out = subprocess.run(argv, env=env, cwd=root, capture_output=True, text=True, check=True).stdout
        wall = time.perf_counter() - started
    cpu = next(float(line.split()[1]) for line in out.splitlines() if line.startswith("CPU "))
    print(f"cold run with compile events: {wall:.1f} s, CPU {cpu:.1f} s")
    print("kernel compiled (first by), with its callees [s], its CPU time [s], ended at [s]")
    for line in out.splitlines():
        if line.startswith("EVENT "):
            _, depth, seconds, cpu_s, end, name = line.split()
            if float(seconds) >= at_least:
                times = f"{float(seconds):.2f}  {float(cpu_s):.2f}  {float(end):.1f}"
                print(f"{'  ' * int(depth)}{name}  {times}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=1, help="rounds, each with new empty caches")
    parser.add_argument("--events", type=float, metavar="S", help="list the compile events of at least S s")
    parser.add_argument("explore", nargs="*", default=["coman"], help="gbds explore's arguments")
    args = parser.parse_args()
    if args.events is not None:
        events(args.explore, args.events)
        return
    print(f"gbds explore {' '.join(args.explore)}; load {os.getloadavg()[0]:.1f} at the start")
    print("round  imports [s]  cold: first line, end, CPU [s]  warm: first line, end [s]  cold end / imports")
    for r in range(args.runs):
        with tempfile.TemporaryDirectory(prefix="gbds-cold-") as tmp:
            root = Path(tmp)
            env = {**os.environ, "NUMBA_CACHE_DIR": str(root / "numba"), "GBDS_CACHE_DIR": str(root / "gbds")}
            imports = timed([sys.executable, "-c", "import gbds.cli.main"], env, root)[1]
            explore = [sys.executable, "-m", "gbds.cli", "explore", *args.explore]
            cold = timed([*explore, "--out", "cold"], env, root)
            warm = timed([*explore, "--out", "warm"], env, root)
            print(
                f"{r:5d}  {imports:11.2f}  {cold[0]:11.2f} {cold[1]:6.2f} {cold[2]:6.2f}"
                f"  {warm[0]:11.2f} {warm[1]:9.2f}  {cold[1] / imports:8.1f}"
            )
    print(f"load {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
