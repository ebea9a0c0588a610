"""``mdhcal sensitivity``: the paper's Table 8 with numbers, the ranking and the paper's claim."""

from __future__ import annotations

import argparse

import numpy as np

from ..calibration.files import load_calibration
from ..units import MM, MM_PER_M
from ..workflow import DEFAULT_POSES, SensitivityOptions, load_targets, sensitivity_text, sphere_offsets
from ..workflow import sensitivity as table8
from ._common import load_model_noted
from ._model import OptionError
from ._outputs import csv_input, print_json


def run(args: argparse.Namespace) -> int:
    if args.calibration and args.model:
        raise OptionError("--calibration", "the calibration holds its model: drop --model")
    if args.data and args.seed is not None:
        raise OptionError("--seed", "seeds the sampled poses: drop it with --data")
    calibration = load_calibration(args.calibration) if args.calibration else None
    if calibration is not None:
        table = calibration.nominal_table
        model_text = f"the calibrated {table.name} of {args.calibration}"
    else:
        table = load_model_noted(args.model).table
        model_text = f"nominal {table.name}"
    source, text = csv_input(args.data) if args.data else (None, None)  # '-': standard input
    q = None if source is None else load_targets(source, table, check_limits=True, text=text).q
    poses_text = f"the {{n}} poses of {source}" if source else f"{{n}} sampled poses (seed {args.seed or 0})"
    if args.target_offset_mm:
        offsets, offsets_text = np.array(args.target_offset_mm, dtype=float) * MM, "from --target-offset-mm"
    else:
        offsets, offsets_text = sphere_offsets(calibration, source, text)
        offsets_text += "; --target-offset-mm to change" if offsets_text == "the default" else ""
    options = SensitivityOptions(args.poses or DEFAULT_POSES, args.seed or 0, offsets)
    sensitivity = table8(calibration or table, q, options=options)
    n = options.n_poses if q is None else len(q)
    if args.json:
        print_json(sensitivity.to_dict())
        return 0
    spheres = "; ".join("(" + ", ".join(f"{v * MM_PER_M:g}" for v in row) + ")" for row in offsets)
    print(
        f"Sensitivity of the measured point: {model_text}, {poses_text.format(n=n)}, "
        f"sphere(s) at {spheres} mm ({offsets_text})\n"
    )
    print(sensitivity_text(sensitivity))
    return 0
