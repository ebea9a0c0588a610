"""Table 9 in numbers: direct least squares, damped least squares and gradient descent.

    python scripts/compare_solvers.py

Two cases on the simulated arm (Table 5 errors, sigma 0.01 mm, sphere at
(60, 40, 100) mm): 50 well-spread poses, and 12 poses clustered within 8 deg
of one pose (ill-conditioned). For each method it prints the convergence
history (residual RMS per coordinate and lambda or step size per iteration)
and the validation RMSE on 50 spread poses.
"""

from __future__ import annotations

import numpy as np

from mdhcal import MdhRobot, load_default_table
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSET = np.array([[0.06, 0.04, 0.1]])


def _history(result, limit: int = 12) -> str:
    rows = [
        f"    {h.iteration:4d}  {h.residual_rms * 1e3:10.5f} mm  {h.damping:9.2e}  {h.step_norm:9.3g}"
        for h in result.history
    ]
    if len(rows) > limit:
        rows = rows[: limit // 2] + [f"    ... {len(rows) - limit} more ..."] + rows[-limit // 2 :]
    return "\n".join(rows)


def main() -> None:
    table = load_default_table()
    nominal = MdhRobot.from_table(table, OFFSET[0])
    true = MdhRobot.from_table(true_table(table, "table5")[0], OFFSET[0])
    rng = np.random.default_rng(1)
    validation = simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSET)
    cluster = np.radians([20, 10, -20, 30, 40, 10]) + rng.uniform(-1, 1, (12, 6)) * np.radians(8)
    cases = {
        "50 well-spread poses": simulate_measurements(true, sample_poses(table, 50, rng), rng, target_offsets=OFFSET),
        "12 clustered poses": simulate_measurements(true, cluster, rng, target_offsets=OFFSET),
    }
    for case, data in cases.items():
        problem = build_identification_problem(nominal, data, target_offsets=OFFSET)
        print(f"\n=== {case} ===")
        for method, options in (("ls", {}), ("damped", {}), ("gd", {"max_iterations": 300})):
            result = identify(problem, method=method, **options)
            residual = residuals_in_base(result.corrected_robot(nominal), validation, result.target_offsets)
            rmse = np.sqrt(np.mean(np.sum(residual.reshape(-1, 3) ** 2, axis=1))) * 1e3
            print(
                f"\n  {method}: validation RMSE {rmse:.4f} mm, {result.iterations} iterations, "
                f"converged {result.converged}, condition number {result.condition_number:.3g}"
            )
            print("    iter  residual RMS      lambda/step  step norm")
            print(_history(result))
            for warning in result.warnings:
                print(f"    WARNING: {warning}")


if __name__ == "__main__":
    main()
