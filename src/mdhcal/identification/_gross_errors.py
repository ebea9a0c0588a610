"""Identified MD-H errors that no manufacturing or assembly can give: a gross model error absorbed by the fit.

A sphere offset typed 110 instead of 100 mm, its sign flipped, or a joint zero half a
turn off is fitted away by the MD-H errors (dd6 absorbs 10 mm, or 200 mm) and the
residuals look perfect. The values give it away: each identified kinematic error is
compared with the largest error manufacturing and assembly can give the arm.

The limits are the model file's ``error_limits`` (:class:`mdhcal.model.mdh.ErrorLimits`),
else three times a heavy arm's assembly tolerance for the geometry (9 mm for d and a, 0.9 deg
for alpha and beta) and 5 deg for a joint zero (mastering, or a service robot's encoder
offsets, sets it far more coarsely than machining; half a turn stays far beyond), scaled by
the reach ``R`` against ``REFERENCE_REACH`` as ISO 286 scales its tolerances with size (the
tolerance unit grows as the cube root of the size): lengths by ``min(1, (R / R0)^(1/3))``,
angles by ``max(1, (R0 / R)^(2/3))`` (that tolerance across a smaller face tilts it more).
Above ``R0`` the heavy arm's limits hold (a larger arm states its own). A value is judged
beyond its limit only when it is so by three standard deviations: a weakly determined
error is noise, not a finding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model.mdh import ErrorLimits, MdhTable
from ..units import DEG, DEG_PER_RAD, MM, MM_PER_M
from .parameters import KINEMATIC, Parameter

Array = npt.NDArray[np.float64]

REFERENCE_REACH = 3.0  # [m] a heavy arm (the shipped 210 kg arm bounds its reach at about 3.9 m)
DEFAULT_LENGTH, DEFAULT_ANGLE, DEFAULT_JOINT_ZERO = 9.0 * MM, 0.9 * DEG, 5.0 * DEG  # limits of a heavy arm
SIGNIFICANCE = 3.0  # standard deviations by which a value must exceed its limit


@dataclass(frozen=True)
class Gross:
    """One identified error beyond its limit.

    Attributes:
        parameter: The kinematic error parameter.
        value: Its identified value [m or rad].
        limit: The largest error manufacturing can give [m or rad].
        causes: The likely causes, in words.
    """

    parameter: Parameter
    value: float
    limit: float
    causes: str

    @property
    def text(self) -> str:
        """``dd6 = +200.2 mm (limit 9 mm)``."""
        unit, factor = ("deg", DEG_PER_RAD) if self.parameter.unit == "rad" else ("mm", MM_PER_M)
        return f"{self.parameter.name} = {self.value * factor:+.4g} {unit} (limit {self.limit * factor:.3g} {unit})"


def error_limits(table: MdhTable, reach: float) -> ErrorLimits:
    """The model file's limits, each missing one the default scaled by ``reach`` [m]."""
    stated = table.error_limits or ErrorLimits()
    size = max(reach, 1e-9) / REFERENCE_REACH
    smaller, tilted = min(1.0, size ** (1 / 3)), max(1.0, size ** (-2 / 3))
    return ErrorLimits(
        length=stated.length if stated.length is not None else DEFAULT_LENGTH * smaller,
        angle=stated.angle if stated.angle is not None else DEFAULT_ANGLE * tilted,
        joint_zero=stated.joint_zero if stated.joint_zero is not None else DEFAULT_JOINT_ZERO * tilted,
    )


def gross_errors(
    table: MdhTable,
    parameters: tuple[Parameter, ...],
    values: Array,
    std: Array,
    target_offsets: Array,
    limits: ErrorLimits,
) -> tuple[Gross, ...]:
    """The identified kinematic errors beyond their limits by ``SIGNIFICANCE`` std, largest excess first.

    Args:
        table: The nominal table.
        parameters: All parameters, shape (P,); only the kinematic ones are judged.
        values, std: Identified values and their std [SI], shape (P,); std 0 for held ones.
        target_offsets: The sphere offsets the fit used [m], shape (S, 3).
        limits: From :func:`error_limits`.
    """
    found = []
    for k, parameter in enumerate(parameters):
        if parameter.group != KINEMATIC:
            continue
        limit = _limit(parameter, table, limits)
        value = float(values[k])
        if abs(value) - SIGNIFICANCE * float(std[k]) > limit:
            found.append(Gross(parameter, value, limit, likely_causes(parameter, value, table, target_offsets)))
    return tuple(sorted(found, key=lambda g: -abs(g.value) / g.limit))


def _limit(parameter: Parameter, table: MdhTable, limits: ErrorLimits) -> float:
    if parameter.kind == "theta":
        return float(limits.joint_zero)
    return float(limits.angle if parameter.unit == "rad" else limits.length)


def likely_causes(parameter: Parameter, value: float, table: MdhTable, target_offsets: Array) -> str:
    """What most likely put ``value`` there: a sphere offset (or its sign), a joint zero, or a sign."""
    joint = parameter.index
    last = joint == table.n_joints
    if parameter.kind == "theta":
        turns = abs(value) / np.pi
        half = (
            " (near half a turn)"
            if abs(turns - 1) < 0.1
            else " (near a quarter turn)"
            if abs(turns - 0.5) < 0.1
            else ""
        )
        return f"joint {joint}'s zero{half} or direction (the controller's zero or the model's theta offset)"
    if parameter.unit == "m" and last:
        sign = _flipped_component(value, target_offsets)
        where = f"the sign of the sphere offset's {sign}" if sign else "a typo in the sphere offset"
        return f"{where}, else joint {joint}'s zero or a sign"
    if last or joint == table.n_joints - 1:
        return f"the sphere offset, joint {table.n_joints}'s zero (half a turn off) or a sign"
    return f"link {joint}'s length or twist in the model, a joint zero or a joint's direction"


def _flipped_component(value: float, target_offsets: Array) -> str:
    """``z (-100 mm stated)`` when ``value`` is about twice a sphere offset component of the other sign."""
    offsets = np.asarray(target_offsets, dtype=float).reshape(-1, 3)
    for sphere in offsets:
        for axis, component in zip("xyz", sphere):
            if abs(component) > 0 and abs(value + 2 * component) < 0.1 * abs(2 * component):
                return f"{axis} ({component * MM_PER_M:.4g} mm stated)"
    return ""


def gross_message(found: tuple[Gross, ...]) -> tuple[str, dict]:
    """The finding's message (the worst error, its causes, one more at most: the line stays whole) and details."""
    worst = found[0]
    others = f"; also {found[1].text}" if len(found) > 1 else ""
    more = f" and {len(found) - 2} more" if len(found) > 2 else ""
    message = (
        f"{worst.text} is no manufacturing error but a gross model error the fit absorbed; likely "
        f"{worst.causes}{others}{more}"
    )
    errors = [
        {
            "parameter": g.parameter.name,
            "value": g.value * g.parameter.to_display,
            "limit": g.limit * g.parameter.to_display,
            "unit": g.parameter.display_unit,
            "causes": g.causes,
        }
        for g in found
    ]
    return message, {"errors": errors}
