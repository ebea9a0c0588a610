"""The flags and help of ``mdhcal view`` (argparse only; the run: :mod:`mdhcal.cli.view`)."""

from __future__ import annotations

import argparse

from ._shared import add_limit_margin, add_model, add_offset, add_package_dir, describe, positive, positive_int


def add(p: argparse.ArgumentParser) -> None:
    describe(
        p,
        "Draw the nominal URDF (ghost) and the calibrated arm (the full model at each pose's payload; corrected.urdf "
        "as a layer of its own when it differs) with their own meshes, at every pose of --data (a slider steps: "
        "the pose's measured points, coloured by their residual, its errors before and after as magnified "
        "arrows, its id and errors in mm). Opens a meshcat server on this machine only "
        "(127.0.0.1; --host to widen) and prints its URL (Ctrl-C or SIGTERM stops it), or writes the scene as one "
        "self-contained HTML file with --html (no server).",
        "--pose: a pose id of the data, or a 1-based row number; default: the pose with the median error\n"
        "before calibration (the home pose without --data).\n"
        "--urdf/--base-frame: the robot's own URDF as the nominal model drawn (default: the URDF mdhcal\n"
        "generates from the MD-H table); meshes of package:// URIs are looked up in --package-dir,\n"
        "ROS_PACKAGE_PATH and example-robot-data; a primitive (noted in the legend) stands in for a missing one.\n\n"
        "example: mdhcal view --calibration calib/calibration.yaml --data data.csv --html scene.html",
    )
    p.add_argument("--calibration", metavar="FILE", help="calibration.yaml (default: the nominal model only)")
    p.add_argument("--data", metavar="FILE", help="measurement CSV whose points to show ('-': standard input)")
    p.add_argument("--pose", metavar="K", help="pose shown first")
    p.add_argument(
        "--magnify",
        metavar="K",
        type=positive,
        help="draw the corrected arm's difference from the nominal K times larger (default: a round K that "
        "draws the largest displacement of a link about 15 cm; 1: true to scale)",
    )
    p.add_argument("--urdf", metavar="FILE", help="the robot's URDF, drawn as the nominal model")
    p.add_argument("--base-frame", metavar="LINK", help="with --urdf: the link the MD-H base is expressed in")
    add_package_dir(p)
    p.add_argument("--html", metavar="FILE", help="write a self-contained HTML file instead of serving")
    p.add_argument("--force", action="store_true", help="with --html: replace FILE even if mdhcal did not write it")
    p.add_argument("--open", action="store_true", help="also open the viewer in the web browser")
    p.add_argument(
        "--host",
        metavar="ADDR",
        help="address the live viewer listens on (default 127.0.0.1: this machine only; 0.0.0.0: every interface)",
    )
    p.add_argument(
        "--register-poses",
        metavar="K",
        type=positive_int,
        help="a new set-up: draw --data through its own registration on K spread poses (calibration frozen)",
    )
    add_offset(p, "without --calibration only (default: as for identify)")
    add_model(p)
    add_limit_margin(p)
