"""The ``mdhcal`` command line: ``build_parser()`` and ``main(argv)``.

Exit codes: 0 success; 1 bad data, or a calibration that cannot be done (one
line ``mdhcal: error: ...`` on stderr naming file, line and field; the
traceback only with ``--debug``); 2 usage errors. The jobs themselves live in
:mod:`mdhcal.workflow`; this module parses arguments and prints.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

import numpy as np

from . import __version__
from .compensate import corrected_joint_commands
from .exceptions import MdhcalError
from .export import load_calibration
from .measurements import MeasurementSet, load_measurements
from .metrics import Metrics, format_table6, format_table7
from .result import IdentificationResult
from .workflow import (
    DEMO_TARGET_OFFSET_MM,
    Evaluation,
    Model,
    OptionError,
    evaluate,
    guard_outputs,
    load_errors,
    load_model,
    load_targets,
    make_output_dir,
    nominal_calibration,
    representative_row,
    resolve_target_offsets,
    run_demo,
    run_identification,
    scene_points,
    scene_robots,
    select_rows,
    simulate_data,
    write_compensation,
    write_scene,
    write_simulated,
)

METHODS = ("damped", "ls", "gd")
LOSSES = ("linear", "huber", "cauchy")
DEFAULT_DEMO_DIR = "mdhcal-demo"

_EXIT_CODES = """exit codes:
  0  success
  1  bad input data, or a calibration that cannot be done (one line on stderr)
  2  usage error (unknown option, bad option value)"""


# --- argument types -------------------------------------------------------------


def _mm_triple(text: str) -> tuple[float, float, float]:
    """``X,Y,Z`` in mm."""
    try:
        values = tuple(float(v) for v in text.replace(" ", "").split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(abs(v) < float("inf") for v in values):
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in mm, got {text!r}")
    return values  # type: ignore[return-value]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def _positive(text: str) -> float:
    value = _non_negative(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


# --- parser ---------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The ``mdhcal`` argument parser with its subcommands."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help="show the full traceback of an error"
    )
    common.add_argument(
        "-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="no progress lines on stderr"
    )
    parser = argparse.ArgumentParser(
        prog="mdhcal",
        description="Kinematic calibration of heavy-load industrial robots: MD-H model with beta, "
        "laser-tracker data, damped least squares, corrected URDF and joint commands.",
        epilog=f"Start with 'mdhcal demo'. 'mdhcal COMMAND --help' describes each command.\n\n{_EXIT_CODES}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"mdhcal {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add in (_add_demo, _add_simulate, _add_identify, _add_validate, _add_compensate, _add_view):
        add(sub, common)
    return parser


def _subparser(sub, common, name: str, help: str, description: str, epilog: str) -> argparse.ArgumentParser:
    return sub.add_parser(
        name,
        parents=[common],
        help=help,
        description=description,
        epilog=f"{epilog}\n\n{_EXIT_CODES}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def _add_model(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model",
        metavar="M",
        help="nominal model: an MD-H table (robot.mdh.yaml), or a URDF with its "
        "table beside it (robot.urdf + robot.mdh.yaml); default: the heavy-load arm shipped with mdhcal",
    )


def _add_offset(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--target-offset-mm",
        metavar="X,Y,Z",
        type=_mm_triple,
        action="append",
        help=f"target-sphere centre in the flange frame [mm]; repeat once per sphere; {default}",
    )


def _add_demo(sub, common) -> None:
    p = _subparser(
        sub,
        common,
        "demo",
        "the paper's experiment, simulated, end to end",
        "Simulate the paper's experiment on the heavy-load arm (Table 5 errors, 50 identification and 50 "
        "validation poses, tracker sigma 0.01 mm, target sphere at (60, 40, 100) mm on the flange), then identify, "
        "validate on the held-out poses, export, and write the report and the 3-D scene. Prints Tables 6 and 7.",
        "writes into DIR: data.csv (simulated data, 'set' column), true_errors.yaml, calibration.yaml,\n"
        "corrected.mdh.yaml, corrected.urdf, report.html, scene.html",
    )
    p.add_argument(
        "--out", metavar="DIR", default=DEFAULT_DEMO_DIR, help=f"output folder (default ./{DEFAULT_DEMO_DIR})"
    )
    p.add_argument("--seed", metavar="K", type=_seed, default=0, help="seed of poses and noise (default 0)")
    _add_model(p)
    p.set_defaults(handler=_cmd_demo)


def _add_simulate(sub, common) -> None:
    p = _subparser(
        sub,
        common,
        "simulate",
        "write simulated laser-tracker data (CSV)",
        "Simulate a robot with known MD-H errors measured by a laser tracker, and write the data in the "
        "measurement CSV format (q1_deg..q6_deg, x_mm, y_mm, z_mm, sigma_mm, pose, [set]).",
        "--errors FILE: YAML or JSON mapping MD-H error names to values in mm / deg, e.g.\n"
        "  dd2: 0.208\n  dtheta3: -0.102\n"
        "(names not given are 0), or a calibration.yaml (its identified values).\n"
        "--split: N identification rows then N validation rows (2N in all, 'set' column).\n"
        "The file starts with '# simulated by mdhcal' and '# target_offset_mm: X, Y, Z', which\n"
        "'mdhcal identify' reads. An existing file is only replaced if mdhcal simulated it (or with --force).\n\n"
        "example: mdhcal simulate --poses 50 --split -o data.csv",
    )
    p.add_argument(
        "--poses", metavar="N", type=_positive_int, required=True, help="number of poses (per set with --split)"
    )
    p.add_argument(
        "--errors",
        metavar="table5|random|FILE",
        default="table5",
        help="true MD-H errors: the paper's Table 5 (default), random (0.5 mm / 0.05 deg std), or a file",
    )
    p.add_argument(
        "--noise-mm",
        metavar="S",
        type=_non_negative,
        default=0.01,
        help="tracker noise std per axis [mm] (default 0.01)",
    )
    p.add_argument("--seed", metavar="K", type=_seed, default=0, help="seed of errors, poses and noise (default 0)")
    _add_offset(p, "default 60,40,100")
    p.add_argument("--split", action="store_true", help="write N identification and N validation rows")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="the CSV file to write")
    p.add_argument("--force", action="store_true", help="replace FILE even if mdhcal did not simulate it")
    _add_model(p)
    p.set_defaults(handler=_cmd_simulate)


def _add_identify(sub, common) -> None:
    p = _subparser(
        sub,
        common,
        "identify",
        "identify the MD-H errors from tracker data",
        "Identify the MD-H errors from laser-tracker data and write the calibration. If the CSV has a 'set' "
        "column, rows marked 'validation' are held out and reported as validation; all other rows identify.",
        "writes into DIR: calibration.yaml, corrected.mdh.yaml, corrected.urdf, report.html\n\n"
        "--params: comma-separated names (dd3, dalpha2, dbeta2, target1_x, base_rz, c2, ...) and groups:\n"
        "  kinematic  the MD-H errors of Eq. (4)      base    tracker-to-base transform (tracker-frame data)\n"
        "  target     sphere offsets in the flange    compliance  joint compliance c2, c3 (needs payload_kg)\n"
        "  theta, d, a, alpha, beta (one MD-H kind)   link1..link6 (one link's errors)\n"
        "  '-name' drops a name or group: --params=-link6 (from the default) or --params=kinematic,-dbeta2;\n"
        "  a list that starts with '-' needs the '=' form.\n"
        "Parameters the data cannot separate are found by rank analysis and held at nominal.\n\n"
        "target offset: --target-offset-mm, else the '# target_offset_mm:' comment of the data file\n"
        "(mdhcal simulate writes one), else 0,0,0.\n\n"
        "example: mdhcal identify --data data.csv --out calib",
    )
    p.add_argument("--data", metavar="FILE", required=True, help="measurement CSV")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (created if needed)")
    p.add_argument(
        "--method",
        choices=METHODS,
        default="damped",
        help="damped least squares (default), direct least squares (ls), gradient descent (gd)",
    )
    p.add_argument(
        "--loss",
        choices=LOSSES,
        default="linear",
        help="linear least squares (default), or a robust loss that down-weights outlier poses",
    )
    p.add_argument(
        "--params",
        metavar="LIST",
        help="parameters to identify (default: kinematic, plus base for tracker-frame data, plus target "
        "when the sphere offsets are not given and there are several spheres or the tracker frame)",
    )
    _add_offset(p, "see below")
    p.add_argument(
        "--json", action="store_true", help="print the result as JSON on stdout (human-readable text goes to stderr)"
    )
    p.add_argument("--no-report", action="store_true", help="do not write report.html")
    _add_model(p)
    p.set_defaults(handler=_cmd_identify)


def _add_validate(sub, common) -> None:
    p = _subparser(
        sub,
        common,
        "validate",
        "accuracy before and after a calibration on measured poses",
        "Compare the nominal and the calibrated model with measured poses: Tables 6 and 7 of the paper and the "
        "improvement eta of Eq. (14) per metric.",
        "--rows auto: the rows whose set is 'validation' if the file has any, else all rows.\n"
        "--json: {before, after, improvement_percent, ...}; before/after as in the identify JSON.\n\n"
        "example: mdhcal validate --calibration calib/calibration.yaml --data data.csv",
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="calibration.yaml from 'mdhcal identify'")
    p.add_argument("--data", metavar="FILE", required=True, help="measurement CSV")
    p.add_argument(
        "--rows",
        choices=("auto", "all", "validation", "identification"),
        default="auto",
        help="which rows to evaluate (default auto)",
    )
    p.add_argument("--json", action="store_true", help="print the metrics as JSON on stdout")
    p.set_defaults(handler=_cmd_validate)


def _add_compensate(sub, common) -> None:
    p = _subparser(
        sub,
        common,
        "compensate",
        "corrected joint commands for nominal joint targets",
        "For each nominal joint target, compute the joint command that makes the calibrated arm reach the flange "
        "pose the nominal model promises (position and orientation), and the Cartesian flange target to send to "
        "a controller that takes poses.",
        "targets CSV: q1_deg..q6_deg (required), pose and payload_kg (optional; payload is carried\n"
        "through, the geometric calibration does not depend on it). A measurement CSV works too.\n"
        "output CSV: pose, [payload_kg], q1_deg..q6_deg (corrected), x_mm, y_mm, z_mm, roll_deg, pitch_deg,\n"
        "yaw_deg (URDF rpy of the flange), position_error_mm, orientation_error_deg, status.\n"
        "Only rows whose status is 'ok' may be sent; other rows have empty commands and say why.\n"
        "Exit 0 when at least one row is ok (the others are counted on stderr), 1 when none is.\n\n"
        "example: mdhcal compensate --calibration calib/calibration.yaml --targets program.csv -o corrected.csv",
    )
    p.add_argument("--calibration", metavar="FILE", required=True, help="calibration.yaml")
    p.add_argument("--targets", metavar="FILE", required=True, help="nominal joint targets CSV")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="the CSV file to write")
    p.add_argument(
        "--max-correction-deg",
        metavar="DEG",
        type=_positive,
        default=5.0,
        help="largest allowed change of a joint (default 5 deg; more means a near-singular pose)",
    )
    p.set_defaults(handler=_cmd_compensate)


def _add_view(sub, common) -> None:
    p = _subparser(
        sub,
        common,
        "view",
        "3-D scene of a calibration (meshcat)",
        "Show the nominal arm (ghost) and the calibrated arm, with measured points coloured by their residual "
        "and the errors before and after as magnified arrows. Opens a meshcat server and prints its URL (Ctrl-C "
        "stops it), or writes the scene as one self-contained HTML file with --html.",
        "--pose: a pose id of the data, or a 1-based row number; default: the pose with the median error\n"
        "before calibration (the home pose without --data).\n\n"
        "example: mdhcal view --calibration calib/calibration.yaml --data data.csv --html scene.html",
    )
    p.add_argument("--calibration", metavar="FILE", help="calibration.yaml (default: the nominal model only)")
    p.add_argument("--data", metavar="FILE", help="measurement CSV whose points to show")
    p.add_argument("--pose", metavar="K", help="pose to draw the arms at")
    p.add_argument("--html", metavar="FILE", help="write a self-contained HTML file instead of serving")
    p.add_argument("--open", action="store_true", help="also open the viewer in the web browser")
    _add_offset(p, "without --calibration only (default: as for identify)")
    _add_model(p)
    p.set_defaults(handler=_cmd_view)


# --- main -----------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # --help, --version, usage errors
        return stop.code if isinstance(stop.code, int) else 0 if stop.code is None else 2
    try:
        return args.handler(args)
    except OptionError as err:
        return _fail(args, f"mdhcal {args.command}: error: {err}", 2)
    except MdhcalError as err:
        return _fail(args, f"mdhcal: error: {err}", 1)
    except BrokenPipeError:  # stdout closed early, e.g. '| head'
        sys.stderr.close()
        return 1
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        return _fail(args, f"mdhcal: error: {where}{err.strerror or err}", 1)
    except KeyboardInterrupt:
        return _fail(args, "mdhcal: interrupted", 130)
    except Exception as err:  # a bug: say so, keep the traceback for --debug
        message = f"mdhcal: internal error: {type(err).__name__}: {err} (run with --debug for the traceback)"
        return _fail(args, message, 1)


def _fail(args: argparse.Namespace, message: str, code: int) -> int:
    if getattr(args, "debug", False):
        traceback.print_exc()
    print(" ".join(message.split("\n")), file=sys.stderr)
    return code


class _Progress:
    """Progress lines ``[k/n] message ...`` on stderr."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled, self.step = total, enabled, 0

    def __call__(self, message: str) -> None:
        self.step += 1
        if self.enabled:
            print(f"[{self.step}/{self.total}] {message} ...", file=sys.stderr, flush=True)


