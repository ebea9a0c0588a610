"""Issue 23's acceptance for a new set-up: K-pose re-registration of a moved tracker, over seeds.

A geometric calibration from 40 simulated tracker-frame poses (Table 5 errors, sigma 0.01 mm).
Each seed measures a 60-pose session on the same true arm through a tracker 600 mm and 30 deg
away, with the probe remounted 4, -4, 5 mm off. It registers the session on K spread poses
(``validate(..., register=K)``) and on all 60, and prints per seed:

- ``z_max``: the largest |K-pose - 60-pose registration| over xyz, rpy and the offset, in the
  K-pose registration's own stated sigmas (the target: at most 3);
- two readings of "the scored RMSE on the rest against scoring with the true registration", each
  with its Cramer-Rao prediction (the registration's covariance at the stated sigma carried to
  the scored points; E[rmse^2] = rmse_true^2 + mean trace(J C J^T)):
  - ``measured``: what ``validate`` scores, the model against the measured points of the rest.
    This is the issue's reading (the user runs validate on measured data; "scoring with the true
    registration" is the same validate through the true tracker transform). The noise is in both
    scores, so registering 9 numbers on 3K coordinates adds about 9 / (3K) of sigma^2 to the
    3 sigma^2 per point: a bound of sqrt(1 + 3 / K), 1.14 at K = 10. Even a translation alone
    would add sigma^2 / K per axis: sqrt(1 + 1 / K) = 1.049 at K = 10, at the 5 % edge. The 5 %
    is within the bound from about K = 30 (1.045).
  - ``clean``: the model against the noise-free points (the calibration's own error, about
    0.0095 mm RMS here). The registration's error is then compared with the calibration's error
    alone, not with the noise: a bound of 1.43 at K = 10.

Measured (10 seeds, 2026-12-22; the largest z_max, the mean ratios and their bounds):

    K    z_max  measured  (CRB)   clean  (CRB)
    10   2.46   1.117   (1.118)   1.411  (1.429)
    20   2.99   1.035   (1.057)   1.138  (1.211)
    30   1.75   1.014   (1.037)   1.082  (1.142)
    10   2.42   1.117   (1.122)   1.499  (1.512)   --six-dof (the 6-DoF calibration is better: 0.0085 mm
                                                   clean against 0.0095, so its ratios are relative to less)

``--six-dof``: the same with a 6-DoF probe (a 6-DoF calibration; the sessions' probe also turned
by 3 deg, its rotations at 0.002 deg weighted beside the points). The rotations pin the tracker's
turn, not its translation, so the bound stays above sqrt(1 + 1 / K).

    python scripts/registration_acceptance.py [--k 10 30] [--seeds 10] [--six-dof]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
READINGS = ("measured", "clean")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k", type=int, nargs="+", default=[10], help="registering poses (several: one table each)")
    parser.add_argument("--seeds", type=int, default=10, help="number of seeds (0, 1, ...)")
    parser.add_argument("--six-dof", action="store_true", help="sessions with a 6-DoF probe's rotations")
    args = parser.parse_args()
    sys.path[:0] = [str(ROOT / "src"), str(ROOT)]
    from tests.calibration.registration_sessions import acceptance_figures

    for k in args.k:
        probe = ", 6-DoF probe at 0.002 deg" if args.six_dof else ""
        print(f"K = {k} registering poses of 60, sigma 0.01 mm{probe}; RMSE of the other {60 - k} poses [mm]")
        print("seed  z_max   measured: K-pose   true  ratio (CRB)      clean: K-pose   true  ratio (CRB)")
        rows = [acceptance_figures(seed, k=k, six_dof=args.six_dof) for seed in range(args.seeds)]
        for seed, f in enumerate(rows):
            print(f"{seed:4d}  {f['z_max']:5.2f}" + "".join(_reading(f, r) for r in READINGS))
        mean = {key: sum(f[key] for f in rows) / len(rows) for key in rows[0]}
        print(f"mean  {mean['z_max']:5.2f}" + "".join(_reading(mean, r) for r in READINGS))
        print(f"max z_max {max(f['z_max'] for f in rows):.2f} (target <= 3)\n")
    return 0


def _reading(f: dict, reading: str) -> str:
    return (
        f"   {f[f'rmse_{reading}_mm']:15.4f} {f[f'rmse_{reading}_true_mm']:6.4f}  "
        f"{f[f'ratio_{reading}']:5.3f} ({f[f'crb_{reading}']:5.3f})"
    )


if __name__ == "__main__":
    raise SystemExit(main())
