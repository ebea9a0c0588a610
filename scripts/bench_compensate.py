"""Throughput of corrected joint commands on the Table 5 robot.

    python scripts/bench_compensate.py [--targets 10000] [--seed 1]

Nominal program: uniform random joint targets inside the limits (singular and
out-of-reach poses included, so some rows are rightly not ok). The calibrated
model is the nominal arm with the paper's Table 5 errors; the measured point is
at (60, 40, 100) mm in the flange. Prints corrected commands per second on one
core, the status counts and the accuracy of the ok rows; then the same with a
synthetic gravity-compliance deflection hook (dq = c tau_gravity(q)).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from mdhcal import MdhRobot, load_default_table
from mdhcal.calibration.compensation import (
    CompensationResult,
    Deflection,
    cartesian_target_columns,
    solve_joint_commands,
)
from mdhcal.identification.parameters import PAPER_TABLE5_MM_DEG, ParameterSet, apply_errors

TARGET_OFFSET = (0.06, 0.04, 0.1)  # [m]
COMPLIANCE = 2e-7  # [rad/(N m)] per joint, for the deflection run


def _report(
    label: str,
    result: CompensationResult,
    seconds: float,
    nominal: MdhRobot,
    calibrated: MdhRobot,
    deflection: Deflection | None = None,
) -> None:
    """Print throughput, status counts and the accuracy of the ok rows (measured point, orientation)."""
    n = len(result.status)
    print(f"{label}: {n} targets in {seconds:.3f} s = {n / seconds:,.0f} corrected commands/s")
    print(f"  ok: {result.n_ok} / {n}; mean iterations {result.iterations.mean():.2f}")
    for code, count in Counter(code for s in result.status if not s.ok for code in s.codes).most_common():
        print(f"  not ok, {code.value}: {count}")
    ok = result.ok
    q_arm = result.q_commands if deflection is None else result.q_commands + deflection(result.q_commands)
    miss = np.linalg.norm(calibrated.measured_points(q_arm) - nominal.measured_points(result.q_nominal), axis=1)
    print(f"  ok rows, measured point error: max {miss[ok].max() * 1e3:.2e} mm, mean {miss[ok].mean() * 1e3:.2e} mm")
    print(f"  ok rows, flange orientation error: max {np.rad2deg(result.orientation_error[ok].max()):.2e} deg")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)

    table = load_default_table()
    params = ParameterSet.kinematic(table)
    true_table = apply_errors(table, params, params.from_dict(PAPER_TABLE5_MM_DEG, display_units=True))
    nominal = MdhRobot.from_table(table).with_target_offset(TARGET_OFFSET)
    calibrated = nominal.with_table(true_table)
    rng = np.random.default_rng(args.seed)
    q_nominal = rng.uniform(table.lower_limits, table.upper_limits, size=(args.targets, table.n_joints))

    uncorrected = np.linalg.norm(calibrated.measured_points(q_nominal) - nominal.measured_points(q_nominal), axis=1)
    print(f"uncorrected: measured point error mean {uncorrected.mean() * 1e3:.3f} mm, ", end="")
    print(f"max {uncorrected.max() * 1e3:.3f} mm")

    start = time.perf_counter()
    result = solve_joint_commands(nominal, calibrated, q_nominal)
    seconds = time.perf_counter() - start
    _report("rigid", result, seconds, nominal, calibrated)

    start = time.perf_counter()
    cartesian_target_columns(result.cartesian_targets)
    print(f"cartesian_target_columns: {time.perf_counter() - start:.3f} s for {args.targets} poses")

    def deflection(q: np.ndarray) -> np.ndarray:
        return COMPLIANCE * calibrated.gravity_torques(q)

    start = time.perf_counter()
    flexible = solve_joint_commands(nominal, calibrated, q_nominal, deflection=deflection)
    seconds = time.perf_counter() - start
    _report("with gravity deflection hook", flexible, seconds, nominal, calibrated, deflection)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
