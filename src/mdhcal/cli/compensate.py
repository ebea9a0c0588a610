"""``mdhcal compensate``: corrected joint commands for joint targets, or the poses to send for TCP poses."""

from __future__ import annotations

import argparse
import sys

from .._file_kinds import COMMANDS
from ..calibration.cartesian import CartesianOptions
from ..model.rotations import transform_from_xyz_rpy
from ..units import DEG, MM
from ..workflow import CompensateOptions, compensate, compensate_poses, load_poses, load_targets
from ._common import note
from ._model import OptionError
from ._outputs import check_output, csv_input, is_stdio, shown, write_output
from ._trust import load_checked


def run(args: argparse.Namespace) -> int:
    if (args.poses is None) == (args.targets is None):
        raise OptionError("--targets", "give --targets (joint targets) or --poses (TCP poses), one of them")
    for flag, given in (("--work", args.work is not None), ("--tool", args.tool is not None), ("--path", args.path)):
        if given and args.targets is not None:  # joint targets have no work frame, TCP or path
            raise OptionError(flag, "goes with --poses (TCP poses), not with --targets (joint targets)")
    source = args.targets if args.poses is None else args.poses
    rules = {"kind": COMMANDS, "force": args.force, "inputs": [source, args.calibration]}
    check_output(args.output, **rules)  # before the work
    calibration = load_checked(args.calibration).calibration
    path, text = csv_input(source)
    bounds = {"max_correction": args.max_correction_deg * DEG, "max_prismatic_correction": args.max_correction_mm * MM}
    if args.poses is None:
        targets = load_targets(path, calibration.nominal_table, text=text)  # limits judged per row
        commands = compensate(calibration, targets, options=CompensateOptions(**bounds))
    else:
        frames = {"transform_base_to_work": _frame(args.work), "transform_flange_to_tool": _frame(args.tool)}
        options = CartesianOptions(**frames, path=args.path, **bounds)
        commands = compensate_poses(
            calibration, load_poses(path, calibration.nominal_table, text=text), options=options
        )
    where, info = write_output(args.output, commands.csv_text(), **rules)
    print(commands.summary(where), file=info)
    for line in commands.notes:
        note(line)
    for line in commands.details():
        print(line, file=info)
    if args.poses is None:
        commands.refuse_unsendable(shown(args.targets), "the CSV" if is_stdio(args.output) else where)
    else:
        commands.refuse_unsendable(shown(args.poses))
    if commands.warning():
        print(f"mdhcal: warning: {commands.warning()}", file=sys.stderr)
    return 0


def _frame(values: tuple[float, ...] | None):
    """``X,Y,Z,R,P,Y`` in mm and deg as a transform, shape (4, 4); None for None."""
    if values is None:
        return None
    return transform_from_xyz_rpy([v * MM for v in values[:3]], [v * DEG for v in values[3:]])
