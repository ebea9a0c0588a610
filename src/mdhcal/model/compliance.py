"""Joint compliance under gravity and payload (the paper's first next step, Table 10).

Deflection model::

    dq_i = -c_i * tau_i(q, payload)

``tau`` is the gravity torque from Pinocchio (``computeGeneralizedGravity``
with the URDF inertias) plus a point-mass payload at ``payload_com`` in the
flange frame (mass from the CSV's ``payload_kg``): the torque the drive must
hold. ``c_i`` [rad/(N m)] is the compliance of joint i, positive for a real
joint: the link sags by tau / k behind the motor, in the direction of gravity.
The arm then sits at ``q + dq``: the measured point is FK(q + dq). The
identification column of ``c_i`` is exact: -J_i(q + dq) tau_i.

Values used by the simulator (documented estimates for a 210 kg-class arm):
c2 = 5e-8 and c3 = 1e-7 rad/(N m) (stiffness 20 and 10 MN m/rad). At full
reach with 210 kg this bends the flange down by about 2 mm; at 0 kg by about
0.7 mm; near the upper-arm-vertical pose by a few tenths of a mm.

The torques need the link masses of the model file. Without them, the same
deflection is identified through the static torque regressor instead
(:mod:`mdhcal.model.gravity`, the ``gravity`` parameter group): the torque is
linear in the masses and first moments, so ``c_i tau_i`` is linear in their
products with ``c_i``.

Thermal drift is out of scope; it would join as another parameter group with
its own deflection term (a function of ``temperature_c``) next to this one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from .robot import MdhRobot
from .urdf import FLANGE_FRAME

Array = npt.NDArray[np.float64]

SIMULATOR_COMPLIANCE = {2: 5e-8, 3: 1e-7}  # [rad/(N m)] joint -> c
DEFAULT_PAYLOAD_COM = (0.0, 0.0, 0.0)  # [m] in the flange frame


def gravity_torques(
    robot: MdhRobot,
    q: npt.ArrayLike,
    payload_kg: npt.ArrayLike = 0.0,
    payload_com: Sequence[float] = DEFAULT_PAYLOAD_COM,
) -> Array:
    """Gravity torques [N m] of the arm and payload at ``q`` [rad], shape (M, n)."""
    return robot.gravity_torques(q, payload_kg=payload_kg, payload_frame=FLANGE_FRAME, payload_com=payload_com)


def deflection(
    robot: MdhRobot,
    q: npt.ArrayLike,
    compliance: Mapping[int, float],
    payload_kg: npt.ArrayLike = 0.0,
    payload_com: Sequence[float] = DEFAULT_PAYLOAD_COM,
) -> Array:
    """Joint deflection dq = -c tau [rad] (a sag under gravity), shape (M, n).

    Args:
        robot: Model whose inertias give the torques.
        q: Commanded joint values [rad], shape (M, n).
        compliance: 1-based joint -> c [rad/(N m)].
        payload_kg: Payload [kg], scalar or shape (M,).
        payload_com: Payload centre of mass in the flange frame [m].
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    tau = gravity_torques(robot, q, payload_kg, payload_com)
    out = np.zeros_like(q)
    for joint, c in compliance.items():
        out[:, joint - 1] = -c * tau[:, joint - 1]
    return out


def deflection_function(
    robot: MdhRobot,
    compliance: Mapping[int, float],
    payload_kg: float = 0.0,
    payload_com: Sequence[float] = DEFAULT_PAYLOAD_COM,
):
    """``q -> dq`` for :func:`mdhcal.calibration.compensation.solve_joint_commands` (one payload)."""

    def function(q: Array) -> Array:
        return deflection(robot, q, compliance, payload_kg, payload_com)

    return function
