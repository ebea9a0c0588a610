"""Time to plan measurement poses from candidate pools of growing size, on one core.

    python scripts/bench_poses.py [--poses 50] [--pools 1000 5000 20000] [--seed 0] [--tracker]

The pool is :func:`mdhcal.analysis.candidates.candidate_pool` on the shipped arm with the
sphere at (60, 40, 100) mm in the flange; smaller pools are the first rows of
the largest. The planning time covers everything :func:`mdhcal.analysis.planning.plan_poses`
does: the pool's Jacobian, the rank analysis, the greedy start and the
exchange. Target: 50 poses from 5,000 in under 10 s. BLAS is held to one
thread (set before numpy loads). With ``--tracker`` the time to build a
5,000-pose pool that faces a tracker at (3, -2, 1) m is printed too.
"""

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from mdhcal import MdhRobot, load_default_table  # noqa: E402
from mdhcal.analysis.candidates import candidate_pool  # noqa: E402
from mdhcal.analysis.information import pool_information  # noqa: E402
from mdhcal.analysis.planning import plan_poses  # noqa: E402

TARGET_OFFSET = (0.06, 0.04, 0.1)  # [m]
TRACKER = (3.0, -2.0, 1.0)  # [m] in the base frame


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=50, help="poses to plan")
    parser.add_argument("--pools", type=int, nargs="+", default=[1000, 5000, 20000], help="pool sizes")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tracker", action="store_true", help="also time a pool that faces a tracker")
    args = parser.parse_args(argv)

    table = load_default_table()
    robot = MdhRobot.from_table(table, TARGET_OFFSET)
    rng = np.random.default_rng(args.seed)
    start = time.perf_counter()
    pool = candidate_pool(table, max(args.pools), rng, target_offset=TARGET_OFFSET, robot=robot)
    print(f"pool of {len(pool)} candidates (no tracker) drawn in {time.perf_counter() - start:.2f} s")
    if args.tracker:
        start = time.perf_counter()
        candidate_pool(table, 5000, rng, tracker_position=TRACKER, target_offset=TARGET_OFFSET, robot=robot)
        print(f"pool of 5000 candidates facing a tracker at {TRACKER} m drawn in {time.perf_counter() - start:.2f} s")

    header = f"{'pool':>7} {'plan [s]':>9} {'log det':>9} {'O1':>7} {'cond':>7} {'swaps':>6}"
    print(f"{header} | random: {'log det':>8} {'cond':>7}")
    for size in args.pools:
        start = time.perf_counter()
        plan = plan_poses(robot, pool[:size], args.poses)
        seconds = time.perf_counter() - start
        info = pool_information(robot, pool[:size])
        random = [info.scores(rng.choice(size, args.poses, replace=False)) for _ in range(20)]
        print(
            f"{size:>7} {seconds:>9.2f} {plan.log_det:>9.2f} {plan.o1:>7.3f} {plan.condition_number:>7.2f} "
            f"{len(plan.history) - 1:>6} | {np.mean([r['log_det'] for r in random]):>16.2f} "
            f"{np.mean([r['condition_number'] for r in random]):>7.2f}"
        )
    print(f"identifiable: {len(plan.parameters)} parameters; held (dependent in the pool): {', '.join(plan.held)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
