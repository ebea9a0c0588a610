"""Why a Cartesian target or a path point may not be sent: the reasons beside those of joint targets.

They join the reasons of :mod:`mdhcal.calibration.status` in a
:class:`~mdhcal.calibration.status.RowStatus`, each with its
:class:`~mdhcal.calibration.status.StatusCode` and its numbers in SI::

    unreachable by the nominal model: 12.3 mm / 0.5 deg after 50 iterations
    wrist flip: joint_5 = -0.412 deg, the branch has 31.000 deg
    near a wrist singularity: joint_5 = 0.412 deg (|q| < 1.000 deg)
    correction jumps: 0.0123 deg against its neighbours (bound 0.000573 deg)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

from ..units import DEG, MM
from .status import JointReason, StatusCode


@dataclass(frozen=True)
class Unreachable:
    """The nominal model's inverse kinematics reaches no solution from the branch's seed.

    Attributes:
        position_error: Remaining flange position error [m].
        orientation_error: Remaining flange rotation angle [rad].
        iterations: Steps taken.
    """

    code: ClassVar[StatusCode] = StatusCode.UNREACHABLE
    position_error: float
    orientation_error: float
    iterations: int

    def format(self, joint_types: Sequence[str] = ()) -> str:
        """``unreachable by the nominal model: <mm> / <deg> after <n> iterations``."""
        return (
            f"unreachable by the nominal model: {self.position_error / MM:.3g} mm / "
            f"{self.orientation_error / DEG:.3g} deg after {self.iterations} iterations"
        )


@dataclass(frozen=True)
class WristFlip(JointReason):
    """The wrist joint's sine changes sign against the branch (the guess's, or the path's first point's).

    Attributes:
        joint: 0-based index of the wrist joint.
        name: Its name.
        value: The solution's value [rad].
        branch: The branch's value [rad].
    """

    code: ClassVar[StatusCode] = StatusCode.BRANCH_CHANGE
    value: float
    branch: float

    def format(self, joint_types: Sequence[str]) -> str:
        """``wrist flip: <name> = <value> deg, the branch has <value> deg``."""
        branch = f"the branch has {self.in_unit(self.branch, joint_types)}"
        return f"wrist flip: {self.name} = {self.in_unit(self.value, joint_types)}, {branch}"


@dataclass(frozen=True)
class WristSingularity(JointReason):
    """The wrist joint is nearer its singularity (``sin q = 0``) than allowed.

    Attributes:
        joint: 0-based index of the wrist joint.
        name: Its name.
        value: Its distance to the singularity, ``arcsin |sin q|`` [rad].
        bound: The least allowed distance [rad].
    """

    code: ClassVar[StatusCode] = StatusCode.WRIST_SINGULARITY
    value: float
    bound: float

    def format(self, joint_types: Sequence[str]) -> str:
        """``near a wrist singularity: <name> <value> deg from it (< <bound> deg)``."""
        bound = self.in_unit(self.bound, joint_types)
        return f"near a wrist singularity: {self.name} {self.in_unit(self.value, joint_types)} from it (< {bound})"


@dataclass(frozen=True)
class CorrectionJump:
    """A path step whose correction jumps against its neighbours' (a branch or solver change).

    Attributes:
        jump: Largest joint change of the step's correction increment beyond its neighbours' [rad].
        bound: The bound it passes [rad].
    """

    code: ClassVar[StatusCode] = StatusCode.CORRECTION_JUMP
    jump: float
    bound: float

    def format(self, joint_types: Sequence[str] = ()) -> str:
        """``correction jumps: <deg> against its neighbours (bound <deg>)``."""
        return f"correction jumps: {self.jump / DEG:.3g} deg against its neighbours (bound {self.bound / DEG:.3g} deg)"


__all__ = ["CorrectionJump", "Unreachable", "WristFlip", "WristSingularity"]
