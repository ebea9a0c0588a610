"""Column names, units and constants of the measurement CSV (the unit factors come from :mod:`mdhcal.units`)."""

from __future__ import annotations

import re

from ..units import MAX_DISTANCE, SI_FACTORS

FRAMES = ("base", "tracker")
SET_NAMES = ("identification", "validation")
OPTIONAL_COLUMNS = ("pose", "set", "payload_kg", "temp_c", "sigma_mm")  # temp<j>_c, temperature_c: .temperature
# a tracker's weather station (mdhcal import-tracker writes them): kept in the file, not used by the model
ENVIRONMENT_COLUMNS = ("pressure_hpa", "humidity_pct")

_MAX_DISTANCE = MAX_DISTANCE  # [m] farthest a measured coordinate may be (mdhcal.units.MAX_DISTANCE)
_MIN_SIGMA = 1e-9  # [m] least sigma, 1e-6 mm: smaller weights overflow the least squares
_AXES = ("x", "y", "z")
_JOINT_RE = re.compile(r"q([1-9][0-9]*)_(deg|rad|mm|m)")
_POINT_RE = re.compile(r"([xyz])([1-9][0-9]*)?_(mm|m)")
_UNITS = SI_FACTORS  # unit -> SI factor
_SIGMA_RE = re.compile(r"sigma([1-9][0-9]*)_mm")
_FRAME_RE = re.compile(r"#\s*frame\s*:(.*)$", re.IGNORECASE)
