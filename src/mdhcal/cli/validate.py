"""``mdhcal validate``: accuracy before and after a calibration on measured poses."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .._runs import read_run_id
from ..calibration.files import check_calibration_set, load_calibration
from ..report.summary import metric_tables_text, orientation_score_text
from ..workflow import register, validate
from ._common import add_limit_margin, note, positive_int, reading_table, subparser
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
        "--json: {before, after, improvement_percent, ...}; before/after as in the identify JSON.\n"
        "A new set-up (tracker or probe moved): --register-poses K registers the session's tracker-to-base\n"
        "transform and sphere offsets on K spread poses with the calibration frozen, and scores the other\n"
        "poses; what the poses cannot see keeps the calibration's value, with a note.\n\n"
        "example: mdhcal validate --calibration calib/calibration.yaml --data data.csv\n"
        "         mdhcal validate --calibration calib/calibration.yaml --data later.csv --register-poses 10",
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
    chosen = p.add_mutually_exclusive_group()
    chosen.add_argument(
        "--register-poses",
        metavar="K",
        type=positive_int,
        help="a new set-up: register tracker and sphere offsets on K spread poses (calibration frozen), score the rest",
    )
    chosen.add_argument("--register-ids", metavar="ID,..", help="a new set-up: register on these poses of --data")
    chosen.add_argument("--register", metavar="FILE", help="a new set-up: register on the poses of this CSV")
    add_limit_margin(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    run_id = check_calibration_set(args.calibration)
    calibration = load_calibration(args.calibration)
    warn_untrusted_calibration(calibration, args.calibration)
    data, _ = load_data(args.data, reading_table(calibration.nominal_table, args))
    urdf = _urdf_path(args) if args.urdf_only else None
    registering = _registering(args, calibration)
    check = validate(calibration, data, rows=args.rows, urdf=urdf, flange_frame=args.flange_frame, register=registering)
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
    if check.set_up_moved:
        note(
            "the calibration is far worse than the nominal model on these points: if the tracker or the probe "
            "moved since the calibration session, --register-poses K registers this session (calibration frozen)"
        )
    if check.includes_identification:
        note("these rows include identification poses: that part is the fit, not an independent check")
    for text in check.notes:
        note(text)
    if urdf is not None:
        where += f"; after: {urdf} alone (a URDF-only tool: no deflection, no scale)"
    if check.registration is not None:
        print("\n".join(check.registration.lines()), file=sys.stdout)
        where += f", through the session's own registration on {len(check.registration.pose_ids)} others"
    for warning in check.warnings:  # the calibration's mark, before its figures
        print(f"WARNING: {warning}", file=sys.stdout)
    print(metric_tables_text(check.before, check.after, where), file=sys.stdout)
    if check.orientation is not None:
        print(orientation_score_text(check.orientation), file=sys.stdout)
    return 0


def _urdf_path(args: argparse.Namespace) -> Path:
    """--urdf-only's file: a bare name is beside the calibration."""
    given = Path(args.urdf_only)
    return Path(args.calibration).parent / given if given.parent == Path(".") and not given.exists() else given


def _registering(args: argparse.Namespace, calibration) -> object:
    """validate's ``register``: K, pose ids, the registration on another file's poses, or None."""
    if args.register_poses is not None:
        return args.register_poses
    if args.register_ids is not None:
        return [p.strip() for p in args.register_ids.split(",") if p.strip()]
    if args.register is not None:
        poses, _ = load_data(args.register, reading_table(calibration.nominal_table, args))
        return register(calibration, poses)
    return None
