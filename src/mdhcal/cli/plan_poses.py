"""``mdhcal plan-poses``: the measurement poses that identify the errors best."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from .._file_kinds import PLAN
from ..exceptions import MdhcalError, PoolTooSmall
from ..report.summary import plan_scores_text
from ..units import DEG, MM
from ..workflow.commands import load_targets
from ..workflow.error_sensitivity import DEMO_TARGET_OFFSET_MM
from ..workflow.planning import CRITERIA, PlanOptions, plan_poses
from ._common import (
    FRAMES,
    Progress,
    add_model,
    add_offset,
    load_model_noted,
    mm_triple,
    positive,
    positive_int,
    seed,
    subparser,
)
from ._model import OptionError
from ._outputs import check_output, shown, write_output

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
    "output CSV (a joint-target file): '#' comment lines, then the header pose,q1_deg,...,q6_deg and\n"
    "one row per pose (ids M001, M002, ...). 'mdhcal compensate --targets' reads it as it is; after\n"
    "measuring, add the columns x_mm, y_mm, z_mm (x1_mm, y1_mm, z1_mm, x2_mm, ... for several spheres)\n"
    "and, for tracker-frame points, a '# frame: tracker' line: it is then a measurement CSV for\n"
    "'mdhcal identify'. The comment lines record the plan; they do not set the sphere offset.\n\n"
    "criteria: d = log det(J^T J) (D-optimal), o1 = det(J^T J)^(1/2F) / sqrt(N) (Borm & Menq); for a\n"
    "fixed N they choose the same poses. J is the identification Jacobian with columns scaled by the\n"
    "pool's RMS, over the F parameters the pool can separate (kinematic errors, and the tracker\n"
    "transform and sphere offsets where identify will estimate them).\n"
    "rmse (the test-pose criterion of Klimchik et al.): the expected validation RMSE per axis at the\n"
    "working poses, sqrt(trace(J_W C J_W^T) / (3 M_W)), C = sigma^2 (J^T J + prior)^-1 the parameter\n"
    "covariance identify will report; the tracker transform is a nuisance (J_W has no column for it).\n"
    "--working FILE: the poses that matter (a joint-target CSV: q1_deg..q6_deg, like --targets of\n"
    "compensate; it implies --criterion rmse); without it, --working-poses poses drawn from the\n"
    "workspace. Every criterion keeps away from singularities: the smallest singular value of the\n"
    "flange Jacobian (linear rows divided by the reach, 2.96 m for the shipped arm) is at least 0.03.\n"
    f"--target-offset-mm: the sphere(s) of the plan (default {_OFFSET}); the facing check uses the first.\n"
    "--frame tracker (default with --tracker-mm): the tracker-to-base transform is identified with\n"
    "the errors, so its six columns are planned for too.\n\n"
    "example: mdhcal plan-poses --n 50 --tracker-mm -3759,1368,500 -o poses.csv"
)


def add(sub, common) -> None:
    p = subparser(
        sub,
        common,
        "plan-poses",
        "plan the measurement poses (D-optimal, or for the least error at the working poses)",
        _DESCRIPTION,
        _EPILOG,
    )
    p.add_argument("--n", dest="n_poses", metavar="N", type=positive_int, required=True, help="number of poses")
    p.add_argument("--tracker-mm", metavar="X,Y,Z", type=mm_triple, help="tracker head in the base frame [mm]")
    p.add_argument(
        "--acceptance-deg",
        metavar="A",
        type=_acceptance,
        default=30.0,
        help="half-angle of the sphere's acceptance cone, with --tracker-mm (default 30)",
    )
    p.add_argument("--pool", metavar="K", type=positive_int, default=5000, help="candidate poses (default 5000)")
    p.add_argument("--criterion", choices=CRITERIA, help="d (default), o1, or rmse (default with --working)")
    p.add_argument("--working", metavar="FILE", help="working poses (joint-target CSV) for the predicted RMSE")
    p.add_argument(
        "--working-poses",
        metavar="N",
        type=positive_int,
        default=200,
        help="without --working: workspace poses the RMSE is predicted at (default 200)",
    )
    p.add_argument(
        "--sigma-mm",
        metavar="S",
        type=positive,
        default=0.01,
        help="tracker noise per axis of the predicted RMSE (default 0.01)",
    )
    p.add_argument("--seed", metavar="K", type=seed, default=0, help="seed of the pool and the search (default 0)")
    p.add_argument("--frame", choices=FRAMES, help="frame the points will be measured in (see below)")
    add_offset(p, f"default {_OFFSET}")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="the CSV file to write ('-': stdout)")
    p.add_argument("--force", action="store_true", help="replace FILE even if mdhcal did not plan it")
    add_model(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    if args.n_poses > args.pool:
        raise OptionError("--n", f"cannot choose {args.n_poses} poses from a pool of {args.pool}")
    rules = {"kind": PLAN, "force": args.force}
    check_output(args.output, **rules)  # before the work
    model = load_model_noted(args.model)
    working = None if args.working is None else load_targets(args.working, model.table, check_limits=True).q
    offsets_mm = np.array(args.target_offset_mm or [DEMO_TARGET_OFFSET_MM], dtype=float)
    tracker = None if args.tracker_mm is None else np.array(args.tracker_mm) * MM
    options = PlanOptions(
        args.pool, args.criterion, args.seed, tracker, args.acceptance_deg * DEG, offsets_mm * MM, args.frame
    )
    options = replace(options, working=working, working_source=args.working, n_working=args.working_poses)
    steps = Progress(3, not args.quiet)
    steps(f"drawing {args.pool} candidate poses{' the tracker can see' if tracker is not None else ''}")
    try:
        planned = plan_poses(
            model, args.n_poses, options=replace(options, sigma=args.sigma_mm * MM), progress=_percent(steps, args)
        )
    except PoolTooSmall as err:
        raise MdhcalError(
            f"cannot plan {args.n_poses} poses: {err} (--tracker-mm, --acceptance-deg, or a smaller --pool)"
        ) from err
    plan, options = planned.plan, planned.options
    steps(f"writing {shown(args.output)}")
    output = write_output(args.output, planned.csv_text(), **rules)
    info = sys.stderr if output is None else sys.stdout  # with '-o -' stdout holds the CSV alone
    print(
        f"wrote {'the CSV to standard output' if output is None else output}: {args.n_poses} poses chosen from "
        f"{planned.pool_size} candidates (criterion {options.criterion}, seed {args.seed}, {options.frame} frame)",
        file=info,
    )
    held = f"; not separable by the pool, left out: {', '.join(plan.held)}" if plan.held else ""
    print(f"scored {len(plan.parameters)} identifiable parameters{held}", file=info)
    print(plan_scores_text(plan, planned.random_scores), file=info)
    print(
        f"predicted at {planned.working_text()}, tracker sigma {args.sigma_mm:g} mm; the comprehensive "
        f"RMSE (identify's validation RMSE) is sqrt(3) times the per-axis one",
        file=info,
    )
    return 0


def _acceptance(text: str) -> float:
    """An acceptance half-angle in (0, 180] deg."""
    value = positive(text)
    if value > 180.0:
        raise argparse.ArgumentTypeError(f"expected an angle in (0, 180] deg, got {text!r}")
    return value


def _percent(steps: Progress, args: argparse.Namespace):
    steps(f"choosing {args.n_poses} poses (greedy start, then exchanges)")
    enabled = not args.quiet
    shown = [0]

    def report(fraction: float) -> None:
        tenth = int(fraction * 5 + 1e-9) * 20
        if enabled and tenth > shown[0]:
            shown[0] = tenth
            print(f"      {tenth:3d} %", file=sys.stderr, flush=True)

    return report
