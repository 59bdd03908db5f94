"""SHA-256 digests of a fixed set of runs: the proof that a change kept every run's bits.

Run: ``python scripts/digests.py [--out digests.json] [--check digests.json]``. Explores Goal Babbling,
Direction Sampling and active Direction Sampling on COMAN (3x10^4 samples, seeds 0 and 1) and Direction
Sampling on panda (3x10^4 samples, seed 0) into temporary run folders, and digests, per run, the final
learner state, the samples and the learning curve; then the alpha volume of 10^6 motor-babbling points
of COMAN at R = 0.05 m. It uses only the public API, so the same script runs before and after a change
of the package's layout; ``--check`` compares with digests recorded earlier and exits 1 on a difference.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import gbds

RUNS = [
    ("coman", "gb", 0),
    ("coman", "gb", 1),
    ("coman", "ds", 0),
    ("coman", "ds", 1),
    ("coman", "active", 0),
    ("coman", "active", 1),
    ("panda", "ds", 0),
]
SAMPLES = 30_000
ALPHA_POINTS = 1_000_000
ALPHA_RADIUS = 0.05


def digest_arrays(arrays: Mapping[str, NDArray[Any]]) -> str:
    """SHA-256 over the arrays in key order: each key, dtype, shape and bytes."""
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(f"{key}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def digest_json(obj: Any) -> str:
    """SHA-256 of ``obj`` as canonical JSON (floats by their repr, which is exact)."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def run_digests(spec: str, method: str, seed: int, root: Path) -> dict[str, str]:
    """The digests of one run: learner state, samples and learning curve."""
    config = gbds.RunConfig(robot={"spec": spec}, method=method, samples=SAMPLES, seed=seed)
    result = gbds.explore(config, out=root / f"{spec}-{method}-{seed}")
    run = gbds.RunFolder.open(root / f"{spec}-{method}-{seed}")
    curve = [{k: v for k, v in e.items() if k != "seconds"} for e in result.evaluations]
    return {
        "learner": digest_arrays(result.learner.state()),
        "samples": digest_arrays(run.samples()),
        "curve": digest_json(curve),
    }


def alpha_digest() -> dict[str, Any]:
    """The alpha volume of 10^6 motor-babbling points of COMAN (seed 0) and a digest of its tetrahedra."""
    points = gbds.motor_babbling(gbds.load_robot("coman"), ALPHA_POINTS, rng=0)
    shape = gbds.alpha_volume(points, ALPHA_RADIUS)
    tets = np.sort(np.sort(shape.tetrahedra, axis=1).view("i4,i4,i4,i4"), axis=0).view(np.int32)
    return {
        "volume_m3": shape.volume,
        "points": hashlib.sha256(np.ascontiguousarray(points).tobytes()).hexdigest(),
        "tetrahedra": hashlib.sha256(np.ascontiguousarray(tets).tobytes()).hexdigest(),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, help="write the digests to this JSON file")
    parser.add_argument("--check", type=Path, help="compare with the digests in this JSON file")
    args = parser.parse_args()
    digests: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for spec, method, seed in RUNS:
            name = f"{spec}/{method}/seed{seed}"
            digests[name] = run_digests(spec, method, seed, Path(tmp))
            print(name, " ".join(f"{k}={v[:16]}" for k, v in digests[name].items()), flush=True)
    digests["alpha"] = alpha_digest()
    print("alpha", json.dumps(digests["alpha"]))
    if args.out:
        args.out.write_text(json.dumps(digests, indent=2) + "\n")
    if args.check:
        recorded = json.loads(args.check.read_text())
        differ = sorted(k for k in recorded.keys() | digests.keys() if recorded.get(k) != digests.get(k))
        if differ:
            print("DIFFERENT:", ", ".join(differ))
            return 1
        print(f"identical to {args.check}: {len(digests)} entries")
    return 0


if __name__ == "__main__":
    sys.exit(main())
