"""The flags and help of ``mdhcal validate`` (argparse only; the run: :mod:`mdhcal.cli.validate`)."""

from __future__ import annotations

import argparse

from ._shared import add_limit_margin, describe, positive_int


def add(p: argparse.ArgumentParser) -> None:
    describe(
        p,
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
    rows = ("auto", "all", "validation", "identification")
    p.add_argument("--rows", choices=rows, default="auto", help="which rows to evaluate (default auto)")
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
