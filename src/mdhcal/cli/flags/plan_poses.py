"""The flags and help of ``mdhcal plan-poses`` (argparse only; the run: :mod:`mdhcal.cli.plan_poses`)."""

from __future__ import annotations

import argparse

from ...workflow import CRITERIA, DEMO_TARGET_OFFSET_MM
from ._shared import (
    FRAMES,
    add_model,
    add_offset,
    add_output,
    add_tracker,
    checked,
    describe,
    positive,
    positive_int,
    seed,
)

_OFFSET = ", ".join(f"{v:g}" for v in DEMO_TARGET_OFFSET_MM)


_DESCRIPTION = (
    "Draw a pool of measurable candidate poses (inside the joint limits, away from singularities, no "
    "self-collision or floor contact, and with --tracker-mm the sphere facing the tracker, within "
    "--acceptance-deg, in its line of sight, and away from singularities), then choose the N that maximise an "
    "observability index of the identifiable parameters, or (--criterion rmse) that minimise the predicted "
    "validation RMSE at the working poses (greedy start, then exchanges). Prints the D and O1 indices, the "
    "condition number, the predicted validation RMSE and the least flange dexterity of the chosen set against "
    "a random set of the same size from the same pool."
)


_EPILOG = (
    "output CSV (a joint-target file, ids M001, M002, ...): 'mdhcal compensate --targets' reads it as it is;\n"
    "after measuring, add x_mm, y_mm, z_mm (x1_mm, ... for several spheres) and, for tracker-frame points,\n"
    "'# frame: tracker': it is then a measurement CSV for 'mdhcal identify'.\n\n"
    "criteria: d = log det(J^T J) (D-optimal), o1 = det(J^T J)^(1/2F) / sqrt(N) (Borm & Menq), with J the\n"
    "identification Jacobian, columns scaled by the pool's RMS, over the F parameters the pool can separate;\n"
    "rmse (the test-pose criterion of Klimchik et al.): the expected validation RMSE per axis at the working\n"
    "poses, sqrt(trace(J_W C J_W^T) / (3 M_W)), C = sigma^2 (J^T J + prior)^-1 identify's covariance.\n"
    "Every criterion keeps the smallest singular value of the flange Jacobian (linear rows divided by the\n"
    "reach) at 0.03 or more. --frame tracker (default with --tracker-mm): the tracker transform's six\n"
    "columns are planned for too; the facing check uses the first --target-offset-mm.\n\n"
    "example: mdhcal plan-poses --n 50 --tracker-mm -3759,1368,500 -o poses.csv"
)


def add(p: argparse.ArgumentParser) -> None:
    describe(p, _DESCRIPTION, _EPILOG)
    p.add_argument("--n", dest="n_poses", metavar="N", type=positive_int, required=True, help="number of poses")
    add_tracker(p)
    p.add_argument("--acceptance-deg", metavar="A", type=_acceptance, default=30.0, help=_ACCEPTANCE_HELP)
    p.add_argument("--pool", metavar="K", type=positive_int, default=5000, help="candidate poses (default 5000)")
    p.add_argument("--criterion", choices=CRITERIA, help="d (default), o1, or rmse (default with --working)")
    p.add_argument("--working", metavar="FILE", help="working poses (joint-target CSV) for the predicted RMSE")
    p.add_argument("--working-poses", metavar="N", type=positive_int, default=200, help=_WORKING_POSES_HELP)
    p.add_argument("--sigma-mm", metavar="S", type=positive, default=0.01, help="tracker noise per axis [mm] (0.01)")
    p.add_argument("--seed", metavar="K", type=seed, default=0, help="seed of the pool and the search (default 0)")
    p.add_argument("--frame", choices=FRAMES, help="frame the points will be measured in (see below)")
    add_offset(p, f"default {_OFFSET}")
    add_output(p, "the CSV file to write ('-': stdout)", "plan")
    add_model(p)


_ACCEPTANCE_HELP = "half-angle of the sphere's acceptance cone [deg], with --tracker-mm (default 30)"
_WORKING_POSES_HELP = "without --working: workspace poses the RMSE is predicted at (default 200)"
_acceptance = checked(positive, lambda v: v <= 180.0, "an angle in (0, 180] deg")
