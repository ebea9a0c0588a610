"""A calibration's models built once, for solvers called many times (Cartesian targets, paths).

Building the nominal and calibrated Pinocchio models from their MD-H tables
takes tens of milliseconds, more than compensating hundreds of poses; a
:class:`CalibratedArm` holds them. Its :meth:`~CalibratedArm.deflection` is
the calibration's joint deflection (``Calibration.joint_deflection``, the same
numbers) on the model built once: the adapter that a ``Calibration.flange_pose``
would replace.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..identification.deflection import joint_deflection
from ..model.robot import MdhRobot
from .calibration import Calibration

Array = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class CalibratedArm:
    """A calibration's models, built once for many calls (building them takes tens of ms).

    Attributes:
        nominal: The nominal model (what the controller runs).
        calibrated: The calibrated rigid model.
        calibration: The calibration (its joint deflection).
    """

    nominal: MdhRobot
    calibrated: MdhRobot
    calibration: Calibration

    @classmethod
    def of(cls, calibration: Calibration) -> CalibratedArm:
        return cls(calibration.nominal_robot(), calibration.corrected_robot(), calibration)

    @property
    def moves_joints(self) -> bool:
        return self.calibration.moves_joints

    def deflection(self, q: Array, payload_kg: Array) -> Array:
        """``dq`` [rad, m] at commands q (M, n) and payloads (M,) [kg], shape (M, n).

        The adapter for ``Calibration.joint_deflection`` (same numbers), on the models built once.
        """
        calibration = self.calibration
        parameters, values = calibration.joint_parameters
        return joint_deflection(self.calibrated, parameters, values, q, payload_kg, calibration.payload_com)


__all__ = ["CalibratedArm"]
