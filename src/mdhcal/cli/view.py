"""``mdhcal view``: 3-D scene of a calibration (meshcat)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._file_kinds import SCENE
from ..calibration.evaluation import nominal_calibration
from ..calibration.files import check_calibration_set, load_calibration
from ..exceptions import InputError, MdhcalError
from ..measurements import MeasurementSet
from ..model.loading import RobotModel
from ..units import MM
from ..workflow.viewing import ViewOptions, view
from ._common import (
    add_limit_margin,
    add_model,
    add_offset,
    add_package_dir,
    load_model_noted,
    positive,
    positive_int,
    reading_table,
    subparser,
)
from ._model import OptionError
from ._outputs import check_output, load_data

if TYPE_CHECKING:
    from ..report.scene import Scene


def add(sub, common) -> None:
    p = subparser(
        sub,
        common,
        "view",
        "3-D scene of a calibration (meshcat)",
        "Draw the nominal URDF (ghost) and the exported corrected URDF (corrected.urdf beside the calibration, "
        "else exported from it) with their own meshes, at every pose of --data (a slider steps through them: "
        "the pose's measured points, coloured by their residual, its errors before and after as magnified "
        "arrows, its id and errors in mm). Opens a meshcat server on this machine only "
        "(127.0.0.1; --host to widen) and prints its URL (Ctrl-C or SIGTERM stops it), or writes the scene as one "
        "self-contained HTML file with --html (no server).",
        "--pose: a pose id of the data, or a 1-based row number; default: the pose with the median error\n"
        "before calibration (the home pose without --data).\n"
        "--urdf/--base-frame: the robot's own URDF as the nominal model drawn (default: the URDF mdhcal\n"
        "generates from the MD-H table); meshes of package:// URIs are looked up in --package-dir,\n"
        "ROS_PACKAGE_PATH and example-robot-data; a primitive (noted in the legend) stands in for a missing one.\n\n"
        "example: mdhcal view --calibration calib/calibration.yaml --data data.csv --html scene.html",
    )
    p.add_argument("--calibration", metavar="FILE", help="calibration.yaml (default: the nominal model only)")
    p.add_argument("--data", metavar="FILE", help="measurement CSV whose points to show ('-': standard input)")
    p.add_argument("--pose", metavar="K", help="pose shown first")
    p.add_argument(
        "--magnify",
        metavar="K",
        type=positive,
        help="draw the corrected arm's difference from the nominal K times larger (default: a round K that "
        "draws the largest displacement of a link about 15 cm; 1: true to scale)",
    )
    p.add_argument("--urdf", metavar="FILE", help="the robot's URDF, drawn as the nominal model")
    p.add_argument("--base-frame", metavar="LINK", help="with --urdf: the link the MD-H base is expressed in")
    add_package_dir(p)
    p.add_argument("--html", metavar="FILE", help="write a self-contained HTML file instead of serving")
    p.add_argument("--force", action="store_true", help="with --html: replace FILE even if mdhcal did not write it")
    p.add_argument("--open", action="store_true", help="also open the viewer in the web browser")
    p.add_argument(
        "--host",
        metavar="ADDR",
        help="address the live viewer listens on (default 127.0.0.1: this machine only; 0.0.0.0: every interface)",
    )
    p.add_argument(
        "--register-poses",
        metavar="K",
        type=positive_int,
        help="a new set-up: draw --data through its own registration on K spread poses (calibration frozen)",
    )
    add_offset(p, "without --calibration only (default: as for identify)")
    add_model(p)
    add_limit_margin(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    if args.calibration and (args.model or args.target_offset_mm):
        raise OptionError(
            "--calibration", "the calibration holds its model and offsets: drop --model / --target-offset-mm"
        )
    if args.pose is not None and not args.data:
        raise OptionError("--pose", "needs --data")
    if args.host is not None and args.html:
        raise OptionError("--host", "is for the live viewer; --html starts no server")
    if args.urdf and not (args.base_frame and args.calibration):
        raise OptionError("--urdf", "needs --base-frame and --calibration (which holds the robot's MD-H table)")
    if args.calibration:
        check_calibration_set(args.calibration)  # it is drawn with corrected.urdf beside it
    calibration = load_calibration(args.calibration) if args.calibration else None
    model = None if calibration else load_model_noted(args.model)
    table = calibration.nominal_table if calibration else model.table
    if args.html:
        rules = {"kind": SCENE, "force": args.force}
        if check_output(args.html, inputs=[args.calibration, args.data], **rules) is None:
            raise MdhcalError("this output cannot go to standard output ('-'): give a file")
    data = load_data(args.data, reading_table(table, args))[0] if args.data else None
    if calibration is None:
        calibration = nominal_calibration(table, _offsets(args.target_offset_mm, data))
    nominal, corrected = _urdfs(args, model)
    options = ViewOptions(args.pose, args.magnify, nominal, corrected, args.base_frame, tuple(args.package_dir))
    options = replace(options, register=args.register_poses)
    try:
        scene = view(calibration, data, html=args.html, options=replace(options, force=args.force))
    except InputError as err:
        if err.field in ("pose", "magnify") and err.path is None:
            raise OptionError(f"--{err.field}", err.reason) from err
        raise
    if args.html:
        print(f"wrote {Path(args.html)}")
        return 0
    return _serve(scene, args.open, args.host)


def _offsets(option_mm: list | None, data: MeasurementSet | None) -> np.ndarray:
    """The sphere offsets drawn without a calibration [m], shape (S, 3): --target-offset-mm, the data's, or zero."""
    if option_mm:
        if data is not None and len(option_mm) != data.n_targets:
            reason = f"the data have {data.n_targets} spheres but {len(option_mm)} offsets were given"
            raise OptionError("--target-offset-mm", reason)
        return np.array(option_mm, dtype=float) * MM
    if data is not None and data.target_offsets is not None:
        return np.asarray(data.target_offsets)
    return np.zeros((data.n_targets if data else 1, 3))


def _urdfs(args: argparse.Namespace, model: RobotModel | None) -> tuple[Path | None, Path | None]:
    """The URDF files drawn: --urdf (or a URDF --model) and corrected.urdf beside --calibration."""
    nominal = args.urdf
    if nominal is None and model is not None and model.source.suffix.lower() == ".urdf" and model.urdf is not None:
        nominal = model.source
    corrected = nominal if not args.calibration else None  # no calibration: the nominal model, twice
    if args.calibration:
        beside = Path(args.calibration).with_name("corrected.urdf")
        corrected = beside if beside.is_file() else None
        if corrected is None and nominal is not None:
            raise OptionError("--urdf", f"needs the corrected URDF of the calibration, {beside}, which does not exist")
    return nominal, corrected


def _serve(scene: Scene, open_browser: bool, host: str | None) -> int:
    """The live meshcat viewer until Ctrl-C or SIGTERM (:func:`mdhcal.report.serving.serve`)."""
    from ..report.scene import VIEWER_HOST
    from ..report.serving import is_loopback, serve

    host = VIEWER_HOST if host is None else host
    if not is_loopback(host):
        print(
            f"mdhcal: warning: the viewer listens on {host}, not on this machine only: anyone who can reach it "
            "can open the viewer",
            file=sys.stderr,
            flush=True,
        )

    def ready() -> None:
        print("press Ctrl-C to stop the viewer", file=sys.stderr, flush=True)

    serve(scene, host=host, open_browser=open_browser, ready=ready)
    return 0
