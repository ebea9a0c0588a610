"""The flags and help of ``mdhcal simulate`` (argparse only; the run: :mod:`mdhcal.cli.simulate`)."""

from __future__ import annotations

import argparse
import re

from ...model.compliance import SIMULATOR_COMPLIANCE
from ...simulation import tracker_position
from ...units import MM_PER_M
from ...workflow.simulating import DEFAULT_SPHERE_OFFSETS_MM, TRACKER_TILT_DEG, TRACKER_YAW_DEG
from ._shared import (
    FILE_RULE,
    FRAMES,
    STDOUT_RULE,
    add_model,
    add_offset,
    add_output,
    add_payload_com,
    add_thermal,
    add_tracker,
    checked,
    count,
    describe,
    finite,
    fraction,
    non_negative,
    numbers,
    payload_list,
    positive_int,
    seed,
)

COMPLIANCE_TEXT = ", ".join(f"c{j} = {c:g}" for j, c in sorted(SIMULATOR_COMPLIANCE.items()))
_DEFAULT_TRACKER_MM = ", ".join(f"{v * MM_PER_M:.0f}" for v in tracker_position(yaw_deg=TRACKER_YAW_DEG))

_DESCRIPTION = (
    "Simulate a robot with known MD-H errors measured by a laser tracker, and write the data in the "
    "measurement CSV format (q1_deg..q6_deg, x_mm, y_mm, z_mm or x1_mm.. per sphere, sigma_mm, pose, [set], "
    "[payload_kg]). Real-cell effects on request: tracker frame, several spheres, empty cells, outlier poses, "
    "payloads and joint deflection."
)

_EPILOG = (
    "--errors FILE: YAML or JSON mapping MD-H error names to values in mm / deg (dd2: 0.208; names not\n"
    "given are 0), or a calibration.yaml (its identified values).\n"
    "--frame tracker: the points are written in the tracker frame ('# frame: tracker'), the tracker head\n"
    f"at --tracker-mm in the base frame (default {_DEFAULT_TRACKER_MM} mm: 4 m from the base axis at azimuth\n"
    "yaw + 30 deg, 0.5 m high), turned by --tracker-yaw-deg and tilted by --tracker-tilt-deg.\n"
    "--compliance: stiffness 20 and 10 MN m/rad, about 2 mm at the flange at full reach with 210 kg.\n"
    "--temp-range-c, --thermal-ppm-k, --thermal-urad-k: the thermal drift is about 20 deg C, where the true\n"
    "MD-H errors hold. --harmonic-urad h2_s2=40,h3_c1=-30: dq_j = h_s1 sin q_j + h_c1 cos q_j\n"
    "+ h_s2 sin 2q_j + h_c2 cos 2q_j (reducer cyclic errors, a counterbalance).\n"
    "The truth of every effect is written as '#' comments, to check 'mdhcal identify' against (its --loss\n"
    "huber flags the outliers; --compliance, --gravity and --params kinematic,scale|thermal|harmonic\n"
    "identify the rest). The file starts with '# simulated by mdhcal' and '# target_offset_mm:', which\n"
    f"'mdhcal identify' reads. {FILE_RULE}\n{STDOUT_RULE}\n\n"
    "examples:\n  mdhcal simulate --poses 50 --split -o data.csv\n"
    "  mdhcal simulate --poses 40 --split --frame tracker --spheres 3 --missing 0.1 --outliers 3 -o cell.csv"
)


def add(p: argparse.ArgumentParser) -> None:
    describe(p, _DESCRIPTION, _EPILOG)
    p.add_argument(
        "--poses", metavar="N", type=positive_int, required=True, help="number of poses (per set with --split)"
    )
    p.add_argument(
        "--errors",
        metavar="table5|random|FILE",
        default="table5",
        help="true MD-H errors: the paper's Table 5 (default), random (0.5 mm / 0.05 deg std), or a file",
    )
    p.add_argument(
        "--noise-mm", metavar="S", type=non_negative, default=0.01, help="tracker noise std per axis [mm] (0.01)"
    )
    p.add_argument("--sigma-deg", metavar="S", type=finite, help=_SIGMA_DEG_HELP)
    p.add_argument("--seed", metavar="K", type=seed, default=0, help="seed of errors, poses and noise (default 0)")
    add_offset(p, f"default {', '.join(f'{v:g}' for v in DEFAULT_SPHERE_OFFSETS_MM[0])} (more spheres: see below)")
    p.add_argument("--spheres", metavar="N", type=positive_int, help="number of target spheres (default 1)")
    p.add_argument("--split", action="store_true", help="write N identification then N validation rows ('set')")
    p.add_argument("--frame", choices=FRAMES, default="base", help="frame of the written points (default base)")
    add_tracker(p)
    p.add_argument(
        "--tracker-yaw-deg", metavar="A", type=finite, help=f"tracker yaw [deg] (default {TRACKER_YAW_DEG:g})"
    )
    p.add_argument(
        "--tracker-tilt-deg", metavar="B", type=finite, help=f"tracker tilt [deg] (default {TRACKER_TILT_DEG:g})"
    )
    p.add_argument("--missing", metavar="F", type=fraction, default=0.0, help="fraction of sphere cells left empty")
    p.add_argument("--outliers", metavar="K", type=count, default=0, help="identification poses corrupted by 1-3 mm")
    p.add_argument("--payloads", metavar="KG,..", type=payload_list, help="payloads [kg] the poses take in turn")
    p.add_argument("--compliance", action="store_true", help=f"joint deflection: {COMPLIANCE_TEXT} rad/(N m)")
    add_payload_com(p, " (default 0,0,0; give the same to 'identify')")
    p.add_argument("--mass-factor", metavar="F,..", type=_factors, help=_MASS_FACTOR_HELP)
    p.add_argument(
        "--scale-ppm", metavar="S1,..", type=_ppm, help="joint transmission errors [ppm] of joints 1, 2, ..."
    )
    add_thermal(p)
    p.add_argument("--harmonic-urad", metavar="H=V,..", type=_harmonic, help="harmonic joint errors [urad], by term")
    add_output(p, "the CSV file to write ('-': stdout)", "simulate")
    add_model(p)


_SIGMA_DEG_HELP = "a 6-DoF probe: also write each pose's orientation (qw..qz, sigma_deg), noise per axis [deg]"
_MASS_FACTOR_HELP = "true link masses = the model's times F (one, or one per link; needs --compliance)"
_factors = checked(numbers, lambda v: len(v) > 0 and min(v) > 0.0, "mass factors > 0 such as 1.3,0.7")
_ppm = checked(numbers, lambda v: len(v) > 0 and max(map(abs, v)) <= 1e5, "scale errors in ppm such as 200,-150,200")


def _harmonic(text: str) -> dict[str, float]:
    """``h2_s2=40,h3_c1=-30``: harmonic term -> amplitude [urad], each finite and within 10^4 urad."""
    out = {}
    for item in text.replace(" ", "").split(","):
        name, _, value = item.partition("=")
        amplitude = numbers(value)
        if not re.fullmatch(r"h[1-9]\d*_[sc][12]", name) or len(amplitude) != 1 or abs(amplitude[0]) > 1e4:
            raise argparse.ArgumentTypeError(
                f"expected harmonic errors in urad such as h2_s2=40,h3_c1=-30, got {text!r}"
            )
        out[name] = amplitude[0]
    return out
