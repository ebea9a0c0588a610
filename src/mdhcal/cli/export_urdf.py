"""``mdhcal export-urdf``: a calibration's URDF for a payload and region (:func:`mdhcal.workflow.export_robot_urdf`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .._file_kinds import URDF
from ..workflow import export_robot_urdf, load_targets
from ._common import load_model_of
from ._model import OptionError
from ._outputs import check_output, csv_input
from ._trust import load_checked


def run(args: argparse.Namespace) -> int:
    inputs = [args.calibration, args.working, args.urdf, args.model]
    path = check_output(args.output, kind=URDF, force=args.force, inputs=inputs)
    if path is None:
        raise OptionError("-o", "give a file (the URDF cannot go to standard output)")
    saved = load_checked(args.calibration)  # the warning of a calibration written untrusted
    robot = load_model_of(args)
    working = None
    if args.working is not None:
        source, text = csv_input(args.working)
        working = load_targets(source, saved.calibration.nominal_table, text=text).q
    exported = export_robot_urdf(
        saved,
        path,
        robot=robot,
        payload_kg=args.payload_kg,
        working=working,
        working_source=f"configurations of {Path(args.working).name}" if args.working else "working configurations",
        temperature_c=args.temp_c,
        force=args.force,
        inputs=inputs,
    )
    print(exported.summary())
    return 0