def _note(text: str) -> None:
    print(f"mdhcal: note: {text}", file=sys.stderr)


def _load_model(path: str | None) -> Model:

    model = load_model(path)
    for text in model.notes:
        _note(text)
    return model


# --- commands -------------------------------------------------------------------


def _cmd_demo(args: argparse.Namespace) -> int:

    model = _load_model(args.model)
    started = time.perf_counter()
    outcome = run_demo(args.out, seed=args.seed, model=model, progress=_Progress(6, not args.quiet))
    ident = outcome.identification
    result, validation = ident.result, ident.validation
    offset = ", ".join(f"{v:g}" for v in DEMO_TARGET_OFFSET_MM)
    out = sys.stdout
    print(f"mdhcal demo: the paper's experiment, simulated on {model.table.name} (seed {args.seed})", file=out)
    print(
        f"  true errors: the paper's Table 5; {ident.n_identification} identification + {len(validation.labels)} "
        f"validation poses; tracker sigma 0.01 mm; target sphere at ({offset}) mm on the flange\n",
        file=out,
    )
    _print_identifiability(result, out)
    for line in _explain_held(result, model.table.n_joints):
        print(f"  {line}", file=out)
    print("", file=out)
    _print_tables(validation, f"the {len(validation.labels)} validation poses", out)
    print(f"Wrote to {Path(args.out)}{'/' if not str(args.out).endswith('/') else ''}:", file=out)
    captions = {
        "data": "simulated tracker data (identification + validation rows, 'set' column)",
        "true_errors": "the simulated robot's true MD-H errors",
        "calibration": "identified errors, std, status, metrics",
        "table": "corrected MD-H table",
        "urdf": "corrected URDF",
        "report": "HTML report (open in a browser)",
        "scene": "3-D scene (meshcat, open in a browser)",
    }
    for kind, path in outcome.files.items():
        print(f"  {path.name:<20} {captions.get(kind, '')}", file=out)
    print(f"Next: mdhcal validate --calibration {ident.files['calibration']} --data {outcome.files['data']}", file=out)
    if not args.quiet:
        print(f"done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:

    model = _load_model(args.model)
    errors = args.errors if args.errors in ("table5", "random") else load_errors(args.errors, model.table)
    offsets = args.target_offset_mm or [DEMO_TARGET_OFFSET_MM]
    if len(offsets) != 1:
        raise OptionError("--target-offset-mm", "the simulator measures one sphere: give it once")
    data, _ = simulate_data(
        model,
        args.poses,
        errors=errors,
        noise_mm=args.noise_mm,
        seed=args.seed,
        target_offset_mm=offsets[0],
        split=args.split,
    )
    source = args.errors if args.errors in ("table5", "random") else Path(args.errors).name
    rows = f"{args.poses} identification + {args.poses} validation poses" if args.split else f"{args.poses} poses"
    description = f"errors {source}, {rows}, noise {args.noise_mm:g} mm, seed {args.seed}, model {model.table.name}"

    path = write_simulated(data, Path(args.output), np.array(offsets), description, force=args.force)
    print(f"wrote {path}: {len(data)} rows ({rows}), errors {source}, noise {args.noise_mm:g} mm")
    return 0


def _cmd_identify(args: argparse.Namespace) -> int:

    text = sys.stderr if args.json else sys.stdout
    model = _load_model(args.model)
    data = load_measurements(args.data, model.table)
    n_validation = sum(s == "validation" for s in data.sets)
    steps = 2 + (n_validation > 0) + (not args.no_report)
    outcome = run_identification(
        model,
        data,
        args.out,
        method=args.method,
        loss=args.loss,
        params=args.params,
        target_offsets_mm=args.target_offset_mm,
        report=not args.no_report,
        progress=_Progress(steps, not args.quiet),
    )
    result = outcome.result
    offsets = "; ".join("(" + ", ".join(f"{v * 1e3:.3f}" for v in row) + ")" for row in result.target_offsets)
    identified = any(name.startswith("target") for name in result.identified)
    print(
        f"data: {args.data}: {outcome.n_identification} identification rows, {n_validation} validation rows\n"
        f"target offset: {outcome.offsets_source}{'; identified' if identified else ''}: {offsets} mm",
        file=text,
    )
    _print_identifiability(result, text)
    _print_parameters(result, text)
    if outcome.validation is not None:
        _print_tables(outcome.validation, f"the {n_validation} validation poses", text)
    else:
        print("no validation rows: Tables 6 and 7 below are the fit on the identification poses\n", file=text)
        _print_metric_tables(result.before, result.after, f"the {len(result.pose_ids)} identification poses", text)
    if result.outliers:
        flagged = ", ".join(f"{pid} ({mm:.3f} mm)" for pid, mm in result.outliers)
        print(f"flagged outlier poses (improbably large residual for the noise of the others): {flagged}\n", file=text)
    print("wrote: " + ", ".join(str(p) for p in outcome.files.values()), file=text)
    if args.json:
        payload = result.to_dict()
        payload["validation"] = None if outcome.validation is None else outcome.validation.to_dict()
        payload["data"] = {
            "file": str(args.data),
            "n_identification": outcome.n_identification,
            "n_validation": n_validation,
            "target_offsets_source": outcome.offsets_source,
        }
        payload["outputs"] = {kind: str(path) for kind, path in outcome.files.items()}
        json.dump(payload, sys.stdout, indent=2)
        sys.stdout.write("\n")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    calibration = load_calibration(args.calibration)
    data = load_measurements(args.data, calibration.nominal_table)
    rows, which = select_rows(data, args.rows)
    evaluation = evaluate(rows, calibration)
    where = f"the {len(rows)} {'' if which == 'all' else which + ' '}poses of {Path(args.data).name}"
    if args.json:
        payload = {
            "calibration": str(args.calibration),
            "data": str(args.data),
            "rows": which,
            "n_poses": len(rows),
            **evaluation.to_dict(),
        }
        json.dump(payload, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    if which == "all" and any(s == "identification" for s in data.sets):
        _note("these rows include identification poses: that part is the fit, not an independent check")
    _print_tables(evaluation, where, sys.stdout)
    return 0


def _cmd_compensate(args: argparse.Namespace) -> int:
    output = Path(args.output)
    guard_outputs([output], [Path(args.targets), Path(args.calibration)])
    calibration = load_calibration(args.calibration)
    targets = load_targets(args.targets, calibration.nominal_table)
    nominal, calibrated = calibration.nominal_robot(), calibration.corrected_robot()
    result = corrected_joint_commands(
        nominal, calibrated, targets.q, max_correction=float(np.deg2rad(args.max_correction_deg))
    )
    make_output_dir(output.parent)
    write_compensation(output, targets, result)
    n, n_ok = len(result.status), result.n_ok
    print(f"wrote {output}: {n} rows, {n_ok} ok")
    if n_ok == 0:
        raise MdhcalError(f"{args.targets}: no target could be corrected (see the status column of {output})")
    if n_ok < n:
        bad = [pid for pid, s in zip(targets.pose_ids, result.status, strict=True) if s != "ok"]
        shown = ", ".join(bad[:5]) + (", ..." if len(bad) > 5 else "")
        print(
            f"mdhcal: warning: {n - n_ok} of {n} rows are not ok ({shown}); they have no commands, "
            "see the status column",
            file=sys.stderr,
        )
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    if args.calibration and (args.model or args.target_offset_mm):
        raise OptionError(
            "--calibration", "the calibration holds its model and offsets: drop --model / --target-offset-mm"
        )
    if args.pose is not None and not args.data:
        raise OptionError("--pose", "needs --data")
    calibration = load_calibration(args.calibration) if args.calibration else None
    table = calibration.nominal_table if calibration else _load_model(args.model).table
    data = load_measurements(args.data, table) if args.data else None
    if calibration is None:
        offsets = resolve_target_offsets(args.target_offset_mm, data)[0] if data else None
        if data is None and args.target_offset_mm:
            offsets = np.array(args.target_offset_mm) * 1e-3
        if offsets is None:
            offsets = np.zeros((data.n_targets if data else 1, 3))
        calibration = nominal_calibration(table, offsets)
    evaluation = evaluate(data, calibration) if data is not None else None
    q = np.clip(np.zeros(table.n_joints), table.lower_limits, table.upper_limits)
    if data is not None:
        q = data.q[_pose_row(args.pose, data) if args.pose is not None else representative_row(evaluation)]
    if args.html:
        html = Path(args.html)
        guard_outputs([html], [Path(p) for p in (args.calibration, args.data) if p])
        make_output_dir(html.parent)
        path = write_scene(html, calibration, q, evaluation)
        print(f"wrote {path}")
        return 0
    from .viz import close_viewer, open_viewer

    nominal, calibrated = scene_robots(calibration)
    vis = open_viewer(nominal, calibrated, q, open_browser=args.open, **scene_points(evaluation))
    print("press Ctrl-C to stop the viewer", file=sys.stderr, flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        close_viewer(vis)
    return 0


def _pose_row(pose: str, data: MeasurementSet) -> int:

    if pose in data.pose_ids:
        return data.pose_ids.index(pose)
    if pose.isdigit() and 1 <= int(pose) <= len(data):
        return int(pose) - 1
    raise OptionError(
        "--pose", f"no pose {pose!r} in {data.source} (ids such as {data.pose_ids[0]!r}, or 1..{len(data)})"
    )


# --- printing -------------------------------------------------------------------


def _print_identifiability(result: IdentificationResult, out: TextIO) -> None:
    held = ", ".join(result.held) or "none"
    print(
        f"Identifiability: rank r = {result.rank} of P = {len(result.parameters)} parameters; held at nominal: "
        f"{held}; condition number {result.condition_number:.3g} (scaled Jacobian)",
        file=out,
    )
    for combination in result.unidentifiable:
        print(f"  not separable (mm, deg): {combination}", file=out)
    state = (
        f"converged in {result.iterations} iterations"
        if result.converged
        else (f"NOT converged after {result.iterations} iterations")
    )
    print(
        f"Identification ({result.method}): {state}; comprehensive RMSE on the {len(result.pose_ids)} "
        f"identification poses {result.before.total.rmse * 1e3:.3f} -> {result.after.total.rmse * 1e3:.3f} mm",
        file=out,
    )


def _explain_held(result: IdentificationResult, n_joints: int) -> list[str]:
    """Plain words for the unidentifiable directions the rank analysis found (demo)."""
    if not result.held:
        return ["Every parameter is identifiable from these data."]
    lines = []
    by_name = {p.name: p for p in result.parameters}
    for combination in result.unidentifiable:
        terms = [by_name[t] for t in combination.replace("-", " ").replace("+", " ").split() if t in by_name]
        kinds, links = {p.kind for p in terms}, sorted(p.index for p in terms)
        if kinds == {"d"} and len(links) == 2 and links[1] == links[0] + 1:
            i, k = links
            lines.append(
                f"d{i}/d{k}: joint axes {i} and {k} are parallel, so the data see only d{i} + d{k} (structural)."
            )
        elif terms and set(links) == {n_joints}:
            lines.append(
                f"link {n_joints}: one sphere gives 3 coordinates for its 4 errors, so one combination is unseen."
            )
    lines.append("Held parameters stay at nominal; the identified ones absorb their effect on the points.")
    return lines


def _print_parameters(result: IdentificationResult, out: TextIO) -> None:
    width = max(4, *(len(p.display_unit) for p in result.parameters))
    print(f"\nParameter      value        std  {'unit':<{width}}  status", file=out)
    for i, p in enumerate(result.parameters):
        f, unit = p.to_display, p.display_unit
        if p.name in result.identified:
            print(
                f"{p.name:<10} {result.values[i] * f:>9.4f} {result.std[i] * f:>10.4f}  {unit:<{width}}  identified",
                file=out,
            )
        else:
            print(f"{p.name:<10} {'0':>9} {'-':>10}  {unit:<{width}}  held at nominal", file=out)
    print("", file=out)
    transform = result.base_transform_summary() if hasattr(result, "base_transform_summary") else None
    if transform:
        xyz = ", ".join(f"{v:.3f}" for v in transform["xyz_mm"])
        rpy = ", ".join(f"{v:.5f}" for v in transform["rpy_deg"])
        print(f"tracker-to-base transform: xyz ({xyz}) mm, rpy ({rpy}) deg\n", file=out)


def _print_tables(evaluation: Evaluation, where: str, out: TextIO) -> None:
    _print_metric_tables(evaluation.before, evaluation.after, where, out)


def _print_metric_tables(before: Metrics, after: Metrics, where: str, out: TextIO) -> None:

    print(f"Table 6. Errors on {where}, before and after calibration", file=out)
    print(format_table6(before, after), file=out)
    print(f"Table 7. Accuracy metrics on {where} and improvement eta, Eq. (14)", file=out)
    try:
        print(format_table7(before, after), file=out)
    except ValueError as err:  # a statistic is 0 before calibration
        print(f"(not available: {err})\n", file=out)
