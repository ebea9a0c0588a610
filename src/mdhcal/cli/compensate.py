"""``mdhcal compensate``: corrected joint commands for nominal joint targets."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..calibration.compensation import DEFAULT_MAX_PRISMATIC_CORRECTION
from ..calibration.files import load_calibration
from ..calibration.payloads import compensate, write_compensation
from ..exceptions import MdhcalError
from ..measurements.targets import load_targets
from ..units import DEG, MM
from ._common import positive, subparser
from ._files import guard_outputs, make_output_dir


def add(sub, common) -> None:
    p = subparser(
        sub,
        common,
        "compensate",
        "corrected joint commands for nominal joint targets",
        "For each nominal joint target, compute the joint command that makes the calibrated arm reach the flange "
        "pose the nominal model promises (position and orientation), and the Cartesian flange target to send to "
        "a controller that takes poses. When the calibration holds joint compliances (identify --compliance), "
        "the command also makes up for the joints' deflection under gravity and each row's payload.",
        "targets CSV: comment lines '#', a header, one row per pose: q1_deg..q6_deg (required; or _rad, _mm,\n"
        "_m, or the joint's name: torso_lift_joint_m), pose and payload_kg (optional; with joint compliances\n"
        "in the calibration, rows are solved per payload, 0 kg without the column). A measurement CSV and a\n"
        "'mdhcal plan-poses' file work too.\n"
        "output CSV: pose, [payload_kg], the targets' joint columns (same names, order and units; corrected\n"
        "controller values), x_mm, y_mm, z_mm, roll_deg, pitch_deg, yaw_deg (URDF rpy of the flange),\n"
        "position_error_mm, orientation_error_deg, status.\n"
        "Only rows whose status is 'ok' may be sent; other rows have empty commands and say why: a target\n"
        "outside the model's joint limits, a command outside them, no convergence, or a correction larger\n"
        "than --max-correction-deg (revolute) / --max-correction-mm (prismatic).\n"
        "Exit 0 when at least one row is ok (the others are counted on stderr), 1 when none is.\n\n"
        "example: mdhcal compensate --calibration calib/calibration.yaml --targets program.csv -o corrected.csv",
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="calibration.yaml")
    p.add_argument("--targets", metavar="FILE", required=True, help="nominal joint targets CSV")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="the CSV file to write")
    p.add_argument(
        "--max-correction-deg",
        metavar="DEG",
        type=positive,
        default=5.0,
        help="largest allowed change of a revolute joint (default 5 deg; more means a near-singular pose)",
    )
    p.add_argument(
        "--max-correction-mm",
        metavar="MM",
        type=positive,
        default=DEFAULT_MAX_PRISMATIC_CORRECTION / MM,
        help=f"largest allowed change of a prismatic joint (default {DEFAULT_MAX_PRISMATIC_CORRECTION / MM:g} mm)",
    )
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    output = Path(args.output)
    guard_outputs([output], [Path(args.targets), Path(args.calibration)])
    calibration = load_calibration(args.calibration)
    targets = load_targets(args.targets, calibration.nominal_table, check_limits=False)  # judged per row
    done = compensate(
        calibration,
        targets,
        max_correction=args.max_correction_deg * DEG,
        max_prismatic_correction=args.max_correction_mm * MM,
    )
    result = done.result
    make_output_dir(output.parent)
    write_compensation(output, calibration.nominal_table, targets, result)
    n, n_ok = len(result.status), result.n_ok
    print(f"wrote {output}: {n} rows, {n_ok} ok")
    if done.payloads_kg:
        values = ", ".join(f"c{j} = {c:.4g}" for j, c in sorted(calibration.compliance.items()))
        payloads = ", ".join(f"{v:g}" for v in done.payloads_kg)
        without = "" if targets.payload_kg is not None else " (no payload_kg column: 0 kg)"
        print(f"  joint deflection compensated ({values} rad/(N m)) at payloads {payloads} kg{without}")
    if n_ok == 0:
        raise MdhcalError(f"{args.targets}: no target could be corrected (see the status column of {output})")
    if n_ok < n:
        bad = [pid for pid, ok in zip(targets.pose_ids, result.ok, strict=True) if not ok]
        shown = ", ".join(bad[:5]) + (", ..." if len(bad) > 5 else "")
        print(
            f"mdhcal: warning: {n - n_ok} of {n} rows are not ok ({shown}); they have no commands, "
            "see the status column",
            file=sys.stderr,
        )
    return 0
