"""The flags and help of ``mdhcal sensitivity`` (argparse only; the run: :mod:`mdhcal.cli.sensitivity`)."""

from __future__ import annotations

import argparse

from ...analysis.table8 import ANGLE_UNIT, LENGTH_UNIT
from ...workflow.error_sensitivity import DEFAULT_POSES, DEMO_TARGET_OFFSET_MM
from ._shared import add_model, add_offset, describe, positive_int, seed


def add(p: argparse.ArgumentParser) -> None:
    offset = ", ".join(f"{v:g}" for v in DEMO_TARGET_OFFSET_MM)
    describe(
        p,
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
