"""The flags and help of ``mdhcal export-urdf`` (argparse only; the run: :mod:`mdhcal.cli.export_urdf`)."""

from __future__ import annotations

import argparse

from ._shared import FILE_RULE, add_model, add_output, add_urdf_chain, describe, non_negative, temperature

_EPILOG = (
    "A URDF has no place for joint deflection (compliance, --gravity) or joint scale errors. For such a\n"
    "calibration the URDF is its rigid equivalent: the rigid MD-H geometry that best reproduces mdhcal's\n"
    "full model (flange position and orientation, 1 mrad counted as 0.1 mm) at --payload-kg over the\n"
    "identification poses' joint ranges (recorded in calibration.yaml) or the configurations of --working.\n"
    "At the recorded payload and region the file is corrected.urdf again; the command prints what the URDF\n"
    "holds against the full model. For a purely geometric calibration the URDF is its corrected.urdf.\n"
    "--model / --urdf: the model the calibration was identified with, so that the URDF is that robot's\n"
    f"own file corrected (default: the arm shipped with mdhcal). {FILE_RULE}\n\n"
    "example: mdhcal export-urdf --calibration calib/calibration.yaml --payload-kg 210 -o robot_210kg.urdf"
)


def add(p: argparse.ArgumentParser) -> None:
    describe(
        p,
        "Write the URDF of a calibration: for a calibration with joint deflection or scale errors, its rigid "
        "equivalent at a payload, over the identification joint ranges or a working set.",
        _EPILOG,
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="calibration.yaml from 'mdhcal identify'")
    p.add_argument(
        "--payload-kg", metavar="KG", type=non_negative, help="payload [kg] (default: the one calibration.yaml records)"
    )
    at = "with a thermal calibration: the URDF at T [deg C] (default: its reference temperature)"
    p.add_argument("--temp-c", metavar="T", type=temperature, help=at)
    p.add_argument("--working", metavar="FILE", help="joint-target CSV: the region to fit over (default: recorded)")
    add_output(p, "the URDF file to write")
    add_model(p)
    add_urdf_chain(p, "the robot's own URDF the calibration was identified with")
