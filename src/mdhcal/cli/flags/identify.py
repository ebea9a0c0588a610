"""The flags and help of ``mdhcal identify`` (argparse only; the run: :mod:`mdhcal.cli.identify`)."""

from __future__ import annotations

import argparse

from ...workflow import DEFAULT_FOLDS, DEFAULT_SEED, SELECTIONS
from ._shared import (
    FRAMES,
    SET_RULE,
    add_model,
    add_offset,
    add_payload_com,
    add_set_flags,
    add_solver,
    add_urdf_chain,
    describe,
    joint_list,
    positive_int,
    seed,
)

_DESCRIPTION = (
    "Identify the MD-H errors from laser-tracker data and write the calibration. If the CSV has a 'set' "
    "column, rows marked 'validation' are held out and reported as validation; all other rows identify."
)


_EPILOG = (
    "writes into DIR: calibration.yaml, corrected.mdh.yaml, corrected.urdf, report.html (with the\n"
    "flagged outlier poses and Table 8, the sensitivity over the identification poses)\n"
    f"{SET_RULE}\n\n"
    "--params: comma-separated names (dd3, dalpha2, dbeta2, target1_x, base_rz, c2, ...) and groups:\n"
    "  kinematic  the MD-H errors of Eq. (4)      base    tracker-to-base transform (tracker-frame data)\n"
    "  target     sphere offsets in the flange    compliance  joint compliance c2, c3 (from link masses)\n"
    "  scale      joint transmission errors s1..s6, dq_j = s_j q_j (ppm)\n"
    "  thermal    lengths (ppm/K) and joint offsets (urad/K) against each row's temp_c (or temp1_c..),\n"
    "             about the mean temperature of the identification rows\n"
    "  harmonic   h<j>_s1, _c1, _s2, _c2: dq_j = h_s1 sin q_j + h_c1 cos q_j + h_s2 sin 2q_j + h_c2 cos 2q_j\n"
    "             (urad; reducer cyclic errors, a counterbalance; terms joint j's gravity holds left out)\n"
    "  theta, d, a, alpha, beta (one MD-H kind)   link1..link6 (one link's errors)\n"
    "  '-name' drops a name or group: --params=-link6 (from the default) or --params=kinematic,-dbeta2;\n"
    "  a list that starts with '-' needs the '=' form.\n"
    "Parameters the data cannot separate are found by rank analysis and held at nominal.\n\n"
    "refused (exit 1, nothing written): measured points that cannot be the arm's (another unit, the\n"
    "tracker's frame, a bad row), and a result that is not trustworthy: a rank below 0.9 of the rank\n"
    "the same parameters reach on well-spread poses, no convergence, residuals above 100 sigma.\n"
    "--accept-untrusted writes such a result anyway, marked in every output.\n\n"
    "--frame tracker: the tracker-to-base transform is identified with the errors.\n"
    "--compliance 2,3: joint compliances c_i [rad/(N m)], dq_i = -c_i tau_i, tau the gravity torque of the\n"
    "arm and of the payload_kg column's payload at --payload-com-mm; --gravity 2,3: the same deflection\n"
    "without link masses (any URDF or MD-H file), as identifiable combinations g<j>_<col> (docs/models.md).\n"
    "corrected.urdf with compliance, gravity or scale (a URDF cannot hold them) is their rigid equivalent,\n"
    "or the geometric-only fit where cross-validation says a URDF-only tool predicts better with it.\n\n"
    "--select cv: compares by K-fold cross-validation over whole poses the families geometric, + gravity,\n"
    "+ scale, + harmonic, their pairs (and + thermal with temperatures spanning 1 K), each in full and as\n"
    "its forward-selected subset; identifies the fewest parameters within one standard error of the lowest\n"
    "CV RMSE, whose CV RMSE is the predicted hold-out accuracy (docs/models.md).\n\n"
    "target offset: --target-offset-mm, else the '# target_offset_mm:' comment of the data file\n"
    "(mdhcal simulate writes one), else unknown: identified (several spheres or tracker frame) or 0,0,0.\n"
    "--json: the result's keys (parameters, identified, held, rank, ...) and validation, data, outputs,\n"
    "urdf_only, model_selection (docs/data-formats.md). --urdf: docs/own-robot.md.\n\n"
    "examples:\n  mdhcal identify --data data.csv --out calib\n"
    "  mdhcal identify --data cell.csv --out calib --loss huber --compliance 2,3"
)


def add_selection(p: argparse.ArgumentParser) -> None:
    """--select cv, --folds, --seed."""
    p.add_argument(
        "--select",
        choices=SELECTIONS,
        help="cv: choose the model by K-fold cross-validation on the identification rows (see below)",
    )
    folds = f"with --select cv: folds of whole poses (default {DEFAULT_FOLDS})"
    p.add_argument("--folds", metavar="K", type=positive_int, help=folds)
    p.add_argument(
        "--seed", metavar="N", type=seed, help=f"with --select cv: seed of the folds (default {DEFAULT_SEED})"
    )


def add(p: argparse.ArgumentParser) -> None:
    describe(p, _DESCRIPTION, _EPILOG)
    p.add_argument("--data", metavar="FILE", required=True, help="measurement CSV ('-': standard input)")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (created if needed)")
    add_solver(p)
    p.add_argument("--params", metavar="LIST", help=_PARAMS_HELP)
    p.add_argument("--frame", choices=FRAMES, help="frame of the measured points (default: the file's '# frame:')")
    p.add_argument("--compliance", metavar="JOINTS", type=joint_list, help="identify these joints' compliance: 2,3")
    p.add_argument("--gravity", metavar="JOINTS", type=joint_list, help=_GRAVITY_HELP)
    add_payload_com(p)
    add_selection(p)
    add_offset(p, "see below")
    p.add_argument("--identify-targets", action="store_true", help=_IDENTIFY_TARGETS_HELP)
    add_set_flags(p, "rank far below the model's, not converged, residuals far above sigma")
    add_model(p)
    add_urdf_chain(p, "calibrate any serial robot: its URDF (instead of --model)")


_PARAMS_HELP = (
    "parameters to identify (default: kinematic, plus base for tracker-frame data, plus target when the sphere "
    "offsets are not given and there are several spheres or the tracker frame, plus the --compliance joints)"
)
_GRAVITY_HELP = "identify these joints' gravity deflection without link masses: 2,3"
_IDENTIFY_TARGETS_HELP = "identify the sphere offsets even when they are given (the given ones are the start)"
