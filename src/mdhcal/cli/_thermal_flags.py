"""What the runs make of the thermal flags (:mod:`mdhcal.cli.flags._thermal`): options, checks, printed words."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..calibration import Calibration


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
