"""Benchmark: identification wall time against pose count, analytic vs finite-difference Jacobian.

    python scripts/bench_identify.py

Prints the time to identify (damped, Table 5 errors, sigma 0.01 mm) from 50,
500, 5,000 and 50,000 poses, in process, and the time per pose of the analytic
identification Jacobian against central finite differences of the full FK.
Targets: 50 poses under 10 ms; growth linear in poses; analytic >= 10x faster.
"""

from __future__ import annotations

import time

import numpy as np

from mdhcal import MdhRobot, load_default_table
from mdhcal.identification.jacobian import identification_jacobian, predict_points
from mdhcal.identification.parameters import ParameterSet, apply_errors
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.solvers import solve
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSET = np.array([[0.06, 0.04, 0.1]])


def _best_of(function, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def bench_identify() -> None:
    table = load_default_table()
    true, _, _ = true_table(table, "table5")
    nominal = MdhRobot.from_table(table, OFFSET[0])
    rng = np.random.default_rng(0)
    pool = sample_poses(table, 5000, rng)
    print("poses   identify [ms]   per pose [us]   iterations   validation-free fit RMS [mm]")
    for n in (50, 500, 5000, 50000):
        q = pool[rng.integers(0, len(pool), n)] if n > len(pool) else pool[:n]
        data = simulate_measurements(MdhRobot.from_table(true, OFFSET[0]), q, rng, target_offsets=OFFSET)
        problem = build_identification_problem(nominal, data)
        solution = solve(problem)
        seconds = _best_of(lambda p=problem: solve(p), 5 if n <= 500 else 1)
        print(
            f"{n:6d}   {seconds * 1e3:12.1f}   {seconds / n * 1e6:13.1f}   {len(solution.history) - 1:10d}"
            f"   {solution.history[-1].residual_rms * 1e3 * np.sqrt(3):.4f}"
        )


def bench_jacobian() -> None:
    table = load_default_table()
    robot = MdhRobot.from_table(table, OFFSET[0])
    params = ParameterSet.kinematic(table)
    q = sample_poses(table, 200, np.random.default_rng(1))
    analytic = _best_of(lambda: identification_jacobian(robot, q, params, OFFSET), 5)

    def finite_differences() -> None:
        h = 1e-6
        for k in range(len(params)):
            dx = np.zeros(len(params))
            dx[k] = h
            plus = predict_points(robot.with_table(apply_errors(table, params, dx)), q, OFFSET)
            minus = predict_points(robot.with_table(apply_errors(table, params, -dx)), q, OFFSET)
            _ = (plus - minus) / (2 * h)

    numeric = _best_of(finite_differences, 2)
    print(
        f"\nJacobian, {len(params)} parameters: analytic {analytic / len(q) * 1e6:.1f} us/pose, "
        f"finite differences {numeric / len(q) * 1e6:.1f} us/pose, speed-up {numeric / analytic:.1f}x"
    )


if __name__ == "__main__":
    bench_identify()
    bench_jacobian()
