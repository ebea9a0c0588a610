"""``mdhcal sensitivity``: the paper's Table 8 with numbers, the ranking and the paper's claim."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ..calibration.files import load_calibration
from ..measurements.comments import read_target_offsets_comment
from ..units import MM, MM_PER_M
from ..workflow.commands import load_targets
from ..workflow.error_sensitivity import DEFAULT_POSES, DEMO_TARGET_OFFSET_MM, SensitivityOptions, sensitivity_text
from ..workflow.error_sensitivity import sensitivity as table8
from ._common import load_model_noted
from ._model import OptionError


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
    if args.data:
        q, poses_text = load_targets(args.data, table, check_limits=True).q, f"the {{n}} poses of {args.data}"
    else:
        q, poses_text = None, f"{{n}} sampled poses (seed {args.seed or 0})"
    offsets, offsets_text = _offsets(args, calibration)
    options = SensitivityOptions(args.poses or DEFAULT_POSES, args.seed or 0, offsets)
    sensitivity = table8(calibration or table, q, options=options)
    n = options.n_poses if q is None else len(q)
    if args.json:
        json.dump(sensitivity.to_dict(), sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    spheres = "; ".join("(" + ", ".join(f"{v * MM_PER_M:g}" for v in row) + ")" for row in offsets)
    print(
        f"Sensitivity of the measured point: {model_text}, {poses_text.format(n=n)}, "
        f"sphere(s) at {spheres} mm ({offsets_text})\n"
    )
    print(sensitivity_text(sensitivity))
    return 0


def _offsets(args: argparse.Namespace, calibration) -> tuple[np.ndarray, str]:
    if args.target_offset_mm:
        return np.array(args.target_offset_mm, dtype=float) * MM, "from --target-offset-mm"
    if args.data:
        comment = read_target_offsets_comment(args.data)
        if comment is not None:
            return comment[0], f"from the '# target_offset_mm' comment of {args.data}"
    if calibration is not None:
        return np.asarray(calibration.target_offsets), "from the calibration"
    return np.array([DEMO_TARGET_OFFSET_MM]) * MM, "the default; --target-offset-mm to change"
