"""The thermal flags: ``simulate``'s row temperatures and true thermal drift, ``export-urdf --temp-c``.

Argparse only; what the runs make of them: :mod:`mdhcal.cli._thermal_flags`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from ...units import temperature_problem

EPILOG = (
    "--temp-range-c 18,24: the rows carry a temperature (temp_c column) uniform in 18..24 deg C;\n"
    "  --validation-temp-c 32 puts the --split validation rows at 32 deg C. With a thermal truth the\n"
    "  link lengths grow by --thermal-ppm-k 8,15 (each length's coefficient uniform in 8..15 ppm/K)\n"
    "  and the joint offsets drift by --thermal-urad-k R (each uniform in +-R urad/K), about 20 deg C\n"
    "  (the true MD-H errors hold there); identify them with 'mdhcal identify --params kinematic,thermal'.\n"
)


def temperature_flag(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a temperature in deg C such as 32, got {text!r}") from None
    problem = temperature_problem(value)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return value


def _pair(
    kind: str, example: str, check: Callable[[float], str | None] | None = None
) -> Callable[[str], tuple[float, float]]:
    """The argparse type of ``LOW,HIGH``: two finite numbers, low <= high, each passing ``check``."""

    def parse(text: str) -> tuple[float, float]:
        try:
            low, high = (float(v) for v in text.replace(" ", "").split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected two {kind} low,high such as {example}, got {text!r}") from None
        if not (math.isfinite(low) and math.isfinite(high)) or low > high:
            raise argparse.ArgumentTypeError(f"expected finite {kind} low <= high such as {example}, got {text!r}")
        for value in (low, high):
            problem = check(value) if check else None
            if problem:
                raise argparse.ArgumentTypeError(problem)
        return low, high

    return parse


def _rate(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"expected a rate >= 0 in urad/K such as 20, got {text!r}")
    return value


def add_thermal_flags(p: argparse.ArgumentParser) -> None:
    """--temp-range-c, --validation-temp-c, --thermal-ppm-k, --thermal-urad-k."""
    p.add_argument(
        "--temp-range-c",
        metavar="LOW,HIGH",
        type=_pair("temperatures", "18,24", temperature_problem),
        help="rows carry a temperature uniform in LOW..HIGH [deg C] (temp_c column)",
    )
    p.add_argument(
        "--validation-temp-c", metavar="T", type=temperature_flag, help="with --split: the validation rows at T [deg C]"
    )
    p.add_argument(
        "--thermal-ppm-k",
        metavar="LOW,HIGH",
        type=_pair("coefficients", "8,15"),
        help="true thermal expansion of each link length, uniform in LOW..HIGH [ppm/K]",
    )
    p.add_argument(
        "--thermal-urad-k", metavar="R", type=_rate, help="true joint-offset drift, each uniform in +-R [urad/K]"
    )
