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
from ._common import add_model, load_model_noted, non_negative, subparser
from ._model import OptionError
from ._outputs import check_output, csv_input
from ._thermal_flags import check_temperature_flag, temperature_flag, temperature_text

_EPILOG = (
    "A URDF has no place for joint deflection (compliance, --gravity) or joint scale errors. For such a\n"
    "calibration the URDF is its rigid equivalent: the rigid MD-H geometry that best reproduces mdhcal's\n"
    "full model (flange position and orientation, 1 mrad counted as 0.1 mm) at --payload-kg over a dense\n"
    "sample of the identification poses' joint ranges (recorded in calibration.yaml), or over the\n"
    "configurations of --working FILE (a joint-target CSV: q1_deg..q6_deg, as 'mdhcal compensate' reads).\n"
    "At the recorded payload and region it is the geometry corrected.urdf carries (the identification's\n"
    "cross-validated choice, the rigid equivalent or the geometric-only fit), so the file is corrected.urdf\n"
    "again. A rigid model cannot follow a configuration-dependent sag: the command prints what the URDF\n"
    "holds against the full model. For a purely geometric calibration the URDF is its corrected.urdf.\n\n"
    "--model / --urdf (with --base-frame, --tip-frame): the model the calibration was identified with, so\n"
    "that the URDF is that robot's own file corrected (default: the arm shipped with mdhcal).\n"
    "An existing FILE is only replaced when mdhcal wrote it (or with --force); a symbolic link never is.\n\n"
    "example: mdhcal export-urdf --calibration calib/calibration.yaml --payload-kg 210 -o robot_210kg.urdf"
)


def add(sub, common) -> None:
    p = subparser(
        sub,
        common,
        "export-urdf",
        "the URDF of a calibration for a payload and region",
        "Write the URDF of a calibration: for a calibration with joint deflection or scale errors, its rigid "
        "equivalent at a payload, over the identification joint ranges or a working set.",
        _EPILOG,
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="calibration.yaml from 'mdhcal identify'")
    p.add_argument(
        "--payload-kg", metavar="KG", type=non_negative, help="payload [kg] (default: the one calibration.yaml records)"
    )
    p.add_argument(
        "--temp-c",
        metavar="T",
        type=temperature_flag,
        help="with a thermal calibration: the URDF at T [deg C] (default: its reference temperature)",
    )
    p.add_argument("--working", metavar="FILE", help="joint-target CSV: the region to fit over (default: recorded)")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="the URDF file to write")
    p.add_argument("--force", action="store_true", help="replace FILE even if mdhcal did not write it")
    add_model(p)
    p.add_argument("--urdf", metavar="FILE", help="the robot's own URDF the calibration was identified with")
    p.add_argument("--base-frame", metavar="B", help="with --urdf: the chain's first frame")
    p.add_argument("--tip-frame", metavar="T", help="with --urdf: the chain's last frame")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from ..workflow import corrected_urdf_text
    from .identify import load_chain_model

    inputs = [args.calibration, args.working, args.urdf, args.model]
    rules = {"kind": URDF, "force": args.force, "inputs": inputs}
    path = check_output(args.output, **rules)
    if path is None:
        raise OptionError("-o", "give a file (the URDF cannot go to standard output)")
    run_id = check_calibration_set(args.calibration)
    calibration = load_calibration(args.calibration)
    model = load_chain_model(args) if args.urdf else load_model_noted(args.model)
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
