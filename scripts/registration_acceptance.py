"""Issue 23's acceptance for a new set-up: K-pose re-registration of a moved tracker, over seeds.

A geometric calibration from 40 simulated tracker-frame poses (Table 5 errors, sigma 0.01 mm).
Each seed measures a 60-pose session on the same true arm through a tracker 600 mm and 30 deg
away, with the probe remounted 4, -4, 5 mm off. It registers the session on K spread poses
(``validate(..., register=K)``) and on all 60, and prints per seed:

- ``z_max``: the largest |K-pose - 60-pose registration| over xyz, rpy and the offset, in the
  K-pose registration's own stated sigmas (the target: at most 3);
- the RMSE on the other poses through the K-pose registration and through the true one, their
  ratio, and the Cramer-Rao prediction of that ratio (the stated covariance carried to the
  scored points): registering 9 numbers on K poses adds their uncertainty to every scored point.

    python scripts/registration_acceptance.py [--k 10] [--seeds 10]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k", type=int, nargs="+", default=[10], help="registering poses (several: one table each)")
    parser.add_argument("--seeds", type=int, default=10, help="number of seeds (0, 1, ...)")
    args = parser.parse_args()
    sys.path[:0] = [str(ROOT / "src"), str(ROOT)]
    from tests.calibration.registration_sessions import acceptance_figures

    for k in args.k:
        print(f"K = {k} registering poses of 60, sigma 0.01 mm")
        print("seed  z_max  rmse_registered_mm  rmse_true_mm  ratio  cramer_rao_ratio")
        rows = [acceptance_figures(seed, k=k) for seed in range(args.seeds)]
        for seed, f in enumerate(rows):
            print(
                f"{seed:4d}  {f['z_max']:5.2f}  {f['rmse_registered_mm']:18.4f}  {f['rmse_true_mm']:12.4f}  "
                f"{f['ratio']:5.3f}  {f['predicted_ratio']:16.3f}"
            )
        mean = {key: sum(f[key] for f in rows) / len(rows) for key in rows[0]}
        print(
            f"mean  {mean['z_max']:5.2f}  {mean['rmse_registered_mm']:18.4f}  {mean['rmse_true_mm']:12.4f}  "
            f"{mean['ratio']:5.3f}  {mean['predicted_ratio']:16.3f}"
        )
        print(f"max z_max {max(f['z_max'] for f in rows):.2f} (target <= 3)\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
