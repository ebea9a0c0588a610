"""``mdhcal export-urdf``: the URDF of a calibration for a payload and a region."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._file_kinds import URDF
from ..calibration.files import check_calibration_set, load_calibration
from ..calibration.rigid_record import rigid_description
from ..calibration.urdf_export import export_urdf
from ..measurements.targets import load_targets
from ..workflow import corrected_urdf_text
from ._common import load_model_of
from ._model import OptionError
from ._outputs import check_output, csv_input
from ._thermal_flags import check_temperature_flag, temperature_text


def run(args: argparse.Namespace) -> int:
    inputs = [args.calibration, args.working, args.urdf, args.model]
    rules = {"kind": URDF, "force": args.force, "inputs": inputs}
    path = check_output(args.output, **rules)
    if path is None:
        raise OptionError("-o", "give a file (the URDF cannot go to standard output)")
    run_id = check_calibration_set(args.calibration)
    calibration = load_calibration(args.calibration)
    model = load_model_of(args)
    if model.table.joint_names != calibration.nominal_table.joint_names:
        raise OptionError("--model", f"its joints {model.table.joint_names} are not the calibration's")
    check_temperature_flag(calibration, args.temp_c)
    working = None
    if args.working is not None:
        source, text = csv_input(args.working)
        working = load_targets(source, calibration.nominal_table, text=text).q
    record = export_urdf(
        calibration,
        path,
        payload_kg=args.payload_kg,
        working=working,
        working_source=f"configurations of {Path(args.working).name}" if args.working else "working configurations",
        nominal_urdf=model.urdf,
        urdf_text=corrected_urdf_text(model, calibration),
        run_id=run_id,
        force=args.force,
        inputs=inputs,
        temperature_c=args.temp_c,
    )
    if record is None and calibration.thermal is not None:
        print(f"wrote {path}: the corrected geometry, rigid at one temperature (a URDF holds no thermal drift)")
    elif record is None:
        print(f"wrote {path}: the corrected geometry (a purely geometric calibration: the URDF is its model)")
    else:
        print(f"wrote {path}: {rigid_description(record, calibration.parameters)}", file=sys.stdout)
    if temperature_text(calibration, args.temp_c):
        print(temperature_text(calibration, args.temp_c))
    return 0
