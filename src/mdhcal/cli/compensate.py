"""``mdhcal compensate``: corrected joint commands for nominal joint targets."""

from __future__ import annotations

import argparse
import sys

from .._file_kinds import COMMANDS
from ..calibration.files import check_calibration_set, load_calibration
from ..exceptions import MdhcalError
from ..identification.parameters import GRAVITY, HARMONIC, SCALE
from ..units import DEG, MM
from ..workflow.commands import CompensateOptions, compensate, load_targets
from ._cartesian import add_cartesian, run_poses
from ._common import note, positive, subparser
from ._model import OptionError
from ._outputs import check_output, csv_input, shown, write_output
from ._trust import warn_untrusted_calibration

_PRISMATIC_MM = CompensateOptions.max_prismatic_correction / MM


def add(sub, common) -> None:
    p = subparser(
        sub,
        common,
        "compensate",
        "corrected joint commands for nominal joint targets",
        "For each nominal joint target, compute the joint command that makes the calibrated arm reach the flange "
        "pose the nominal model promises (position and orientation), and the Cartesian flange target to send to "
        "a controller that takes poses. When the calibration holds joint compliances, gravity or scale errors "
        "(identify --compliance, --gravity, --params ...,scale), "
        "the command also makes up for the joints' deflection under gravity and each row's payload.",
        "targets CSV: comment lines '#', a header, one row per pose: q1_deg..q6_deg (required; or _rad, _mm,\n"
        "_m, or the joint's name: torso_lift_joint_m), pose and payload_kg (optional; with a joint deflection\n"
        "in the calibration, rows are solved per payload, 0 kg without the column). A measurement CSV and a\n"
        "'mdhcal plan-poses' file work too.\n"
        "output CSV: pose, [payload_kg], the targets' joint columns (same names, order and units; corrected\n"
        "controller values), x_mm, y_mm, z_mm, roll_deg, pitch_deg, yaw_deg (URDF rpy of the flange),\n"
        "position_error_mm, orientation_error_deg, status.\n"
        "Only rows whose status is 'ok' may be sent; other rows have empty commands and say why: a target\n"
        "outside the model's joint limits, a command outside them, no convergence, or a correction larger\n"
        "than --max-correction-deg (revolute) / --max-correction-mm (prismatic).\n"
        "Exit 0 when at least one row is ok (the others are counted on stderr), 1 when none is.\n"
        "'-' reads the targets from standard input (--targets -) or writes the CSV to standard output\n"
        "(-o -; the other lines then go to stderr). An existing FILE is only replaced if mdhcal wrote it\n"
        "(or with --force); a symbolic link never is.\n\n"
        "example: mdhcal compensate --calibration calib/calibration.yaml --targets program.csv -o corrected.csv",
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="calibration.yaml")
    p.add_argument("--targets", metavar="FILE", help="nominal joint targets CSV ('-': stdin)")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="the CSV file to write ('-': stdout)")
    p.add_argument("--force", action="store_true", help="replace FILE even if mdhcal did not write it")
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
        default=_PRISMATIC_MM,
        help=f"largest allowed change of a prismatic joint (default {_PRISMATIC_MM:g} mm)",
    )
    add_cartesian(p)  # --poses, --work, --tool, --path
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    if (args.poses is None) == (args.targets is None):  # Cartesian targets: cli/_cartesian.py
        raise OptionError("--targets", "give --targets (joint targets) or --poses (TCP poses), one of them")
    if args.poses is not None:
        return run_poses(args)
    for flag, given in (("--work", args.work is not None), ("--tool", args.tool is not None), ("--path", args.path)):
        if given:  # joint targets have no work frame, TCP or path: the option would be ignored unsaid
            raise OptionError(flag, "goes with --poses (TCP poses), not with --targets (joint targets)")
    rules = {"kind": COMMANDS, "force": args.force, "inputs": [args.targets, args.calibration]}
    check_output(args.output, **rules)  # before the work
    check_calibration_set(args.calibration)
    calibration = load_calibration(args.calibration)
    warn_untrusted_calibration(calibration, args.calibration)
    path, text = csv_input(args.targets)
    targets = load_targets(path, calibration.nominal_table, text=text)  # limits judged per row
    options = CompensateOptions(args.max_correction_deg * DEG, args.max_correction_mm * MM)
    commands = compensate(calibration, targets, options=options)
    result = commands.result
    written = write_output(args.output, commands.csv_text(), **rules)
    info = sys.stderr if written is None else sys.stdout  # with '-o -' stdout holds the CSV alone
    n, n_ok = len(result.status), result.n_ok
    print(f"wrote {'the CSV to standard output' if written is None else written}: {n} rows, {n_ok} ok", file=info)
    for text in commands.notes:
        note(text)
    if commands.payloads_kg:
        payloads = ", ".join(f"{v:g}" for v in commands.payloads_kg)
        without = "" if targets.payload_kg is not None else " (no payload_kg column: 0 kg)"
        print(
            f"  joint deflection compensated ({_deflection_text(calibration)}) at payloads {payloads} kg{without}",
            file=info,
        )
    if n_ok == 0:
        where = "the CSV" if written is None else written
        raise MdhcalError(f"{shown(args.targets)}: no target could be corrected (see the status column of {where})")
    if n_ok < n:
        bad = [pid for pid, ok in zip(targets.pose_ids, result.ok, strict=True) if not ok]
        listed = ", ".join(bad[:5]) + (", ..." if len(bad) > 5 else "")
        print(
            f"mdhcal: warning: {n - n_ok} of {n} rows are not ok ({listed}); they have no commands, "
            "see the status column",
            file=sys.stderr,
        )
    return 0


def _deflection_text(calibration) -> str:
    """``c2 = 5e-08, c3 = 1e-07 rad/(N m); gravity of joints 2, 3; scale s1, s2`` for what moves the joints."""
    parts = []
    if calibration.compliance:
        parts.append(", ".join(f"c{j} = {c:.4g}" for j, c in sorted(calibration.compliance.items())) + " rad/(N m)")
    parameters = calibration.joint_parameters[0]
    gravity = sorted({p.index for p in parameters if p.group == GRAVITY})
    if gravity:
        parts.append(f"gravity of joint{'s' * (len(gravity) > 1)} {', '.join(str(j) for j in gravity)}")
    scale = [p.name for p in parameters if p.group == SCALE]
    if scale:
        parts.append(f"scale {', '.join(scale)}")
    harmonic = [p.name for p in parameters if p.group == HARMONIC]
    if harmonic:
        parts.append(f"harmonic {', '.join(harmonic)}")
    return "; ".join(parts)
