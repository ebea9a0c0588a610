"""Thermal drift (issue 22, acceptance): identified at 18-24 deg C, validated at 32 deg C; --select cv over 10 seeds.

The shipped KR210, Table 5 errors, sigma 0.01 mm. With a thermal truth the link lengths expand at a hidden
8..15 ppm/K each and the joint offsets drift at a hidden rate within +-20 urad/K (``mdhcal simulate
--thermal-ppm-k 8,15 --thermal-urad-k 20``); without one the rows still carry temperatures (18..24 deg C)
but nothing drifts. For each seed:

- with the truth: ``calibrate(params="kinematic,thermal")`` and the geometric one (``params=None``) on
  ``--fit-poses`` identification rows, their comprehensive RMSE on as many validation rows at 32 deg C
  (target: < 0.03 mm with thermal, whose noise floor alone is sqrt(3) x 0.01 = 0.017 mm; the error
  without it is printed);
- ``calibrate(select="cv")`` (what ``mdhcal identify --select cv`` runs) with the truth and without it: does
  the chosen model hold the thermal group? Target: with the truth in >= 9 of 10 seeds, without it in
  <= 1 of 10.

    OMP_NUM_THREADS=1 python scripts/bench_thermal.py [--seeds 10] [--poses 150] [--fit-poses 300] [--no-cv]

Measured (2026-12-22, 2 loaded cores, 14 min): at 32 deg C with thermal 0.0189..0.0244 mm over 10 seeds at
300 poses (0.0215..0.0312 at 150), without it 0.38..0.76 mm; --select cv at 150 poses picks thermal in
10 of 10 seeds with the truth, 0 of 10 without it.
"""

from __future__ import annotations

import argparse
import time

import mdhcal

TRUTH = {"temperature_range_c": (18.0, 24.0), "validation_temperature_c": 32.0}
DRIFT = {"thermal_lengths": (8e-6, 15e-6), "thermal_joints": 20e-6}


def _rmse_mm(run) -> float:
    return float(run.validation.after.total.rmse * 1e3)


def _has_thermal(run) -> bool:
    return any(p.group == "thermal" for p in run.choice.best.parameters)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--poses", type=int, default=150, help="identification poses of --select cv")
    parser.add_argument("--fit-poses", type=int, default=300, help="identification (and validation) poses at 32 deg C")
    parser.add_argument("--no-cv", action="store_true", help="only the validation at 32 deg C")
    args = parser.parse_args()
    robot = mdhcal.load_robot()
    picked = {"truth": 0, "none": 0}
    errors = []
    start = time.perf_counter()
    for seed in range(args.seeds):
        fit = mdhcal.simulate(robot, args.fit_poses, split=True, seed=seed, **TRUTH, **DRIFT)
        offsets = {"target_offsets": fit.target_offsets}  # what the file's '# target_offset_mm' gives
        with_thermal = _rmse_mm(mdhcal.calibrate(robot, fit.data, params="kinematic,thermal", **offsets))
        without = _rmse_mm(mdhcal.calibrate(robot, fit.data, **offsets))
        errors.append((with_thermal, without))
        line = f"seed {seed}: at 32 deg C with thermal {with_thermal:.4f} mm, without {without:.4f} mm"
        if not args.no_cv:
            drifting = mdhcal.simulate(robot, args.poses, split=True, seed=seed, **TRUTH, **DRIFT).data
            still = mdhcal.simulate(robot, args.poses, split=True, seed=seed, **TRUTH).data
            cv_truth = mdhcal.calibrate(robot, drifting, select="cv", **offsets)
            cv_none = mdhcal.calibrate(robot, still, select="cv", **offsets)
            picked["truth"] += _has_thermal(cv_truth)
            picked["none"] += _has_thermal(cv_none)
            line += f"; --select cv chose '{cv_truth.choice.best.name}' (truth drifts), "
            line += f"'{cv_none.choice.best.name}' (nothing drifts)"
        print(f"{line}  [{time.perf_counter() - start:.0f} s]", flush=True)
    worst = max(e[0] for e in errors)
    print(
        f"\nvalidation at 32 deg C: with thermal worst {worst:.4f} mm (target < 0.03), "
        f"without thermal {min(e[1] for e in errors):.3f}..{max(e[1] for e in errors):.3f} mm"
    )
    ok = worst < 0.03
    if not args.no_cv:
        print(
            f"--select cv picks thermal: {picked['truth']} of {args.seeds} seeds with the truth (target >= 9), "
            f"{picked['none']} of {args.seeds} without it (target <= 1)"
        )
        ok = ok and picked["truth"] >= 0.9 * args.seeds and picked["none"] <= 0.1 * args.seeds
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
