"""Goal Babbling on poses (docs/orientation.md): the figures of issue 17, each as one command.

Run: ``python scripts/orientation.py EXPERIMENT [--seeds 0,1,2,3,4] [--samples N] [--json FILE]``:

- ``panda``: panda, ``task_axes="pose"``, the 81 poses of ``poses81`` (a 3x3x3 grid 10 cm apart around the
  home position times 3 orientations 20 deg apart), 10^5 samples; the learning curve from 10^3 to 10^5.
- ``coman``: COMAN's hand, ``pose``, the 45 poses reachable by construction (``reachable45``), 2x10^5.
- ``axis``: panda, ``task_axes="xyz+z"`` (position and the tool's approach axis) on ``poses81``, 5x10^4.
- ``heldout``: Unitree's z1 (a 6-DOF arm of example-robot-data that no test names; its gripper joint
  locked, home at its ``arm_up`` posture), ``pose``, ``reachable27``, 10^5.
- ``scale``: panda ``poses81`` at 10^5 samples for several orientation scales s [m/rad]: how the scale
  trades position for angle (the measurement behind the default; ``--radius`` for the other axis).

Each run is a real run folder in a temporary directory; the figures are the learning curve's final
evaluation on the training targets (noise off): mean position error [mm] and mean angle error [deg], the
mean and standard deviation over seeds.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from gbds import RunConfig, explore
from gbds.runs.folder import RunFolder

_Z1 = {"spec": "z1", "joints": [f"joint{i}" for i in range(1, 7)], "home": [0, 0.2618, -0.2618, 0, 0, 0]}
#: experiment -> (robot spec, task axes, targets, samples).
EXPERIMENTS: dict[str, tuple[dict[str, Any], str, str, int]] = {
    "panda": ({"spec": "panda"}, "pose", "poses81", 100_000),
    "coman": ({"spec": "coman"}, "pose", "reachable45", 200_000),
    "axis": ({"spec": "panda"}, "xyz+z", "poses81", 50_000),
    "heldout": (_Z1, "pose", "reachable27", 100_000),
    "scale": ({"spec": "panda"}, "pose", "poses81", 100_000),
}
#: The scales [m/rad] that ``scale`` compares.
SCALES = (0.1, 0.2, 0.3, 0.5)
#: The learning curve's budgets.
CURVE = (1_000, 3_000, 10_000, 30_000, 100_000, 200_000)


def curve(
    spec: dict[str, Any],
    axes: str,
    targets: str,
    samples: int,
    seed: int,
    scale: float | None,
    radius: float | None,
    folder: Path,
) -> list[dict[str, Any]]:
    """One Goal Babbling run; its learning curve on the training targets.

    Args:
        spec: the robot (``load_robot``'s arguments).
        axes: the task axes.
        targets: the training (and evaluation) target set.
        samples: the budget.
        seed: the run's seed.
        scale: the orientation scale s [m/rad], or None for gbds's default.
        radius: the map's radius d [m], or None for gbds's default.
        folder: where the run folder goes.

    Returns:
        The evaluations: ``samples``, ``mean_error_m``, ``mean_angle_error_deg``, ...
    """
    robot: dict[str, Any] = {**spec, "task_axes": axes}
    if scale is not None:
        robot["orientation_scale"] = scale
    config = RunConfig(
        robot=robot,
        method="gb",
        samples=samples,
        seed=seed,
        targets=targets,
        eval_every=min(samples, 1_000),
        radius=radius,
    )
    out = folder / f"{spec['spec']}-{axes}-{scale}-{radius}-{seed}-{samples}"
    explore(config, out=out, progress=None)
    evaluations: list[dict[str, Any]] = RunFolder.open(out).metrics()["evaluations"]
    return evaluations


def _at(evaluations: list[dict[str, Any]], samples: int) -> dict[str, Any]:
    return next(e for e in evaluations if e["samples"] == samples)


def _mean_std(values: list[float]) -> str:
    return f"{np.mean(values):.2f} ± {np.std(values):.2f}"


def report(
    name: str, seeds: list[int], samples: int | None, scale: float | None, radius: float | None, folder: Path
) -> dict[str, Any]:
    """Run one experiment over the seeds and print its table.

    Args:
        name: the experiment, a key of EXPERIMENTS.
        seeds: the runs' seeds.
        samples: the budget (None: the experiment's).
        scale: the orientation scale [m/rad] (None: gbds's default; ``scale`` compares SCALES).
        radius: the map's radius d [m] (None: gbds's default).
        folder: where the run folders go.

    Returns:
        The figures per scale and budget, JSON-ready.
    """
    spec, axes, targets, default = EXPERIMENTS[name]
    samples = samples or default
    scales = SCALES if name == "scale" else (scale,)
    rows: dict[str, Any] = {}
    for s in scales:
        runs = [curve(spec, axes, targets, samples, seed, s, radius, folder) for seed in seeds]
        budgets = sorted({b for b in CURVE if b < samples} | {samples})
        table = {
            str(b): {
                "mean_error_mm": [1e3 * _at(r, b)["mean_error_m"] for r in runs],
                "mean_angle_error_deg": [_at(r, b)["mean_angle_error_deg"] for r in runs],
                "max_error_mm": [1e3 * _at(r, b)["max_error_m"] for r in runs],
                "max_angle_error_deg": [_at(r, b)["max_angle_error_deg"] for r in runs],
            }
            for b in budgets
        }
        rows[str(s)] = table
        print(f"{name}: {spec['spec']} {axes} on {targets}, scale {s or 'default'}, seeds {seeds}")
        header = ("samples", "mean error [mm]", "mean angle [deg]", "max [mm]", "max [deg]")
        print(f"{header[0]:>8} {header[1]:>18} {header[2]:>18} {header[3]:>14} {header[4]:>14}")
        for b in budgets:
            t = table[str(b)]
            print(
                f"{b:8d} {_mean_std(t['mean_error_mm']):>18} {_mean_std(t['mean_angle_error_deg']):>18} "
                f"{_mean_std(t['max_error_mm']):>14} {_mean_std(t['max_angle_error_deg']):>14}",
                flush=True,
            )
    return {
        "experiment": name,
        "robot": spec,
        "task_axes": axes,
        "targets": targets,
        "seeds": seeds,
        "rows": rows,
    }


def main() -> None:
    """Parse the options and run the experiments."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiments", help=f"comma-separated, of {', '.join(EXPERIMENTS)}")
    parser.add_argument("--seeds", default="0,1,2,3,4")
    parser.add_argument("--samples", type=lambda v: int(float(v)), help="override the experiment's budget")
    parser.add_argument("--scale", type=float, help="orientation scale s [m/rad] (default: gbds's)")
    parser.add_argument("--radius", type=float, help="the map's radius d [m] (default: gbds's)")
    parser.add_argument("--json", type=Path, help="write the figures to this JSON file")
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.experiments.split(","):
            if name not in EXPERIMENTS:
                parser.error(f"unknown experiment {name!r}: choose from {', '.join(EXPERIMENTS)}")
            results.append(report(name, seeds, args.samples, args.scale, args.radius, Path(tmp)))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
