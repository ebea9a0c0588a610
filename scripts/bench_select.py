"""Acceptance of ``identify --select cv`` in simulation, and its time for 50 poses on one core.

    python scripts/bench_select.py              # 10 seeds per truth (a few minutes)
    python scripts/bench_select.py --seeds 3

For each truth - geometric only (Table 5), + gravity deflection (compliances
5e-8 and 1e-7 rad/(N m) of joints 2 and 3, link masses 30 % off the model
file's, payload 0 or 210 kg at a centre of mass identify is not told), +
scale errors (2e-4 on joints 1 to 3) - and each seed: 50 identification and
50 validation poses, sigma 0.01 mm. The choice runs the command line's code
(:func:`mdhcal.workflow.choose_parameters`: gravity offered on every
joint whose axis is off gravity, 2 to 6 here; forward subsets over the MD-H
errors and each gravity and scale column) on the identification poses only,
then the chosen model is identified on them and validated on the 50 others.
The family counted is the one whose columns the chosen model holds.
Printed: the family chosen, the CV estimate against the measured hold-out
RMSE, and the time of the choice. Issue 15 asks: the generating
family in at least 9 of 10 seeds, the estimate within 30 % of the hold-out
RMSE, at most 20 s for 50 poses on one core.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: the figure the issue asks for
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402  (the thread count must be set before numpy loads)
import time  # noqa: E402

import numpy as np  # noqa: E402

OFFSET = np.array([0.06, 0.04, 0.1])  # [m]
COMPLIANCE = {2: 5e-8, 3: 1e-7}  # [rad/(N m)]
MASS_FACTORS = (1.3, 0.7, 1.3, 0.7, 1.3, 0.7)
PAYLOAD_COM = np.array([0.05, -0.03, 0.15])  # [m]
SCALE = {1: 2e-4, 2: 2e-4, 3: 2e-4}
FAMILY = {"geometric": "geometric", "gravity": "geometric + gravity", "scale": "geometric + scale"}


def cell(truth: str, seed: int, n: int = 50):
    """Nominal robot, identification and validation sets of one simulated cell."""
    from mdhcal.model.gravity import with_mass_factors
    from mdhcal.model.robot import MdhRobot
    from mdhcal.resources import load_default_table
    from mdhcal.simulation import sample_poses, simulate_measurements, true_table

    table = load_default_table()
    true, _, _ = true_table(table, "table5")
    nominal = MdhRobot.from_table(table, OFFSET)
    robot = MdhRobot.from_table(with_mass_factors(true, MASS_FACTORS), OFFSET)
    effects = {
        "geometric": {},
        "gravity": {"compliance": COMPLIANCE, "payload_com": PAYLOAD_COM},
        "scale": {"scale": SCALE},
    }[truth]
    rng = np.random.default_rng(seed)
    q = sample_poses(table, 2 * n, rng, robot=nominal)
    payload = np.array([0.0, 210.0])[np.arange(2 * n) % 2]
    data = simulate_measurements(robot, q, rng, payload_kg=payload, **effects)
    return nominal, data.subset(np.arange(n)), data.subset(np.arange(n, 2 * n))


def run(truth: str, seed: int) -> dict:
    """Choose on the identification poses, identify the choice, validate it."""
    from mdhcal.identification import IdentificationOptions
    from mdhcal.identification.problem import build_identification_problem
    from mdhcal.identification.result import identify, residuals_in_base
    from mdhcal.workflow import choose_parameters

    nominal, ident, validation = cell(truth, seed)
    start, cpu = time.perf_counter(), time.process_time()
    choice = choose_parameters(nominal, ident, IdentificationOptions())
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    result = identify(build_identification_problem(nominal, ident, choice.best.parameters))
    joints = (result.parameters, result.values)
    residual = residuals_in_base(
        result.corrected_robot(nominal), validation, result.target_offsets, None, joint_parameters=joints
    ).reshape(-1, 3)
    hold_out = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
    return {"choice": choice, "hold_out": hold_out, "seconds": seconds, "cpu": cpu}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    print(
        f"{'truth':10s} {'seed':>4s}  {'chosen':44s} {'params':>6s} {'CV (mm)':>8s} {'hold-out':>8s} "
        f"{'CV/hold':>7s} {'wall (s)':>8s} {'CPU (s)':>7s}"
    )
    for truth in FAMILY:
        right, close, times, cpus = 0, 0, [], []
        for seed in range(args.seeds):
            row = run(truth, seed)
            best = row["choice"].best
            ratio = best.cv_rmse / row["hold_out"]
            right += best.family == FAMILY[truth]
            close += abs(ratio - 1.0) <= 0.3
            times.append(row["seconds"])
            cpus.append(row["cpu"])
            print(
                f"{truth:10s} {seed:4d}  {best.name:44s} {len(best.parameters):6d} {best.cv_rmse * 1e3:8.4f} "
                f"{row['hold_out'] * 1e3:8.4f} {ratio:7.2f} {row['seconds']:8.1f} {row['cpu']:7.1f}",
                flush=True,
            )
        print(
            f"{truth}: the generating family ({FAMILY[truth]}) chosen in {right} of {args.seeds} seeds; "
            f"CV estimate within 30 % of the hold-out RMSE in {close} of {args.seeds}; the choice took "
            f"{max(times):.1f} s wall, {max(cpus):.1f} s CPU at most (50 poses, one BLAS thread)\n"
        )


if __name__ == "__main__":
    main()
