"""The only unit factors in mdhcal: everything inside is SI (m, rad); mm and deg live in files and on the CLI.

Multiply a value in mm by :data:`MM` to get metres, a value in degrees by
:data:`DEG` to get radians; divide to go back.
"""

from __future__ import annotations

import math

MM = 1e-3
"""Metres per millimetre."""

DEG = math.pi / 180.0
"""Radians per degree."""

# The file and CLI suffix of each unit, and its factor to SI.
SI_FACTORS = {"mm": MM, "m": 1.0, "deg": DEG, "rad": 1.0}

__all__ = ["DEG", "MM", "SI_FACTORS"]
