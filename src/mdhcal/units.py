"""The only unit factors in mdhcal: everything inside is SI (m, rad); mm and deg live in files and on the CLI.

Multiply a value in mm by :data:`MM` to get metres, a value in degrees by
:data:`DEG` to get radians. Going back, writers multiply by :data:`MM_PER_M`
and :data:`DEG_PER_RAD`: ``x * MM_PER_M`` is the double ``x * 1e3`` always
was, and ``x * DEG_PER_RAD`` the one ``np.degrees(x)`` gives, whereas
``x / MM`` and ``x / DEG`` can differ from them in the last bit. Files keep
the arithmetic they were first written with, so they are rewritten byte for
byte; readers and printing may use either.
"""

from __future__ import annotations

import math
from pathlib import Path

from .exceptions import InputError

MM = 1e-3
"""Metres per millimetre."""

DEG = math.pi / 180.0
"""Radians per degree: ``x * DEG`` is ``np.radians(x)`` to the bit."""

MM_PER_M = 1000.0
"""Millimetres per metre (exactly 1000; also ``1.0 / MM``)."""

DEG_PER_RAD = 180.0 / math.pi
"""Degrees per radian: ``x * DEG_PER_RAD`` is ``np.degrees(x)`` to the bit (also ``1.0 / DEG``)."""

# The file and CLI suffix of each unit, and its factor to SI.
SI_FACTORS = {"mm": MM, "m": 1.0, "deg": DEG, "rad": 1.0}

# The factor from SI to each unit: ``x_si * PER_SI[unit]`` is the number written in that unit.
PER_SI = {"mm": MM_PER_M, "m": 1.0, "deg": DEG_PER_RAD, "rad": 1.0}

JOINT_UNITS = {"revolute": ("deg", "rad"), "prismatic": ("mm", "m")}
"""The units a joint variable takes, by joint type: the first is the one files and printed text use.

The only place that says a revolute joint is in degrees and a prismatic one in millimetres; read it through
:attr:`mdhcal.model.mdh.MdhLink.unit` (and :attr:`~mdhcal.model.mdh.MdhTable.joint_units`).
"""

MIN_TEMPERATURE_C = -50.0
"""Coldest temperature a file may give [deg C]: below it a robot does not run (or the unit is not deg C)."""

MAX_TEMPERATURE_C = 100.0
"""Warmest temperature a file may give [deg C]: above it a robot's structure does not run (or the unit is K or F)."""


def temperature_problem(value_c: float) -> str | None:
    """Why ``value_c`` [deg C] cannot be a robot's ambient or structure temperature, or None when it can.

    The one bound of every temperature mdhcal reads (files, options): finite, within
    :data:`MIN_TEMPERATURE_C`..:data:`MAX_TEMPERATURE_C`.
    """
    if not math.isfinite(value_c):
        return f"temperature must be a finite number of deg C, got {value_c!r}"
    if value_c < MIN_TEMPERATURE_C or value_c > MAX_TEMPERATURE_C:
        hint = " (kelvin or Fahrenheit?)" if value_c > MAX_TEMPERATURE_C else ""
        return (
            f"{value_c:g} deg C is outside {MIN_TEMPERATURE_C:g}..{MAX_TEMPERATURE_C:g} deg C: "
            f"not a working robot's temperature{hint}"
        )
    return None


MAX_DISTANCE = 1e4
"""Farthest a measured or programmed position may be from the base [m] (a tracker reads within about 100 m);
a file in mm read as metres stays below it, so that the identification can say "units" rather than name a row."""

MAX_TARGET_OFFSET = 100.0
"""Farthest a target sphere may sit from the flange [m] (the model file's length range): beyond it the
kinematics overflow, or the offset is in another unit."""


def target_offset_problem(offsets: object) -> str | None:
    """Why sphere offsets [m] (any shape, 3 per sphere) cannot be a target on a flange, or None when they can."""
    import numpy as np  # here: the unit factors are imported by 'mdhcal --help'

    try:
        values = np.asarray(offsets, dtype=float)
    except (TypeError, ValueError):  # text ("60,40,100") was numpy's 'could not convert string to float'
        return f"the sphere offsets must be numbers [m] of shape (S, 3), got {str(offsets)[:60]!r}"
    if not np.all(np.isfinite(values)):
        return "the sphere offsets must be finite numbers"
    if values.size and np.max(np.abs(values)) > MAX_TARGET_OFFSET:
        far = np.max(np.abs(values)) * MM_PER_M
        return f"a sphere offset of {far:g} mm is more than {MAX_TARGET_OFFSET:g} m from the flange (another unit?)"
    return None


def check_temperature_c(
    value_c: float, *, field: str = "temp_c", path: str | Path | None = None, line: int | None = None
) -> float:
    """``value_c`` [deg C] as a float, or an :class:`~mdhcal.exceptions.InputError` naming path, line, field.

    The check of :func:`temperature_problem`; a CSV column is checked a column at a time by
    :func:`mdhcal.measurements.temperature.read_temperatures` with the same words.
    """
    value = float(value_c)
    problem = temperature_problem(value)
    if problem:
        raise InputError(problem, path=path, line=line, field=field)
    return value


__all__ = [
    "DEG",
    "DEG_PER_RAD",
    "JOINT_UNITS",
    "MAX_DISTANCE",
    "MAX_TARGET_OFFSET",
    "MAX_TEMPERATURE_C",
    "MIN_TEMPERATURE_C",
    "MM",
    "MM_PER_M",
    "PER_SI",
    "SI_FACTORS",
    "check_temperature_c",
    "target_offset_problem",
    "temperature_problem",
]
