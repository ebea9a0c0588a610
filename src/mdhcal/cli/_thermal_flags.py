"""The thermal flags of ``mdhcal simulate``: row temperatures and a true thermal drift."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from ..units import temperature_problem

if TYPE_CHECKING:  # the calibration stage is heavy to import: flags parse before it is needed
    from ..calibration import Calibration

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


def thermal_options(args: argparse.Namespace) -> dict:
    """The :class:`~mdhcal.workflow.simulating.SimulateOptions` fields of the thermal flags (SI)."""
    lengths = None if args.thermal_ppm_k is None else tuple(v * 1e-6 for v in args.thermal_ppm_k)
    return {
        "temperature_range_c": args.temp_range_c,
        "validation_temperature_c": args.validation_temp_c,
        "thermal_lengths": lengths,
        "thermal_joints": (args.thermal_urad_k or 0.0) * 1e-6,
    }


def thermal_option_error(args: argparse.Namespace) -> tuple[str, str] | None:
    """(flag, reason) of thermal flags that do not fit together, or None."""
    if args.temp_range_c is None:
        for flag, given in (
            ("--thermal-ppm-k", args.thermal_ppm_k is not None),
            ("--thermal-urad-k", bool(args.thermal_urad_k)),
            ("--validation-temp-c", args.validation_temp_c is not None),
        ):
            if given:
                return flag, "needs --temp-range-c (the rows' temperatures)"
    if args.validation_temp_c is not None and not args.split:
        return "--validation-temp-c", "needs --split (it is the validation rows' temperature)"
    return None


def thermal_effects(args: argparse.Namespace) -> list[str]:
    """The printed words of the thermal flags."""
    if args.temp_range_c is None:
        return []
    low, high = args.temp_range_c
    out = [f"temperatures {low:g}..{high:g} deg C"]
    if args.validation_temp_c is not None:
        out[0] += f" (validation at {args.validation_temp_c:g} deg C)"
    if args.thermal_ppm_k is not None:
        out.append(f"lengths +{args.thermal_ppm_k[0]:g}..{args.thermal_ppm_k[1]:g} ppm/K")
    if args.thermal_urad_k:
        out.append(f"joint offsets +-{args.thermal_urad_k:g} urad/K")
    return out


def check_temperature_flag(calibration: Calibration, temperature_c: float | None) -> None:
    """``--temp-c`` only for a calibration with thermal parameters.

    Raises:
        OptionError: naming ``--temp-c``.
    """
    from ._model import OptionError

    if temperature_c is not None and calibration.thermal is None:
        raise OptionError("--temp-c", "the calibration has no thermal parameters: its URDF holds at any temperature")


def temperature_text(calibration: Calibration, temperature_c: float | None) -> str:
    """The printed line of a thermal calibration's URDF: at which temperature ('' without thermal parameters)."""
    drift = calibration.thermal
    if drift is None:
        return ""
    if temperature_c is None:
        return f"  at the calibration's reference temperature {drift.reference_c:.2f} deg C (--temp-c for another)"
    reference = f"{drift.reference_c:.2f} deg C"
    return f"  at {temperature_c:g} deg C: the thermal drift folded into the geometry (reference {reference})"
