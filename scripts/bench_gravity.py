"""Gravity without masses and joint scale errors (issue 15, acceptance), through the library's calibrate job.

For each seed, ``mdhcal simulate`` data (Table 5 errors, sigma 0.01 mm, N identification + N validation
poses at payloads 0 and 210 kg in turn, joint compliance c2 = 5e-8, c3 = 1e-7 rad/(N m)) on an arm whose
true link masses are the model file's times 1.3, 0.7, 1.3, 0.7, 1.3, 0.7 and whose payload centre of mass
is (50, -30, 150) mm in the flange frame, are identified by :func:`mdhcal.calibrate` (``mdhcal identify``)
with ``--gravity 2,3`` (the centre of mass not given) and with ``--compliance 2,3`` (the file's wrong
masses, the centre of mass given right, and given as 0 as a user who does not know it would), and
validated on the held-out poses at each payload (the geometry-only fit is not trustworthy, residuals far
above sigma: it is kept with accept_untrusted, as ``--accept-untrusted`` would, to be measured).
Target: --gravity below 0.03 mm at 0 and at 210 kg.

Then scale errors of 200 ppm on joints 1 to 3 (``simulate --scale-ppm 200,200,200``) are identified with
``--params kinematic,scale``; target: within 5 %.

    python scripts/bench_gravity.py [--seeds 5] [--poses 60]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import mdhcal
from mdhcal import simulate
from mdhcal.model.compliance import SIMULATOR_COMPLIANCE
from mdhcal.units import MM, MM_PER_M
from mdhcal.workflow.simulating import DEMO_TARGET_OFFSET_MM

FACTORS = (1.3, 0.7, 1.3, 0.7, 1.3, 0.7)
COM_MM = (50.0, -30.0, 150.0)
PAYLOADS = (0.0, 210.0)
TARGET_MM, SCALE_PPM, SCALE_TOLERANCE = 0.03, 200.0, 0.05
OFFSETS = np.array([DEMO_TARGET_OFFSET_MM]) * MM  # [m], shape (1, 3)


def _per_payload_rmse_mm(outcome, validation) -> list[float]:
    norms = np.linalg.norm(outcome.calibration.residuals(validation), axis=2)
    return [float(np.sqrt(np.mean(norms[validation.payload_kg == m] ** 2)) * MM_PER_M) for m in PAYLOADS]


def gravity_rows(model, seed: int, poses: int) -> dict[str, list[float]]:
    simulation = simulate(
        model,
        poses,
        seed=seed,
        split=True,
        payloads_kg=PAYLOADS,
        mass_factors=FACTORS,
        compliance=SIMULATOR_COMPLIANCE,
        payload_com=np.array(COM_MM) / MM_PER_M,
    )
    validation = simulation.data.split()[1]
    runs = {
        "--gravity 2,3 (com identified)": {"gravity": (2, 3)},
        "--compliance 2,3, wrong masses, com given": {"compliance": (2, 3), "payload_com": np.array(COM_MM) * MM},
        "--compliance 2,3, wrong masses, com 0": {"compliance": (2, 3)},
        "geometry only": {},
    }
    out = {}
    for name, options in runs.items():
        start = time.perf_counter()
        outcome = mdhcal.calibrate(model, simulation.data, target_offsets=OFFSETS, accept_untrusted=True, **options)
        out[name] = [*_per_payload_rmse_mm(outcome, validation), time.perf_counter() - start]
    return out


def scale_errors(model, seed: int, poses: int) -> list[float]:
    truth = {j: SCALE_PPM * 1e-6 for j in (1, 2, 3)}
    simulation = simulate(model, poses, seed=seed, split=True, scale=truth)
    outcome = mdhcal.calibrate(model, simulation.data, params="kinematic,scale", target_offsets=OFFSETS)
    result = outcome.result
    return [result.value(f"s{j}") * 1e6 for j in range(1, 7)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--poses", type=int, default=60, help="identification poses (as many validate)")
    args = parser.parse_args()
    model = mdhcal.load_robot()
    print(f"gravity: {args.poses} + {args.poses} poses, payloads 0/210 kg, masses x {FACTORS}, com {COM_MM} mm")
    print(f"{'seed':>4}  {'model':<44} {'0 kg [mm]':>10} {'210 kg [mm]':>12} {'time [s]':>9}")
    table: dict[str, list[list[float]]] = {}
    for seed in range(args.seeds):
        for name, row in gravity_rows(model, seed, args.poses).items():
            table.setdefault(name, []).append(row)
            print(f"{seed:>4}  {name:<44} {row[0]:>10.4f} {row[1]:>12.4f} {row[2]:>9.2f}")
    print("\nmean over the seeds (target for --gravity: below 0.03 mm at both payloads)")
    for name, rows in table.items():
        mean = np.mean(rows, axis=0)
        ok = "ok" if name.startswith("--gravity") and max(np.max(rows, axis=0)[:2]) < TARGET_MM else ""
        print(f"      {name:<44} {mean[0]:>10.4f} {mean[1]:>12.4f} {mean[2]:>9.2f}  {ok}")
    print(f"\nscale: {SCALE_PPM:g} ppm on joints 1-3, identified with --params kinematic,scale [ppm]")
    worst = 0.0
    for seed in range(args.seeds):
        values = scale_errors(model, seed, 50)
        worst = max(worst, max(abs(v / SCALE_PPM - 1.0) for v in values[:3]))
        print(f"{seed:>4}  " + "  ".join(f"s{j + 1} {v:8.2f}" for j, v in enumerate(values)))
    verdict = "ok" if worst < SCALE_TOLERANCE else "MISSED"
    print(f"worst relative error on s1-s3: {worst:.2%} (target {SCALE_TOLERANCE:.0%}) {verdict}")


if __name__ == "__main__":
    main()
