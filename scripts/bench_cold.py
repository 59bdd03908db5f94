"""Benchmark of a first run: ``gbds explore`` with empty caches, then again with the caches it left.

Run: ``python scripts/bench_cold.py [--runs 1] [-- EXPLORE OPTIONS]`` (default ``coman``, the README's
first command). Each round makes new, empty ``NUMBA_CACHE_DIR`` and ``GBDS_CACHE_DIR`` folders, runs
``python -m gbds.cli explore ...`` in a subprocess twice (cold, then warm) and reports when its first
output line came and when it ended [s], and the CPU time the cold run used (user + system [s]: on a shared
machine far steadier than the wall time, which the other processes stretch), beside the time of ``python
-c "import gbds.cli.main"`` measured in the same round (the imports every command pays): the ratios to it
are what to compare across loads. ``--events S`` runs one cold ``gbds explore`` more, with numba's compile
events recorded (``numba:compile``: one per kernel compiled, its callees' nested inside), and lists those
of at least S seconds where each ended, callees indented under their caller, with the CPU time of each,
and LLVM's share of it (its function passes, its module passes over each kernel with its callees linked
in, its machine code): where a first run's time goes. ``--ahead`` measures compiling the block kernel in
a second process (an experiment: a child given the block's arguments, recorded in an earlier cold run of
the same command, compiles it into the shared cache while the run builds the robot and the map; the run
waits for it at its first block), against the same cold run without the child, in alternating order.
"""

from __future__ import annotations

import argparse
import os
import resource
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
from numba.core import codegen
llvm = {}
def timing(step):  # LLVM's CPU time in one of numba's code library's steps (numba 0.68's), by step
    run = getattr(codegen.JITCodeLibrary, step, None)
    if run is None:  # another numba: reported as nan
        llvm[step] = float("nan")
        return
    def timed(self, *args):
        c = time.process_time()
        try:
            return run(self, *args)
        finally:
            llvm[step] = llvm.get(step, 0.0) + time.process_time() - c
    setattr(codegen.JITCodeLibrary, step, timed)
for step in ("_optimize_functions", "_optimize_final_module", "_finalize_specific"):
    timing(step)
from gbds.cli.main import main
code = main(["explore", *sys.argv[1:]])
for depth, seconds, cpu, end, name in ended:
    print("EVENT", depth, seconds, cpu, end, name)
steps = ("_optimize_functions", "_optimize_final_module", "_finalize_specific")
print("LLVM", *(f"{llvm.get(s, 0.0):.2f}" for s in steps))
print("CPU", time.process_time())
sys.exit(code)
"""

#: A cold ``gbds explore`` (the pickle's path, then its arguments) that records the names of its block's
#: kernels and the arguments of its first block call in the pickle, for :data:`_AHEAD`'s child.
_RECORD = """
import pickle, sys
import gbds.runs._compiled as compiled
bind = compiled.block_for
def block_for(kernels, collide=compiled.no_collisions):
    bound = bind(kernels, collide)
    def first(*args):
        if not first.done:
            first.done = True
            used = (kernels.propose, kernels.observe, collide)
            names = [(k.py_func.__module__, k.py_func.__qualname__) for k in used]
            with open(sys.argv[1], "wb") as f:
                pickle.dump((names, args), f)
        return bound(*args)
    first.done = False
    return first
compiled.block_for = block_for
from gbds.cli.main import main
sys.exit(main(["explore", *sys.argv[2:]]))
"""

#: The child of :data:`_AHEAD`: compiles (and caches) the block kernel for the recorded arguments.
_CHILD = """
import importlib, pickle, sys, types
from gbds.runs._compiled import block_for
with open(sys.argv[1], "rb") as f:
    names, args = pickle.load(f)
