"""Benchmark of a first run: ``gbds explore`` with empty caches, then again with the caches it left.

Run: ``python scripts/bench_cold.py [--runs 1] [-- EXPLORE OPTIONS]`` (default ``coman``, the README's
first command). Each round makes new, empty ``NUMBA_CACHE_DIR`` and ``GBDS_CACHE_DIR`` folders, runs
``python -m gbds.cli explore ...`` in a subprocess twice (cold, then warm) and reports when its first
output line came and when it ended [s], beside the time of ``python -c "import gbds.cli.main"`` measured
in the same round (the imports every command pays): the ratios to it are what to compare across loads.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(argv: list[str], env: dict[str, str], cwd: Path) -> tuple[float, float]:
    """(seconds to the first line on stdout or stderr, seconds to the end) of a command."""
    started = time.perf_counter()
    proc = subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, cwd=cwd, bufsize=0
    )
    assert proc.stdout is not None
    first = None
    while chunk := proc.stdout.read(4096):  # unbuffered: returns what the child wrote so far
        if first is None and chunk.strip():
            first = time.perf_counter() - started
    if proc.wait() != 0:
        raise SystemExit(f"{' '.join(argv)} failed with exit code {proc.returncode}")
    end = time.perf_counter() - started
    return (end if first is None else first), end


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=1, help="rounds, each with new empty caches")
    parser.add_argument("explore", nargs="*", default=["coman"], help="gbds explore's arguments")
    args = parser.parse_args()
    print(f"gbds explore {' '.join(args.explore)}; load {os.getloadavg()[0]:.1f} at the start")
    print("round  imports [s]  cold: first line, end [s]  warm: first line, end [s]  cold end / imports")
    for r in range(args.runs):
        with tempfile.TemporaryDirectory(prefix="gbds-cold-") as tmp:
            root = Path(tmp)
            env = {**os.environ, "NUMBA_CACHE_DIR": str(root / "numba"), "GBDS_CACHE_DIR": str(root / "gbds")}
            imports = timed([sys.executable, "-c", "import gbds.cli.main"], env, root)[1]
            explore = [sys.executable, "-m", "gbds.cli", "explore", *args.explore]
            cold = timed([*explore, "--out", "cold"], env, root)
            warm = timed([*explore, "--out", "warm"], env, root)
            print(
                f"{r:5d}  {imports:11.2f}  {cold[0]:11.2f} {cold[1]:9.2f}  {warm[0]:11.2f} {warm[1]:9.2f}"
                f"  {cold[1] / imports:8.1f}"
            )
    print(f"load {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
