"""Do planned poses calibrate better than random ones? A paired comparison over many seeds.

    python scripts/bench_planning.py [--seeds 20] [--pool 400] [--poses 25] [--repeats 5] [--validation 50]

Per seed: a candidate pool (:func:`mdhcal.analysis.planning.candidate_pool`) on the shipped arm
with the sphere at (60, 40, 100) mm in the flange; ``--poses`` planned poses
(:func:`mdhcal.analysis.planning.plan_poses`, D-optimal) against as many random ones from the same
pool. Both sets are measured on the "true" robot (the paper's Table 5 errors) with 0.01 mm tracker
noise and identified; the RMSE of the calibrated model on ``--validation`` other random poses
measured exactly (noise 0) is the model's error rather than the tracker's noise floor. The
identification noise is averaged over ``--repeats`` draws per set so that the paired comparison
judges the poses, not one noise sample.

Printed: per seed the two RMSEs and condition numbers, then the means, the relative improvement and
the wins out of the seeds. Reference (20 seeds, defaults): planned 0.0093 mm, random 0.0114 mm
(18 % lower), planned better in 19/20, condition number 16 against 23. Run time: about 20 s on one core.
"""

from __future__ import annotations

import argparse

import numpy as np

from mdhcal import MdhRobot, load_default_table
from mdhcal.analysis.planning import candidate_pool, plan_poses, pool_information
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.simulation import sample_poses, simulate_measurements, true_table
from mdhcal.units import MM

TARGET_OFFSET = np.array([0.060, 0.040, 0.100])  # [m] target sphere in the flange frame
NOISE_MM = 0.01  # tracker noise std per axis [mm]


def validation_rmse(nominal, true_robot, q, validation, rng: np.random.Generator, repeats: int) -> float:
    """Mean over noise draws of the RMSE [m] of the model calibrated on poses ``q`` on exact ``validation`` points."""
    out = []
    for _ in range(repeats):
        data = simulate_measurements(true_robot, q, rng, noise_mm=NOISE_MM, target_offsets=[TARGET_OFFSET])
        result = identify(build_identification_problem(nominal, data))
        errors = residuals_in_base(result.corrected_robot(nominal), validation, result.target_offsets)
        out.append(np.sqrt(np.mean(np.sum(errors**2, axis=-1))))
    return float(np.mean(out))


def compare(seed: int, pool_size: int, poses: int, repeats: int, n_validation: int) -> tuple[float, ...]:
    """One seed: (RMSE planned [m], RMSE random [m], condition number planned, condition number random)."""
    table = load_default_table()
    nominal = MdhRobot.from_table(table, TARGET_OFFSET)
    true_robot = nominal.with_table(true_table(table, "table5")[0])
    rng = np.random.default_rng(seed)
    pool = candidate_pool(table, pool_size, rng, target_offset=TARGET_OFFSET, robot=nominal)
    plan = plan_poses(nominal, pool, poses)
    random_idx = rng.choice(len(pool), poses, replace=False)
    validation_q = sample_poses(table, n_validation, rng, robot=nominal)
    validation = simulate_measurements(true_robot, validation_q, rng, noise_mm=0.0, target_offsets=[TARGET_OFFSET])
    planned = validation_rmse(nominal, true_robot, plan.q, validation, rng, repeats)
    random = validation_rmse(nominal, true_robot, pool[random_idx], validation, rng, repeats)
    cond_random = pool_information(nominal, pool).scores(random_idx)["condition_number"]
    return planned, random, plan.condition_number, cond_random


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="number of seeds (0, 1, ...)")
    parser.add_argument("--pool", type=int, default=400, help="candidate pool size")
    parser.add_argument("--poses", type=int, default=25, help="poses planned, and drawn at random")
    parser.add_argument("--repeats", type=int, default=5, help="noise draws per pose set")
    parser.add_argument("--validation", type=int, default=50, help="exact validation poses")
    args = parser.parse_args(argv)

    print(f"{'seed':>4} {'RMSE planned [mm]':>18} {'RMSE random [mm]':>17} {'cond planned':>13} {'cond random':>12}")
    rows = []
    for seed in range(args.seeds):
        row = compare(seed, args.pool, args.poses, args.repeats, args.validation)
        rows.append(row)
        print(f"{seed:>4} {row[0] / MM:>18.4f} {row[1] / MM:>17.4f} {row[2]:>13.1f} {row[3]:>12.1f}", flush=True)
    table = np.array(rows)
    wins = int(np.sum(table[:, 0] < table[:, 1]))
    improvement = 1.0 - table[:, 0].mean() / table[:, 1].mean()
    print(
        f"mean validation RMSE: planned {table[:, 0].mean() / MM:.4f} mm, random {table[:, 1].mean() / MM:.4f} mm "
        f"({100 * improvement:.1f} % lower)\n"
        f"mean condition number: planned {table[:, 2].mean():.1f}, random {table[:, 3].mean():.1f} "
        f"(planned lower in {int(np.sum(table[:, 2] < table[:, 3]))}/{args.seeds})\n"
        f"planned poses calibrate better in {wins}/{args.seeds} seeds"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
