"""Why a corrected joint command may or may not be sent: a code per reason, the numbers in SI.

:func:`mdhcal.calibration.compensation.solve_joint_commands` gives every
target a :class:`RowStatus`: no reasons (``ok``, the row may be sent) or the
reasons it must not be, each with its :class:`StatusCode` and its numbers in
SI. :meth:`RowStatus.format` writes the text of the CSV ``status`` column,
with each joint's values in deg (revolute) or mm (prismatic)::

    target outside joint limits: joint_2 = 95.000 deg > 85.000 deg
    no convergence: 2.05 mm / 0.0123 deg after 20 iterations (stalled: no step lowers the error)
    outside joint limits: joint_5 = 122.550 deg > 122.500 deg
    correction too large (max 5.000 deg): joint_4 moves 11.380 deg, joint_6 moves 11.379 deg
    correction too large (max 5.000 deg, 50.000 mm): joint_4 moves 11.380 deg, torso moves 61.000 mm
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import ClassVar

from ..units import DEG, JOINT_UNITS, MM, SI_FACTORS

__all__ = [
    "JointLimitExceeded",
    "JointReason",
    "LargeCorrection",
    "NotConverged",
    "PAYLOAD_MARGIN",
    "PAYLOAD_MARGIN_FLOOR_KG",
    "PayloadOutsideRange",
    "Reason",
    "RowStatus",
    "StatusCode",
    "TargetOutsideLimits",
    "joint_unit",
    "with_payload_reasons",
]


class StatusCode(str, Enum):
    """The kinds of reason a row must not be sent; ``OK`` when there is none."""

    OK = "ok"
    TARGET_OUTSIDE_LIMITS = "target_outside_limits"
    NOT_CONVERGED = "not_converged"
    JOINT_LIMIT = "joint_limit"
    CORRECTION_TOO_LARGE = "correction_too_large"
    UNREACHABLE = "unreachable"  # Cartesian targets: the nominal model's IK finds no solution
    BRANCH_CHANGE = "branch_change"  # Cartesian targets: the wrist flips
    CORRECTION_JUMP = "correction_jump"  # paths: the correction jumps against its neighbours
    WRIST_SINGULARITY = "wrist_singularity"  # paths and Cartesian targets: too near a wrist singularity
    PAYLOAD_OUTSIDE_RANGE = "payload_outside_range"  # a payload beyond those the deflection was identified at

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class PayloadOutsideRange:
    """A row's payload beyond the payloads the calibration's joint deflection was identified at.

    Attributes:
        payload_kg: The row's payload [kg].
        low_kg, high_kg: The identified range [kg].
    """

    code: ClassVar[StatusCode] = StatusCode.PAYLOAD_OUTSIDE_RANGE
    payload_kg: float
    low_kg: float
    high_kg: float

    def format(self, joint_types: Sequence[str] = ()) -> str:
        """``payload 2000 kg outside the identified 0 to 210 kg``."""
        return f"payload {self.payload_kg:g} kg outside the identified {self.low_kg:g} to {self.high_kg:g} kg"


@dataclass(frozen=True)
class NotConverged:
    """The solver did not reach the tolerances.

    Attributes:
        position_error: Remaining flange position error [m].
        orientation_error: Remaining flange rotation angle [rad].
        iterations: Steps taken.
        stalled: True when it stopped because no step lowered the error (a local
            minimum or an unreachable pose), before its iteration cap.
    """

    code: ClassVar[StatusCode] = StatusCode.NOT_CONVERGED
    position_error: float
    orientation_error: float
    iterations: int
    stalled: bool = False

    def format(self, joint_types: Sequence[str] = ()) -> str:
        """``no convergence: <mm> / <deg> after <n> iterations[ (stalled...)]`` (no joint in it)."""
        text = (
            f"no convergence: {self.position_error / MM:.3g} mm / {self.orientation_error / DEG:.3g} deg"
            f" after {self.iterations} iterations"
        )
        return text + (" (stalled: no step lowers the error)" if self.stalled else "")


@dataclass(frozen=True)
class JointReason:
    """A reason about one joint, whose values it writes in that joint's unit (deg or mm).

    Attributes:
        joint: 0-based joint index.
        name: Joint name.
    """

    joint: int
    name: str

    def in_unit(self, value: float, joint_types: Sequence[str]) -> str:
        """``value`` [rad, m for a prismatic joint] in the joint's unit: ``95.000 deg``, ``61.000 mm``."""
        factor, unit = joint_unit(joint_types[self.joint])
        return f"{value / factor:.3f} {unit}"


@dataclass(frozen=True)
class JointLimitExceeded(JointReason):
    """A command outside a joint limit.

    Attributes:
        joint: 0-based joint index.
        name: Joint name.
        value: The command [rad, m for a prismatic joint].
        limit: The limit it passes [rad, m]: the lower one when ``value < limit``, else the upper one.
    """

    code: ClassVar[StatusCode] = StatusCode.JOINT_LIMIT
    value: float
    limit: float

    def format(self, joint_types: Sequence[str]) -> str:
        """``<name> = <value> <unit> < or > <limit> <unit>``, deg or mm by the joint's type."""
        side = "<" if self.value < self.limit else ">"
        return f"{self.name} = {self.in_unit(self.value, joint_types)} {side} {self.in_unit(self.limit, joint_types)}"


@dataclass(frozen=True)
class TargetOutsideLimits(JointLimitExceeded):
    """A nominal target already outside a joint limit (its command is still computed).

    Attributes:
        joint: 0-based joint index.
        name: Joint name.
        value: The nominal target [rad, m for a prismatic joint].
        limit: The limit it passes [rad, m].
    """

    code: ClassVar[StatusCode] = StatusCode.TARGET_OUTSIDE_LIMITS


