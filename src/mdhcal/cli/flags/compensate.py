"""The flags and help of ``mdhcal compensate`` (argparse only; the run: :mod:`mdhcal.cli.compensate`)."""

from __future__ import annotations

import argparse

from ...units import MM
from ...workflow.commands import CompensateOptions
from ._shared import FILE_RULE, STDOUT_RULE, add_output, checked, describe, numbers, positive

_PRISMATIC_MM = CompensateOptions.max_prismatic_correction / MM


_MAX_DEG_HELP = "largest allowed change of a revolute joint [deg] (default 5; more means a near-singular pose)"
_MAX_MM_HELP = f"largest allowed change of a prismatic joint [mm] (default {_PRISMATIC_MM:g})"
POSES_HELP = (
    "TCP poses CSV ('-': stdin), instead of --targets: x_mm,y_mm,z_mm and roll_deg,pitch_deg,yaw_deg (URDF rpy) "
    "or qw,qx,qy,qz, in the --work frame for the --tool; optional pose, payload_kg, temp_c and a joint guess "
    "q1_deg..qN_deg (the branch; else the previous row's solution). Output: the pose to send (same columns and "
    "convention), q1_deg.., position_error_mm, orientation_error_deg, status"
)


frame = checked(numbers, lambda v: len(v) == 6, "X,Y,Z,ROLL,PITCH,YAW in mm and deg")


def add_cartesian(p: argparse.ArgumentParser) -> None:
    """The flags of Cartesian targets."""
    p.add_argument("--poses", metavar="FILE", help=POSES_HELP)
    p.add_argument("--work", metavar="X,Y,Z,R,P,Y", type=frame, help="work-object frame in the base (default the base)")
    p.add_argument("--tool", metavar="X,Y,Z,R,P,Y", type=frame, help="TCP in the flange frame (default the flange)")
    p.add_argument("--path", action="store_true", help="the poses are one path: solved continuously, jumps flagged")


def add(p: argparse.ArgumentParser) -> None:
    describe(
        p,
        "For each nominal joint target, compute the joint command that makes the calibrated arm reach the flange "
        "pose the nominal model promises (position and orientation), and the Cartesian flange target to send to "
        "a controller that takes poses. When the calibration holds joint compliances, gravity or scale errors "
        "(identify --compliance, --gravity, --params ...,scale), "
        "the command also makes up for the joints' deflection under gravity and each row's payload.",
        "targets CSV: q1_deg..q6_deg (or _rad, _mm, _m, or the joint's name: torso_lift_joint_m), optional pose\n"
        "and payload_kg (rows are solved per payload; 0 kg without the column); a measurement CSV and a\n"
        "'mdhcal plan-poses' file work too. output CSV: pose, [payload_kg], the corrected joint columns (same\n"
        "names, order and units), the flange target x_mm..yaw_deg (URDF rpy), position_error_mm,\n"
        "orientation_error_deg, status (docs/data-formats.md).\n"
        "Only rows whose status is 'ok' may be sent; other rows have empty commands and say why: a target\n"
        "outside the model's joint limits, a command outside them, no convergence, or a correction larger\n"
        "than --max-correction-deg (revolute) / --max-correction-mm (prismatic).\n"
        "Exit 0 when at least one row is ok (the others are counted on stderr), 1 when none is.\n"
        f"--targets -: read from standard input. {STDOUT_RULE} {FILE_RULE}\n\n"
        "example: mdhcal compensate --calibration calib/calibration.yaml --targets program.csv -o corrected.csv",
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="calibration.yaml")
    p.add_argument("--targets", metavar="FILE", help="nominal joint targets CSV ('-': stdin)")
    add_output(p, "the CSV file to write ('-': stdout)")
    p.add_argument("--max-correction-deg", metavar="DEG", type=positive, default=5.0, help=_MAX_DEG_HELP)
    p.add_argument("--max-correction-mm", metavar="MM", type=positive, default=_PRISMATIC_MM, help=_MAX_MM_HELP)
    add_cartesian(p)  # --poses, --work, --tool, --path
