"""The flags and help of ``mdhcal update`` (argparse only; the run: :mod:`mdhcal.cli.update`)."""

from __future__ import annotations

import argparse

from ._shared import SET_RULE, add_set_flags, add_solver, describe


def add(p: argparse.ArgumentParser) -> None:
    describe(
        p,
        "Update an existing calibration with a few new measured poses (after wear, maintenance or a crash): the "
        "previous values and their covariance are the prior, widened by a drift that is learnt from the new "
        "poses, so only the parameters the new data show to have moved change. Tracker-frame data are "
        "registered afresh (the tracker has usually moved).",
        "writes into DIR: calibration.yaml (its 'parent' records the previous file's sha256 and date,\n"
        "'update' the learnt drift), corrected.mdh.yaml, corrected.urdf, report.html.\n"
        f"{SET_RULE}\n"
        "Rows whose set is 'validation' are held out and compared; all others update. Prints the learnt drift,\n"
        "the changes, and the previous against the updated calibration on the new poses.\n\n"
        "refused (exit 1, nothing written): a previous covariance that is not positive definite, measured\n"
        "points that cannot be the arm's, and an update that is not trustworthy: a rank below 0.9 of what\n"
        "as many well-spread poses give, no convergence, residuals above 100 sigma, or a parameter that\n"
        "moved more than 10 prior sigmas (previous std and drift; another arm). --accept-untrusted writes\n"
        "the latter anyway, marked in every output.\n\n"
        "example: mdhcal update --calibration calib/calibration.yaml --data week12.csv --out calib-week12",
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="the previous calibration.yaml")
    p.add_argument("--data", metavar="FILE", required=True, help="measurement CSV of the new poses ('-': stdin)")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (not the previous one's)")
    add_solver(p)
    untrusted = "rank far below the model's, not converged, residuals far above sigma, a change far beyond its prior"
    add_set_flags(p, untrusted)