@dataclass(frozen=True)
class LargeCorrection(JointReason):
    """A joint that the correction moves further than allowed (a sign of a pose near a singularity).

    Attributes:
        joint: 0-based joint index.
        name: Joint name.
        amount: ``|q_cmd - q_nom|`` [rad, m for a prismatic joint].
        limit: The largest allowed change [rad, m].
    """

    code: ClassVar[StatusCode] = StatusCode.CORRECTION_TOO_LARGE
    amount: float
    limit: float

    def format(self, joint_types: Sequence[str]) -> str:
        """``<name> moves <amount> <unit>``, deg or mm by the joint's type."""
        return f"{self.name} moves {self.in_unit(self.amount, joint_types)}"

    def limit_text(self, joint_types: Sequence[str]) -> str:
        """The bound in the joint's unit, e.g. ``5.000 deg``."""
        return self.in_unit(self.limit, joint_types)


Reason = TargetOutsideLimits | NotConverged | JointLimitExceeded | LargeCorrection | PayloadOutsideRange
"""One reason a row must not be sent."""


@dataclass(frozen=True)
class RowStatus:
    """Whether one corrected command may be sent, and if not, every reason why.

    Attributes:
        reasons: Nothing for a row that may be sent; else the target's limits, the
            solver's, the command's limits (lower ones first), then the large
            corrections, by joint.
    """

    reasons: tuple[Reason, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "reasons", tuple(self.reasons))

    @property
    def ok(self) -> bool:
        """True when the row may be sent."""
        return not self.reasons

    @property
    def codes(self) -> tuple[StatusCode, ...]:
        """The distinct codes of the reasons, in order; ``(OK,)`` for a row that may be sent."""
        if not self.reasons:
            return (StatusCode.OK,)
        return tuple(dict.fromkeys(reason.code for reason in self.reasons))

    @property
    def code(self) -> StatusCode:
        """The first code: ``OK``, else the first reason's."""
        return self.codes[0]

    def format(self, joint_types: Sequence[str]) -> str:
        """The CSV ``status`` text: ``ok``, or the reasons joined by ``"; "``.

        Args:
            joint_types: ``revolute`` or ``prismatic`` per joint (the model's
                ``MdhTable.joint_types``): a joint's values are written in deg or mm.
        """
        if self.ok:
            return StatusCode.OK.value

        def of_kind(kind: type) -> list:
            return [reason for reason in self.reasons if type(reason) is kind]  # exact: a target is not a command

        parts = []
        if target := of_kind(TargetOutsideLimits):
            parts.append("target outside joint limits: " + ", ".join(r.format(joint_types) for r in target))
        parts += [reason.format(joint_types) for reason in of_kind(NotConverged)]
        if outside := of_kind(JointLimitExceeded):
            parts.append("outside joint limits: " + ", ".join(r.format(joint_types) for r in outside))
        if moves := of_kind(LargeCorrection):
            bounds = ", ".join(dict.fromkeys(r.limit_text(joint_types) for r in moves))  # each distinct bound once
            parts.append(f"correction too large (max {bounds}): " + ", ".join(r.format(joint_types) for r in moves))
        known = (TargetOutsideLimits, NotConverged, JointLimitExceeded, LargeCorrection)
        parts += [reason.format(joint_types) for reason in self.reasons if type(reason) not in known]  # Cartesian
        return "; ".join(parts)


def joint_unit(joint_type: str) -> tuple[float, str]:
    """SI per display unit and its name for a joint variable: ``(MM, "mm")`` if prismatic, else ``(DEG, "deg")``.

    The unit is :data:`mdhcal.units.JOINT_UNITS`' (what :attr:`mdhcal.model.mdh.MdhLink.unit` says).
    """
    unit = JOINT_UNITS[joint_type][0]
    return SI_FACTORS[unit], unit


PAYLOAD_MARGIN = 0.1  # beyond the largest identified payload, by this fraction of it, a row is not ok
# ... or by this much [kg], whichever is more: the margin of a calibration identified at 0 kg only is not 0
PAYLOAD_MARGIN_FLOOR_KG = 1.0


def with_payload_reasons(
    status: Sequence[RowStatus], payload_kg: Sequence[float], identified: tuple[float, float] | None
) -> tuple[RowStatus, ...]:
    """The statuses with a :class:`PayloadOutsideRange` reason on each row beyond the identified payloads.

    The joint deflection is linear in the payload and was fitted on ``identified`` [kg]; a row within
    the margin beyond it, :data:`PAYLOAD_MARGIN` of its largest payload but at least
    :data:`PAYLOAD_MARGIN_FLOOR_KG`, is still trusted, one farther out is an extrapolation of unknown
    error: its command is computed, but it is not ok. The floor keeps a calibration identified at one
    payload (0 kg: [0, 0], whose 10 % is 0) from refusing a probe holder's or a cable's weight; at 10 kg
    and more the 10 % rule alone holds. ``identified`` None (not recorded, or a deflection that does
    not depend on the payload: :attr:`mdhcal.calibration.Calibration.checked_payload_range`) changes nothing.
    """
    status = list(status)
    if identified is None:
        return tuple(status)
    low, high = identified
    payload = [float(v) for v in payload_kg]
    margin = max(PAYLOAD_MARGIN * high, PAYLOAD_MARGIN_FLOOR_KG)
    for k, value in enumerate(payload):
        if value < low - margin or value > high + margin:
            status[k] = RowStatus((*status[k].reasons, PayloadOutsideRange(value, low, high)))
    return tuple(status)
