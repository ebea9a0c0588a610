"""``mdhcal view``: 3-D scene of a calibration (meshcat)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._file_kinds import SCENE
from ..units import MM
from ..workflow import ViewOptions, open_calibration, view
from ._common import load_model_noted, reading_table
from ._model import OptionError
from ._outputs import check_output, load_data

if TYPE_CHECKING:
    from ..report.scene import Scene


def run(args: argparse.Namespace) -> int:
    if args.calibration and (args.model or args.target_offset_mm):
        raise OptionError(
            "--calibration", "the calibration holds its model and offsets: drop --model / --target-offset-mm"
        )
    if args.host is not None and args.html:
        raise OptionError("--host", "is for the live viewer; --html starts no server")
    if args.urdf and not (args.base_frame and args.calibration):
        raise OptionError("--urdf", "needs --base-frame and --calibration (which holds the robot's MD-H table)")
    subject = open_calibration(args.calibration) if args.calibration else load_model_noted(args.model)
    table = subject.calibration.nominal_table if args.calibration else subject.table
    if args.html:
        rules = {"kind": SCENE, "force": args.force}
        if check_output(args.html, inputs=[args.calibration, args.data], **rules) is None:
            raise OptionError("--html", "give a file (the scene cannot go to standard output)")
    data = load_data(args.data, reading_table(table, args))[0] if args.data else None
    offsets = None if not args.target_offset_mm else np.array(args.target_offset_mm, dtype=float) * MM
    options = ViewOptions(args.pose, args.magnify, args.urdf, None, args.base_frame, tuple(args.package_dir))
    options = replace(options, register=args.register_poses, target_offsets=offsets, force=args.force)
    scene = view(subject, data, html=args.html, options=options)
    if args.html:
        print(f"wrote {Path(args.html)}")
        return 0
    return _serve(scene, args.open, args.host)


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
