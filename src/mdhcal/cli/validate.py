"""``mdhcal validate``: accuracy before and after a calibration on measured poses."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..workflow import register, validate
from ._common import note, reading_table
from ._outputs import load_data, print_json, shown
from ._trust import load_checked


def run(args: argparse.Namespace) -> int:
    saved = load_checked(args.calibration)
    data, _ = load_data(args.data, reading_table(saved.calibration.nominal_table, args))
    urdf = saved.file(args.urdf_only) if args.urdf_only else None
    registering = _registering(args, saved.calibration)
    check = validate(saved, data, rows=args.rows, urdf=urdf, flange_frame=args.flange_frame, register=registering)
    if urdf is not None and not saved.wrote(urdf):
        note(f"{urdf} is not this calibration's URDF (another run's, or not mdhcal's): scored as given")
    if args.json:
        urdf_only = {"urdf_only": str(urdf)} if urdf is not None else {}
        head = {"calibration": str(args.calibration), "data": shown(args.data), "rows": check.rows}
        print_json({**head, "n_poses": check.n_poses, **urdf_only, **check.to_dict()})
        return 0
    for text in check.remarks("--register-poses K"):
        note(text)
    print(check.text(Path(shown(args.data)).name, urdf), file=sys.stdout)
    return 0


def _registering(args: argparse.Namespace, calibration) -> object:
    """validate's ``register``: K, pose ids, the registration on another file's poses, or None."""
    if args.register_poses is not None:
        return args.register_poses
    if args.register_ids is not None:
        return [p.strip() for p in args.register_ids.split(",") if p.strip()]
    if args.register is not None:
        poses, _ = load_data(args.register, reading_table(calibration.nominal_table, args))
        return register(calibration, poses)
    return None