propose, observe, collide = (getattr(importlib.import_module(m), n) for m, n in names)
bound = block_for(types.SimpleNamespace(propose=propose, observe=observe), collide)
bound(args[0], args[0], *args[2:])  # no samples: compiles only
"""

#: A cold ``gbds explore`` (the pickle's path, then its arguments) with :data:`_CHILD` started first; the
#: run waits for the child before its first block and prints how long it waited ("WAITED s").
_AHEAD = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", sys.argv[1], sys.argv[2]])
import gbds.runs._compiled as compiled
bind = compiled.block_for
def block_for(kernels, collide=compiled.no_collisions):
    if child.poll() is None:
        started = time.perf_counter()
        child.wait()
        print("WAITED", time.perf_counter() - started, flush=True)
    return bind(kernels, collide)
compiled.block_for = block_for
from gbds.cli.main import main
code = main(["explore", *sys.argv[3:]])
child.wait()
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
        env = cold_env(root)
        argv = [sys.executable, "-c", _EVENTS, *explore, "--quiet", "--out", "cold"]
        started = time.perf_counter()
        out = subprocess.run(argv, env=env, cwd=root, capture_output=True, text=True, check=True).stdout
        wall = time.perf_counter() - started
    cpu = next(float(line.split()[1]) for line in out.splitlines() if line.startswith("CPU "))
    llvm = next(line.split()[1:] for line in out.splitlines() if line.startswith("LLVM "))
    print(f"cold run with compile events: {wall:.1f} s, CPU {cpu:.1f} s")
    print(f"of it LLVM's CPU [s]: function passes {llvm[0]}, module passes {llvm[1]}, machine code {llvm[2]}")
    print("kernel compiled (first by), with its callees [s], its CPU time [s], ended at [s]")
    for line in out.splitlines():
        if line.startswith("EVENT "):
            _, depth, seconds, cpu_s, end, name = line.split()
            if float(seconds) >= at_least:
                times = f"{float(seconds):.2f}  {float(cpu_s):.2f}  {float(end):.1f}"
                print(f"{'  ' * int(depth)}{name}  {times}")


def cold_env(root: Path) -> dict[str, str]:
    """The environment of a cold run: new, empty numba and gbds caches in ``root``."""
    return {**os.environ, "NUMBA_CACHE_DIR": str(root / "numba"), "GBDS_CACHE_DIR": str(root / "gbds")}


def ahead(explore: list[str], runs: int) -> None:
    """Print cold runs without and with the block compiled in a second process (see :data:`_AHEAD`), one
    pair a round, the order alternating; the first round's run without records the child's arguments.

    Args:
        explore: ``gbds explore``'s arguments.
        runs: rounds.
    """
    print(f"gbds explore {' '.join(explore)}; load {os.getloadavg()[0]:.1f} at the start")
    print("round  run             end [s]  CPU [s], both processes  waited [s]  load at the end")
    with tempfile.TemporaryDirectory(prefix="gbds-ahead-") as keep:
        record = str(Path(keep) / "block.pickle")
        for r in range(runs):
            for with_child in (False, True) if r % 2 == 0 else (True, False):
                with tempfile.TemporaryDirectory(prefix="gbds-cold-") as tmp:
                    script = [_AHEAD, _CHILD] if with_child else [_RECORD]
                    argv = [sys.executable, "-c", *script, record, *explore, "--quiet"]
                    before = resource.getrusage(resource.RUSAGE_CHILDREN)
                    started = time.perf_counter()
                    out = subprocess.run(
                        argv, env=cold_env(Path(tmp)), cwd=tmp, capture_output=True, text=True, check=True
                    ).stdout
                    wall = time.perf_counter() - started
                    after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the run waits for its child
                    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
                    waited = sum(
                        float(line.split()[1]) for line in out.splitlines() if line.startswith("WAITED")
                    )
                    name, load = "with the child" if with_child else "without", os.getloadavg()[0]
                    print(f"{r:5d}  {name:14s}  {wall:7.2f}  {cpu:23.2f}  {waited:10.2f}  {load:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=1, help="rounds, each with new empty caches")
    parser.add_argument("--events", type=float, metavar="S", help="list the compile events of at least S s")
    parser.add_argument("explore", nargs="*", default=["coman"], help="gbds explore's arguments")
    parser.add_argument("--ahead", action="store_true", help="cold runs without and with the block ahead")
    args = parser.parse_args()
    if args.ahead:
        ahead(args.explore, args.runs)
        return
    if args.events is not None:
        events(args.explore, args.events)
        return
    print(f"gbds explore {' '.join(args.explore)}; load {os.getloadavg()[0]:.1f} at the start")
    print("round  imports [s]  cold: first line, end, CPU [s]  warm: first line, end [s]  cold end / imports")
    for r in range(args.runs):
        with tempfile.TemporaryDirectory(prefix="gbds-cold-") as tmp:
            root = Path(tmp)
            env = cold_env(root)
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
