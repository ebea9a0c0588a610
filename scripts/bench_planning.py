"""Do planned poses calibrate better at the working poses than random ones? A paired comparison over seeds.

    python scripts/bench_planning.py [--seeds 6] [--pool 2000] [--poses 25] [--repeats 10]
                                     [--working workspace|region] [--validation 100] [--timing]
                                     [--errors table5|random]

Per seed: a candidate pool (:func:`mdhcal.analysis.candidates.candidate_pool`) on the shipped arm with
the sphere at (60, 40, 100) mm in the flange, and working poses: ``workspace`` draws them from the
whole workspace (the sampler of ``mdhcal simulate``), ``region`` from a work cell in front of the arm
(flange within x 1.2-2.2 m, |y| < 0.6 m, z 0.3-1.5 m). ``--poses`` poses planned by the ``rmse``
criterion for 200 working poses (:mod:`mdhcal.analysis.working`), by ``d`` (D-optimal), and as many
random ones from the same pool are each measured on the "true" robot (the paper's Table 5 errors) with
0.01 mm tracker noise and identified: simulate -> identify -> validate, the full pipeline. The RMSE of
the calibrated model is taken at ``--validation`` held-out working poses (other draws of the same
kind) measured exactly, so that it is the model's error and not the tracker's noise floor; it is
averaged over ``--repeats`` noise draws per set, so that the paired comparison judges the poses.

Printed: per seed the measured and predicted RMSEs of the three sets (comprehensive: the RMS of the
3-D error, sqrt(3) times the per-axis RMSE that the criterion states); then the mean ratio
rmse-planned / random, the seeds where the rmse plan wins, and with ``--timing`` the time of planning
50 poses out of 2000 by each criterion.

Reference (defaults, 6 seeds; issue 15 asks for at most 0.85 and better in 5 of 6):
- ``--working workspace``: rmse plan 0.0094 mm, d plan 0.0093 mm, random 0.0118 mm: 0.80x random,
  better in 6/6; the rmse and d plans are equal within the noise (predicted 0.0094 mm both).
- ``--working region``: rmse plan 0.0087 mm, d plan 0.0093 mm, random 0.0116 mm: 0.75x random, better
  in 6/6, and better than the d plan in 5/6.
- The predicted RMSEs agree with the measured ones to about 10 %.
Run time: about 3 minutes on one core (most of it the 180 identifications). ``--timing`` on the 2 shared cores:
d 1.8 s, rmse 3.3 s for 50 of 2000 poses.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mdhcal import MdhRobot, load_default_table
from mdhcal.analysis.candidates import candidate_pool
from mdhcal.analysis.information import pool_information
from mdhcal.analysis.planning import plan_poses
from mdhcal.analysis.working import working_criterion
from mdhcal.identification.problem import DEFAULT_PRIOR, build_identification_problem
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.simulation import sample_poses, simulate_measurements, true_table
from mdhcal.units import MM

TARGET_OFFSET = np.array([0.060, 0.040, 0.100])  # [m] target sphere in the flange frame
NOISE_MM = 0.01  # tracker noise std per axis [mm]
REGION = ((1.2, 2.2), (-0.6, 0.6), (0.3, 1.5))  # [m] the work cell of --working region, flange origin


def working_poses(table, robot: MdhRobot, n: int, rng: np.random.Generator, kind: str) -> np.ndarray:
    """``n`` working joint values [rad], shape (n, 6): from the whole workspace or from the work cell."""
    if kind == "workspace":
        return sample_poses(table, n, rng, robot=robot)
    found = np.zeros((0, table.n_joints))
    while len(found) < n:
        q = sample_poses(table, 20 * n, rng, robot=robot)
        flange = robot.flange_poses(q)[:, :3, 3]
        inside = np.all([(flange[:, k] >= lo) & (flange[:, k] <= hi) for k, (lo, hi) in enumerate(REGION)], axis=0)
        found = np.concatenate([found, q[inside]])
    return found[:n]


def validation_rmse(nominal, true_robot, q, validation, rng: np.random.Generator, repeats: int) -> float:
    """Mean over noise draws of the RMSE [m] of the model calibrated on poses ``q`` at the exact ``validation``."""
    out = []
    for _ in range(repeats):
        data = simulate_measurements(true_robot, q, rng, noise_mm=NOISE_MM, target_offsets=[TARGET_OFFSET])
        result = identify(build_identification_problem(nominal, data))
        errors = residuals_in_base(result.corrected_robot(nominal), validation, result.target_offsets)
        out.append(np.sqrt(np.mean(np.sum(errors**2, axis=-1))))
    return float(np.mean(out))


def compare(seed: int, args: argparse.Namespace) -> dict[str, tuple[float, float]]:
    """One seed: set name -> (measured, predicted) comprehensive validation RMSE [m] for rmse, d and random."""
    table = load_default_table()
    nominal = MdhRobot.from_table(table, TARGET_OFFSET)
    rng = np.random.default_rng(seed)
    truth = "table5" if args.errors == "table5" else "random"
    true_robot = nominal.with_table(true_table(table, truth, rng=np.random.default_rng(1000 + seed))[0])
    pool = candidate_pool(table, args.pool, rng, target_offset=TARGET_OFFSET, robot=nominal)
    planning = working_poses(table, nominal, 200, rng, args.working)
    held_out = working_poses(table, nominal, args.validation, rng, args.working)
    validation = simulate_measurements(true_robot, held_out, rng, noise_mm=0.0, target_offsets=[TARGET_OFFSET])
    sets = {
        "rmse": plan_poses(nominal, pool, args.poses, criterion="rmse", working=planning).indices,
        "d": plan_poses(nominal, pool, args.poses).indices,
        "random": rng.choice(len(pool), args.poses, replace=False),
    }
    info = pool_information(nominal, pool)
    judge = working_criterion(nominal, info, held_out, sigma=NOISE_MM * MM, prior=DEFAULT_PRIOR)
    out = {}
    for name, rows in sets.items():
        measured = validation_rmse(nominal, true_robot, pool[rows], validation, rng, args.repeats)
        predicted = judge.rmse(np.einsum("nrf,nrg->fg", info.blocks[rows], info.blocks[rows]))
        out[name] = (measured, np.sqrt(3.0) * predicted)  # per axis -> comprehensive, as measured
    return out


def timing() -> None:
    """Time of planning 50 of 2000 poses by each criterion, on one pool."""
    table = load_default_table()
    nominal = MdhRobot.from_table(table, TARGET_OFFSET)
    rng = np.random.default_rng(1)
    pool = candidate_pool(table, 2000, rng, target_offset=TARGET_OFFSET, robot=nominal)
    working = sample_poses(table, 200, rng, robot=nominal)
    for criterion in ("d", "rmse"):
        start = time.perf_counter()
        plan = plan_poses(nominal, pool, 50, criterion=criterion, working=working, rng=np.random.default_rng(0))
        print(
            f"planning 50 of 2000 poses, criterion {criterion}: {time.perf_counter() - start:.2f} s "
            f"(predicted RMSE {plan.predicted_rmse / MM:.5f} mm, least dexterity {plan.dexterity:.3f})"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6, help="number of seeds (0, 1, ...)")
    parser.add_argument("--pool", type=int, default=2000, help="candidate pool size")
    parser.add_argument("--poses", type=int, default=25, help="poses planned, and drawn at random")
    parser.add_argument("--repeats", type=int, default=10, help="noise draws per pose set")
    parser.add_argument("--working", choices=("workspace", "region"), default="workspace", help="working poses")
    parser.add_argument("--validation", type=int, default=100, help="held-out working poses, measured exactly")
    parser.add_argument("--timing", action="store_true", help="also time 50 of 2000 poses")
    parser.add_argument(
        "--errors", choices=("table5", "random"), default="table5", help="the true errors: Table 5, or random per seed"
    )
    args = parser.parse_args(argv)

    names = ("rmse", "d", "random")
    print(
        f"working poses: {args.working}; {args.poses} poses of {args.pool}; comprehensive validation RMSE [mm] "
        "measured (predicted)"
    )
    print(f"{'seed':>4}" + "".join(f"{name + ' plan' if name != 'random' else name:>22}" for name in names))
    rows = []
    for seed in range(args.seeds):
        row = compare(seed, args)
        rows.append([row[name][0] for name in names])
        cells = "".join(f"{row[n][0] / MM:>12.5f} ({row[n][1] / MM:.5f})" for n in names)
        print(f"{seed:>4}{cells}", flush=True)
    table = np.array(rows)
    ratio = table[:, 0].mean() / table[:, 2].mean()
    print(
        f"mean validation RMSE: rmse plan {table[:, 0].mean() / MM:.5f} mm, d plan {table[:, 1].mean() / MM:.5f} mm, "
        f"random {table[:, 2].mean() / MM:.5f} mm\n"
        f"rmse plan / random: {ratio:.3f} on average; rmse plan better in {int(np.sum(table[:, 0] < table[:, 2]))}"
        f"/{args.seeds} seeds (than the d plan in {int(np.sum(table[:, 0] < table[:, 1]))}/{args.seeds})"
    )
    if args.timing:
        timing()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
