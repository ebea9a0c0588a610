"""``mdhcal sensitivity``: the paper's Table 8 with numbers, the ranking and the paper's claim."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ..analysis.sensitivity import format_ranking, format_table8
from ..analysis.table8 import ANGLE_UNIT, LENGTH_UNIT
from ..calibration.files import load_calibration
from ..measurements.comments import read_target_offsets_comment
from ..units import MM, MM_PER_M
from ..workflow.commands import load_targets
from ..workflow.error_sensitivity import DEFAULT_POSES, DEMO_TARGET_OFFSET_MM, SensitivityOptions, paper_claim_sentence
from ..workflow.error_sensitivity import sensitivity as table8
from ._common import add_model, add_offset, load_model_noted, positive_int, seed, subparser
from ._model import OptionError


def add(sub, common) -> None:
    offset = ", ".join(f"{v:g}" for v in DEMO_TARGET_OFFSET_MM)
    p = subparser(
        sub,
        common,
        "sensitivity",
        "Table 8: how far each MD-H error moves the measured point",
        f"For every MD-H error, the RMS and maximum displacement of the measured point per unit error "
        f"({ANGLE_UNIT} for angles, {LENGTH_UNIT} for lengths) over a set of poses, from the identification "
        "Jacobian; the paper's Table 8 with numbers, every parameter ranked, and whether the paper's claim (base, "
        "shoulder and elbow angles and the first link lengths matter more than the wrist terms) holds.",
        f"poses: the joint values of --data (every row), else --poses N sampled as 'mdhcal simulate' does\n"
        f"(default {DEFAULT_POSES}, seed 0).\n"
        "model: --calibration (the calibrated model, its parameters), else --model (nominal).\n"
        "sphere: --target-offset-mm, else the '# target_offset_mm:' comment of --data, else the\n"
        f"calibration's offsets, else ({offset}) mm.\n"
        "--json: {angle_unit, length_unit, n_poses, parameters [{name, unit, rms_mm, max_mm, rank, group}],\n"
        "ranking, table8, paper_claim {holds, explanation}} only.\n\n"
        "example: mdhcal sensitivity --poses 200 --seed 1",
    )
    source = p.add_mutually_exclusive_group()
    source.add_argument("--data", metavar="FILE", help="measurement (or joint-target) CSV whose poses to use")
    source.add_argument("--poses", metavar="N", type=positive_int, help=f"sample N poses (default {DEFAULT_POSES})")
    p.add_argument("--seed", metavar="K", type=seed, help="seed of the sampled poses (default 0)")
    p.add_argument("--calibration", metavar="FILE", help="calibration.yaml: evaluate at the calibrated model")
    add_offset(p, "default: see below")
    p.add_argument("--json", action="store_true", help="print the sensitivity as JSON on stdout, nothing else")
    add_model(p)
    p.set_defaults(handler=run)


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
    print("Table 8. Error sources and their effect on position")
    print(format_table8(sensitivity))
    print("Ranking by RMS displacement per unit error")
    print(format_ranking(sensitivity))
    holds, sentence = paper_claim_sentence(sensitivity)
    verdict = {True: "holds", False: "does not hold", None: "cannot be checked"}[holds]
    print(f"Verdict on the paper's claim: {verdict}. {sentence}")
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
