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
in, its machine code): where a first run's time goes. ``--ahead`` measures ``gbds explore --compile-ahead on``
(the block kernel compiled in a second process, :mod:`gbds.runs.ahead`) against ``--compile-ahead off``,
in pairs of alternating order, with the CPU time of the run and of its second process apiece, then lists
the kernels each process compiled in one cold run more, and those both did (none, by design).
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

#: A cold ``gbds explore`` (its arguments on the command line) that prints, on stderr, how long its first
#: block waited for the block's compilation in the second process and the run's CPU time then ("WAITED s
#: ok cpu"), and at its end the CPU time of its children ("CHILD cpu": the second process's).
_AHEAD = """
import resource, sys, time
import gbds.runs.ahead as ahead
wait = ahead.BlockAhead.wait
def timed(self):
    started = time.perf_counter()
    ok = wait(self)
    print("WAITED", time.perf_counter() - started, ok, time.process_time(), file=sys.stderr, flush=True)
    return ok
ahead.BlockAhead.wait = timed
from gbds.cli.main import main
code = main(["explore", *sys.argv[1:]])
child = resource.getrusage(resource.RUSAGE_CHILDREN)
print("CHILD", child.ru_utime + child.ru_stime, file=sys.stderr)
sys.exit(code)
"""

#: A ``sitecustomize`` that records the kernels numba compiles in each process that imports it (the run
#: and its second process, through ``PYTHONPATH``), one file per process in the folder of the environment
#: variable ``BENCH_COLD_LISTING``: "module.name" per line.
_LISTING = """
import atexit, os
from numba.core import event
names = []
class Listener(event.Listener):
    def on_start(self, ev):
        pass
    def on_end(self, ev):
        f = ev.data["dispatcher"].py_func
        names.append(f"{f.__module__}.{f.__qualname__}")
event.register("numba:compile", Listener())
def write():
    with open(os.path.join(os.environ["BENCH_COLD_LISTING"], f"{os.getpid()}-{os.getppid()}"), "w") as f:
        f.write("\\n".join(names))
atexit.register(write)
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
    """Print cold runs without and with the block compiled in a second process (``--compile-ahead off``
    and ``on``), one pair a round, the order alternating, with the CPU times of the run and of the second
    process, how long the run waited for it and its CPU time when it began to; then one cold run more
    with the kernels each process compiled, and those both compiled.

    Args:
        explore: ``gbds explore``'s arguments.
        runs: rounds.
    """
    print(f"gbds explore {' '.join(explore)}; load {os.getloadavg()[0]:.1f} at the start")
    print(
        "round  run             end [s]  CPU: run, second process [s]  "
        "waited [s] (compiled by it, run's CPU then)  load"
    )
    for r in range(runs):
        for mode in ("off", "on") if r % 2 == 0 else ("on", "off"):
            with tempfile.TemporaryDirectory(prefix="gbds-cold-") as tmp:
                argv = [sys.executable, "-c", _AHEAD, *explore, "--quiet", "--compile-ahead", mode]
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                started = time.perf_counter()
                proc = subprocess.run(argv, env=cold_env(Path(tmp)), cwd=tmp, capture_output=True, text=True)
                wall = time.perf_counter() - started
                if proc.returncode != 0:
                    raise SystemExit(f"the run failed: {proc.stderr[-2000:]}")
                lines = [line.split() for line in proc.stderr.splitlines()]
                child = next(float(w[1]) for w in lines if w and w[0] == "CHILD")
                waited = next((w[1:] for w in lines if w and w[0] == "WAITED"), None)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the run's and its child's
                cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime - child
                wait = (
                    "" if waited is None else f"{float(waited[0]):6.2f} ({waited[1]}, {float(waited[2]):.2f})"
                )
                name, load = "with the child" if mode == "on" else "without", os.getloadavg()[0]
                print(f"{r:5d}  {name:14s}  {wall:7.2f}  {cpu:8.2f} {child:8.2f}  {wait:30s}  {load:.1f}")
    listing(explore)


def compiled_by(explore: list[str], root: Path) -> tuple[set[str], set[str]]:
    """The kernels a cold ``gbds explore --compile-ahead on`` and its second process each compiled (numba's
    compile events, :data:`_LISTING`), run in ``root`` with new, empty caches there.

    Args:
        explore: ``gbds explore``'s arguments.
        root: an empty folder, the run's working folder.

    Returns:
        The run's kernels and the second process's, "module.name" each.
    """
    (root / "site").mkdir()
    (root / "site" / "sitecustomize.py").write_text(_LISTING)
    (root / "listing").mkdir()
    env = cold_env(root)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(root / "site"), env.get("PYTHONPATH")) if p)
    env["BENCH_COLD_LISTING"] = str(root / "listing")
    argv = [sys.executable, "-m", "gbds.cli", "explore", *explore, "--quiet", "--compile-ahead", "on"]
    proc = subprocess.run(argv, env=env, cwd=root, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"the run failed: {proc.stderr[-2000:]}")
    # each file is named "pid-ppid": the child's parent is the run
    ids = [tuple(f.name.split("-")) for f in (root / "listing").iterdir()]
    if len(ids) != 2:
        raise SystemExit(f"{len(ids)} processes recorded compile events (expected the run and its child)")
    first, second = ids
    run_ids, child_ids = (first, second) if second[1] == first[0] else (second, first)
    if child_ids[1] != run_ids[0]:
        raise SystemExit("the two processes that recorded compile events are not a run and its child")
    run_file, child_file = (root / "listing" / "-".join(i) for i in (run_ids, child_ids))
    return set(run_file.read_text().split()), set(child_file.read_text().split())


def listing(explore: list[str]) -> None:
    """Print the kernels a cold run with the block ahead and its second process each compiled, and those
    both compiled (:func:`compiled_by`).

    Args:
        explore: ``gbds explore``'s arguments.
    """
    with tempfile.TemporaryDirectory(prefix="gbds-cold-") as tmp:
        run, child = compiled_by(explore, Path(tmp))
    print(f"kernels compiled: by the run {len(run)}, by the second process {len(child)}")
    print(f"  by the second process: {', '.join(sorted(n.rsplit('.', 1)[-1] for n in child))}")
    print(f"  by both: {', '.join(sorted(run & child)) or 'none'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=1, help="rounds, each with new empty caches")
    parser.add_argument("--events", type=float, metavar="S", help="list the compile events of at least S s")
    parser.add_argument("explore", nargs="*", default=["coman"], help="gbds explore's arguments")
    parser.add_argument("--ahead", action="store_true", help="cold runs with and without --compile-ahead")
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
