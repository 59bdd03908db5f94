"""Benchmark of the FK oracle: ``Robot.fk`` against bare Pinocchio calls, and ``fk_batch`` per sample.

Run: ``python scripts/bench_fk.py [--robot coman] [--batch 1000000]``. Ratios are against the bare
``pinocchio.forwardKinematics`` + ``updateFramePlacement`` cost measured in the same process.
"""

from __future__ import annotations

import argparse
import os
import time
import timeit

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import pinocchio as pin

from gbds import load_robot


def per_call(fns: dict[str, object], number: int, rounds: int = 15) -> dict[str, float]:
    """Best seconds per call of each function, the functions interleaved round by round.

    Interleaving gives every candidate the same share of a busy machine's quiet moments.
    """
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(rounds):
        for name, fn in fns.items():
            best[name] = min(best[name], timeit.timeit(fn, number=number) / number)  # type: ignore[arg-type]
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robot", default="coman")
    parser.add_argument("--batch", type=int, default=1_000_000)
    parser.add_argument("--calls", type=int, default=5_000)
    args = parser.parse_args()

    robot = load_robot(args.robot)
    model, data, fid = robot.model, robot.model.createData(), robot.frame_id
    q = robot.to_pinocchio(robot.sample(1, 0)[0])

    def bare() -> None:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, fid)

    qv = robot.sample(1, 0)[0]
    qlist = list(qv)
    t = per_call(
        {
            "bare": bare,
            "fk": lambda: robot.fk(qv),
            "unchecked": lambda: robot.fk_unchecked(qv),
            "list": lambda: robot.fk(qlist),
        },
        args.calls,
    )
    t_bare, t_fk, t_unchecked, t_list = t["bare"], t["fk"], t["unchecked"], t["list"]

    Q = robot.sample(args.batch, 1)
    robot.fk_batch(Q[:10])  # compile outside the timing
    t0 = time.perf_counter()
    robot.fk_batch(Q)
    t_batch = (time.perf_counter() - t0) / args.batch

    print(f"robot: {robot.name} ({robot.n_joints} joints, end-effector {robot.end_effector})")
    print(f"{'what':<44} {'us/call':>9} {'ratio':>7}")
    print(f"{'pinocchio forwardKinematics+updateFramePlacement':<44} {t_bare * 1e6:9.3f} {1.0:7.2f}")
    print(f"{'Robot.fk(q) (checks shape, finiteness)':<44} {t_fk * 1e6:9.3f} {t_fk / t_bare:7.2f}")
    print(f"{'Robot.fk_unchecked(q)':<44} {t_unchecked * 1e6:9.3f} {t_unchecked / t_bare:7.2f}")
    print(f"{'Robot.fk(list) (converts a Python list)':<44} {t_list * 1e6:9.3f} {t_list / t_bare:7.2f}")
    label = f"Robot.fk_batch, {args.batch} samples, per sample"
    print(f"{label:<44} {t_batch * 1e6:9.3f} {t_batch / t_bare:7.2f}")


if __name__ == "__main__":
    main()
