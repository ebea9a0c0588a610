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

__all__ = ["DEG", "DEG_PER_RAD", "MM", "MM_PER_M", "SI_FACTORS"]
