"""``mdhcal compensate --poses``: Cartesian targets and paths (the flags: :mod:`mdhcal.cli.flags.compensate`)."""

from __future__ import annotations

import argparse
import sys

from .._file_kinds import COMMANDS
from ..calibration.cartesian import CartesianOptions
from ..calibration.files import check_calibration_set, load_calibration
from ..calibration.pose_files import compensate_pose_file
from ..exceptions import MdhcalError
from ..identification import temperature_note
from ..model.rotations import transform_from_xyz_rpy
from ..units import DEG, MM
from ._common import note
from ._outputs import check_output, csv_input, shown, write_output
from ._trust import warn_untrusted_calibration


def _transform(values: tuple[float, ...] | None):
    return (
        None if values is None else transform_from_xyz_rpy([v * MM for v in values[:3]], [v * DEG for v in values[3:]])
    )


def run_poses(args: argparse.Namespace) -> int:
    """Compensate a TCP pose file."""
    rules = {"kind": COMMANDS, "force": args.force}
    rules["inputs"] = [args.poses, args.calibration]
    check_output(args.output, **rules)
    check_calibration_set(args.calibration)
    calibration = load_calibration(args.calibration)
    warn_untrusted_calibration(calibration, args.calibration)
    options = CartesianOptions(
        transform_base_to_work=_transform(args.work),
        transform_flange_to_tool=_transform(args.tool),
        path=args.path,
        max_correction=args.max_correction_deg * DEG,
        max_prismatic_correction=args.max_correction_mm * MM,
    )
    path, text = csv_input(args.poses)
    poses, result, csv_text = compensate_pose_file(calibration, path, text=text, options=options)
    written = write_output(args.output, csv_text, **rules)
    info = sys.stderr if written is None else sys.stdout
    n, n_ok = len(result.status), int(result.ok.sum())
    print(f"wrote {'the CSV to standard output' if written is None else written}: {n} poses, {n_ok} ok", file=info)
    thermal_note = temperature_note(calibration.thermal, poses.temperature_c, "the poses")
    if thermal_note:
        note(thermal_note)
    ids = poses.pose_ids
    if result.singular_rows:
        rows = result.singular_rows
        print(f"  near a wrist singularity: {len(rows)} poses, {ids[rows[0]]} .. {ids[rows[-1]]}", file=info)
    if result.jump_rows:
        print(f"  correction jumps at: {', '.join(ids[k] for k in result.jump_rows[:10])}", file=info)
    if n_ok == 0:
        raise MdhcalError(f"{shown(args.poses)}: no pose could be compensated (see the status column)")
    if n_ok < n:
        bad = [pid for pid, ok in zip(ids, result.ok, strict=True) if not ok]
        listed = ", ".join(bad[:5]) + (", ..." if len(bad) > 5 else "")
        print(f"mdhcal: warning: {n - n_ok} of {n} poses are not ok ({listed}); see the status column", file=sys.stderr)
    return 0
