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

# The factor from SI to each unit: ``x_si * PER_SI[unit]`` is the number written in that unit.
PER_SI = {"mm": MM_PER_M, "m": 1.0, "deg": DEG_PER_RAD, "rad": 1.0}

JOINT_UNITS = {"revolute": ("deg", "rad"), "prismatic": ("mm", "m")}
"""The units a joint variable takes, by joint type: the first is the one files and printed text use.

The only place that says a revolute joint is in degrees and a prismatic one in millimetres; read it through
:attr:`mdhcal.model.mdh.MdhLink.unit` (and :attr:`~mdhcal.model.mdh.MdhTable.joint_units`).
"""

__all__ = ["DEG", "DEG_PER_RAD", "JOINT_UNITS", "MM", "MM_PER_M", "PER_SI", "SI_FACTORS"]
