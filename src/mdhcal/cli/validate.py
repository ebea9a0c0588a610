"""``mdhcal validate``: accuracy before and after a calibration on measured poses."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .._runs import read_run_id
from ..calibration.files import check_calibration_set, load_calibration
from ..report.summary import metric_tables_text
from ..workflow import validate
from ._common import add_limit_margin, note, reading_table, subparser
from ._outputs import load_data, shown
from ._trust import warn_untrusted_calibration


def add(sub, common) -> None:
    p = subparser(
        sub,
        common,
        "validate",
        "accuracy before and after a calibration on measured poses",
        "Compare the nominal and the calibrated model with measured poses: Tables 6 and 7 of the paper and the "
        "improvement eta of Eq. (14) per metric.",
        "before: the nominal model at its best on these poses: nominal kinematics with its own\n"
        "tracker-to-base transform (tracker-frame data) and sphere offsets (when the calibration identified\n"
        "them) fitted to them, as identify's 'before'. after: the calibration as identified.\n"
        "--rows auto: the rows whose set is 'validation' if the file has any, else all rows.\n"
        "--json: {before, after, improvement_percent, ...}; before/after as in the identify JSON.\n\n"
        "example: mdhcal validate --calibration calib/calibration.yaml --data data.csv",
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="calibration.yaml from 'mdhcal identify'")
    p.add_argument("--data", metavar="FILE", required=True, help="measurement CSV ('-': standard input)")
    p.add_argument(
        "--rows",
        choices=("auto", "all", "validation", "identification"),
        default="auto",
        help="which rows to evaluate (default auto)",
    )
    p.add_argument("--json", action="store_true", help="print the metrics as JSON on stdout")
    p.add_argument(
        "--urdf-only",
        nargs="?",
        const="corrected.urdf",
        metavar="URDF",
        help="after: the URDF alone in Pinocchio, as a URDF-only tool sees it, with the calibration's "
        "registration and sphere offsets (default: corrected.urdf beside the calibration)",
    )
    p.add_argument("--flange-frame", metavar="F", default="flange", help="with --urdf-only: the spheres' frame")
    add_limit_margin(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    run_id = check_calibration_set(args.calibration)
    calibration = load_calibration(args.calibration)
    warn_untrusted_calibration(calibration, args.calibration)
    data, _ = load_data(args.data, reading_table(calibration.nominal_table, args))
    urdf = _urdf_path(args) if args.urdf_only else None
    check = validate(calibration, data, rows=args.rows, urdf=urdf, flange_frame=args.flange_frame)
    if urdf is not None and read_run_id(urdf) != run_id:
        note(f"{urdf} is not this calibration's URDF (another run's, or not mdhcal's): scored as given")
    which = check.rows
    where = f"the {check.n_poses} {'' if which == 'all' else which + ' '}poses of {Path(shown(args.data)).name}"
    if args.json:
        payload = {
            "calibration": str(args.calibration),
            "data": shown(args.data),
            "rows": which,
            "n_poses": check.n_poses,
            **({"urdf_only": str(urdf)} if urdf is not None else {}),
            **check.to_dict(),
        }
        json.dump(payload, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    if check.includes_identification:
        note("these rows include identification poses: that part is the fit, not an independent check")
    if urdf is not None:
        where += f"; after: {urdf} alone (a URDF-only tool: no deflection, no scale)"
    for warning in check.warnings:  # the calibration's mark, before its figures
        print(f"WARNING: {warning}", file=sys.stdout)
    print(metric_tables_text(check.before, check.after, where), file=sys.stdout)
    return 0


def _urdf_path(args: argparse.Namespace) -> Path:
    """--urdf-only's file: a bare name is beside the calibration."""
    given = Path(args.urdf_only)
    return Path(args.calibration).parent / given if given.parent == Path(".") and not given.exists() else given
