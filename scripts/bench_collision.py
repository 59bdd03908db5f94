"""The geometric model of issue 26 against coal, per posture (docs/collisions.md, "The geometric model").

Run: ``python scripts/bench_collision.py [--robots panda,coman] [--postures 4000] [--rounds 3]
[--cover-error 0.03]``. For each robot, on the same uniform postures (seeded), in one process:

- the shapes: spheres (a mesh's cover), boxes, cylinders, and the pairs the collision matrix checks;
- how much fatter than each mesh its cover is: per sphere, the farthest a point of it lies from the mesh's
  convex hull (max and mean over the spheres);
- the time per posture of ``distances`` (every pair's lower bound), of coal's check (``in_collision``: the
  broad phase, first contact) and of coal's distances on every checked pair (``computeDistances``), the
  best of ``--rounds`` interleaved rounds, CPU time, one thread; the ratios are what counts on a shared
  machine;
- the postures coal finds in collision that the shapes pass (must be 0), and the fraction of the postures
  coal finds free that the shapes refuse (the issue's floor: at most 10 %).
"""

from __future__ import annotations

import argparse
import os

for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import time
from collections.abc import Callable

import coal
import numpy as np
import pinocchio as pin

from gbds._typing import FloatArray
from gbds.robot._shape_kernels import BOX, CYLINDER, SPHERE, distances
from gbds.robot.collision_coal import CoalBackend
from gbds.robot.collision_shapes import mesh_triangles, shape_set
from gbds.robot.geometry import reduced_geometry
from gbds.robot.loading import load_robot
from gbds.robot.model import Robot
from gbds.robot.sphere_cover import DEFAULT_COVER_ERROR, cover_excess, sphere_cover

#: The issue's floor: the cover refuses at most this fraction of the postures coal finds free.
REFUSAL_FLOOR = 0.10


def _per_posture(fn: Callable[[FloatArray], object], Q: FloatArray) -> float:
    """CPU time per posture of fn over Q [us]."""
    start = time.process_time()
    for q in Q:
        fn(q)
    return (time.process_time() - start) / len(Q) * 1e6


def _excess(robot: Robot, error: float) -> tuple[int, float, float]:
    """The spheres of the robot's mesh covers, and their largest and mean reach beyond the meshes [m]."""
    _, geometry = reduced_geometry(robot, pin.GeometryType.COLLISION)
    reach: list[float] = []
    for g in geometry.geometryObjects:
        if isinstance(g.geometry, coal.BVHModelBase | coal.ConvexBase):
            vertices, triangles = mesh_triangles(g.geometry)
            centres, radii = sphere_cover(vertices, triangles, error)
            reach += cover_excess(vertices, centres, radii).tolist()
    return len(reach), max(reach, default=0.0), float(np.mean(reach)) if reach else 0.0


def bench(name: str, postures: int, rounds: int, error: float) -> dict[str, float]:
    """The figures of one robot (the module's list)."""
    robot = load_robot(name)
    checker = CoalBackend(robot)
    shapes = shape_set(robot, "self", matrix=checker.matrix, cover_error=error)
    model, geometry = checker.geometry_model
    data, gdata = model.createData(), pin.GeometryData(geometry)
    Q = robot.sample(postures, np.random.default_rng(0))
    distances(Q[0], shapes)  # compiled before the clock starts

    def coal_distances(q: FloatArray) -> None:
        pin.computeDistances(model, data, geometry, gdata, robot.to_pinocchio(q))

    best = {"shapes": np.inf, "coal_check": np.inf, "coal_distances": np.inf}
    for _ in range(rounds):
        best["shapes"] = min(best["shapes"], _per_posture(lambda q: distances(q, shapes), Q))
        best["coal_check"] = min(best["coal_check"], _per_posture(checker.in_collision_unchecked, Q))
        best["coal_distances"] = min(best["coal_distances"], _per_posture(coal_distances, Q))
    coal_hit = checker.in_collision_batch(Q)
    ours_hit = np.array([distances(q, shapes).min() <= 0 for q in Q])
    spheres, excess_max, excess_mean = _excess(robot, error)
    kinds = shapes.kind
    return {
        "spheres": int(np.sum(kinds == SPHERE)),
        "cover_spheres": spheres,
        "boxes": int(np.sum(kinds == BOX)),
        "cylinders": int(np.sum(kinds == CYLINDER)),
        "pairs": len(shapes.pairs),
        "excess_max_mm": 1e3 * excess_max,
        "excess_mean_mm": 1e3 * excess_mean,
        "shapes_us": best["shapes"],
        "coal_check_us": best["coal_check"],
        "coal_distances_us": best["coal_distances"],
        "coal_colliding": float(coal_hit.mean()),
        "missed": int(np.sum(coal_hit & ~ours_hit)),
        "refused_of_free": float(ours_hit[~coal_hit].mean()),
    }


def main(argv: list[str] | None = None) -> None:
    """Print the figures of each robot."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="panda,coman")
    parser.add_argument("--postures", type=int, default=4000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--cover-error", type=float, default=DEFAULT_COVER_ERROR)
    args = parser.parse_args(argv)
    for name in args.robots.split(","):
        f = bench(name, args.postures, args.rounds, args.cover_error)
        print(
            f"{name}: {f['spheres']} spheres ({f['cover_spheres']} in mesh covers), {f['boxes']} boxes, "
            f"{f['cylinders']} cylinders, {f['pairs']} pairs; cover excess max {f['excess_max_mm']:.1f} mm, "
            f"mean {f['excess_mean_mm']:.1f} mm"
        )
        print(
            f"  per posture: shapes {f['shapes_us']:.1f} us, coal check {f['coal_check_us']:.1f} us "
            f"({f['shapes_us'] / f['coal_check_us']:.2f}x), coal distances {f['coal_distances_us']:.1f} us "
            f"({f['shapes_us'] / f['coal_distances_us']:.2f}x)"
        )
        verdict = "met" if f["refused_of_free"] <= REFUSAL_FLOOR else "NOT met"
        print(
            f"  coal colliding {f['coal_colliding']:.3f}; missed by the shapes {f['missed']}; refused of the "
            f"free {f['refused_of_free']:.3f} (floor {REFUSAL_FLOOR}: {verdict})"
        )


if __name__ == "__main__":
    main()
