"""``mdhcal compensate``: corrected joint commands for nominal joint targets."""

from __future__ import annotations

import argparse
import sys

from .._file_kinds import COMMANDS
from ..calibration.files import check_calibration_set, load_calibration
from ..exceptions import MdhcalError
from ..report.summary import deflection_text
from ..units import DEG, MM
from ..workflow.commands import CompensateOptions, compensate, load_targets
from ._cartesian import run_poses
from ._common import note
from ._model import OptionError
from ._outputs import check_output, csv_input, shown, write_output
from ._trust import warn_untrusted_calibration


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
            f"  joint deflection compensated ({deflection_text(calibration)}) at payloads {payloads} kg{without}",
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
