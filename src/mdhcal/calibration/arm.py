"""A calibration's models built once, for solvers called many times (Cartesian targets, paths).

Building the nominal and calibrated Pinocchio models from their MD-H tables
takes tens of milliseconds, more than compensating hundreds of poses; a
:class:`CalibratedArm` holds them. Its :meth:`~CalibratedArm.deflection` is
the calibration's joint deflection (``Calibration.joint_deflection``, the same
numbers) on the model built once: the adapter that a ``Calibration.flange_pose``
would replace.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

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
        temperature_c: With thermal parameters: the rows' temperatures [deg C], shape (M,) or (M, n), or
            one; None: the reference (:meth:`with_temperatures`).
    """

    nominal: MdhRobot
    calibrated: MdhRobot
    calibration: Calibration
    temperature_c: Array | None = None

    @classmethod
    def of(cls, calibration: Calibration) -> CalibratedArm:
        return cls(calibration.nominal_robot(), calibration.corrected_robot(), calibration)

    @property
    def moves_joints(self) -> bool:
        return self.calibration.moves_joints or self.calibration.thermal is not None

    def with_temperatures(self, temperature_c: npt.ArrayLike | None) -> CalibratedArm:
        """This arm for rows at ``temperature_c`` [deg C] (see :attr:`temperature_c`)."""
        return replace(self, temperature_c=None if temperature_c is None else np.asarray(temperature_c, dtype=float))

    def flange_shift(self, q_arm: Array) -> Array:
        """The flange's shift [m] by the thermal length changes with the arm at ``q_arm``, shape (M, 3); zeros."""
        drift = self.calibration.thermal
        if drift is None:
            return np.zeros((len(q_arm), 3))
        return drift.flange_shift(self.calibrated, q_arm, drift.delta_k(self.temperature_c, len(q_arm)))

    def deflection(self, q: Array, payload_kg: Array) -> Array:
        """``dq`` [rad, m] at commands q (M, n) and payloads (M,) [kg], shape (M, n), thermal drift included.

        The adapter for ``Calibration.joint_deflection`` (same numbers), on the models built once.
        """
        calibration = self.calibration
        parameters, values = calibration.joint_parameters
        dq = joint_deflection(self.calibrated, parameters, values, q, payload_kg, calibration.payload_com)
        drift = calibration.thermal  # the joint offsets' thermal drift: constant per row
        return dq if drift is None else dq + drift.joint_drift(drift.delta_k(self.temperature_c, len(q)))


__all__ = ["CalibratedArm"]
